"""The Gough–Stewart platform at constant orientation and height (``scan --hold z --hold
roll --hold pitch --hold yaw``) against the geometry of its legs.

Holding the platform's height and orientation leaves a mobility-2 slice in x, y. Its
actuator (Type II) singularities are where the six leg lines are linearly dependent: the
6×6 matrix of their Plücker coordinates (unit direction u_i, moment A_i × u_i) is singular
(Merlet 1989). At constant orientation its determinant is a cubic in the platform position
(Mayer St-Onge & Gosselin 2000), so at constant height the locus is a cubic curve in x, y.

Level (the nominal orientation) the determinant keeps one sign over the whole reachable
slice at 0.9 m (no actuator singularity there: tests/test_slices.py checks a turn of 0.3
rad about the vertical the same way), so the slice here is tilted and turned: roll -0.4,
pitch 0.6, yaw -1.5 rad, a generic orientation whose cubic crosses the reachable slice in
two curved branches, one on each side of the nominal (x, y) (at some orientations the
reachable part is one nearly straight arc, a weaker test of completeness).

Everything true here is computed from the URDF's numbers (base joint positions A_i,
platform joint positions in the platform frame) with numpy: the platform pose of a
configuration by this file's own forward kinematics of leg 1, the locus by root finding on
lines, the distance to it by constrained minimisation; not by the code under test.
"""

from __future__ import annotations

import functools
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from conftest import MODELS
from geometry import segments_distance
from scipy.optimize import brentq, minimize

import closedchain as cc
from closedchain.holds import parse_holds

SPEC = MODELS / "stewart_gough" / "stewart_gough.toml"
Z = 0.9  # [m] the nominal height
RPY = (0.6, -0.6, 0.7)  # [rad] roll, pitch, yaw held: R = Rz(yaw) Ry(pitch) Rx(roll)
HOLD = [f"z={Z}", f"roll={RPY[0]}", f"pitch={RPY[1]}", f"yaw={RPY[2]}"]
STROKE = (0.1, 3.0)  # [m] the prismatic legs' limits in the URDF
RESOLUTION = 12  # low: the scan took 45-58 s on a loaded 2-core machine
SPAN = (-3.2, 3.2)  # [m] beyond the reachable slice (legs ≤ 3 m from a base of radius 1 m)


def _origins() -> dict[str, np.ndarray]:
    """The URDF's joint origins [m], checked to carry no rotation (the forward kinematics
    below assume none)."""
    root = ET.parse(SPEC.with_suffix(".urdf")).getroot()
    out = {}
    for j in root.iter("joint"):
        o = j.find("origin")
        assert o is not None and [float(v) for v in o.get("rpy", "0 0 0").split()] == [0, 0, 0]
        out[j.get("name", "")] = np.array([float(v) for v in o.get("xyz", "0 0 0").split()])
    return out


_O = _origins()
A = np.array([_O[f"u{i}x"] for i in range(1, 7)])  # base joints, world frame [m]
# platform joints in the platform frame [m]: leg 1's spherical joint is the platform body's
# origin, the platform frame sits at platform_fixed's offset from it
P = np.array([-_O["platform_fixed"], *(_O[f"platform_joint{i}_fixed"] for i in range(2, 7))])


def _rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


R_HELD = _rz(RPY[2]) @ _ry(RPY[1]) @ _rx(RPY[0])


def platform_pose(j: dict[str, float]) -> tuple[np.ndarray, np.ndarray]:
    """Platform frame position [m] and rotation from joint values [rad, m], along leg 1:
    universal joint (x then y) at A_1, prismatic leg along its z, spherical joint (x, y, z)
    at its end."""
    R_leg = _rx(j["u1x"]) @ _ry(j["u1y"])
    S1 = A[0] + R_leg @ np.array([0.0, 0.0, j["p1"]])
    R = R_leg @ _rx(j["s1x"]) @ _ry(j["s1y"]) @ _rz(j["s1z"])
    return S1 + R @ _O["platform_fixed"], R


def plucker_det(x: float, y: float) -> float:
    """det of the six leg lines' Plücker rows (u_i, A_i × u_i), unit u_i = (B_i − A_i)/|·|,
    B_i = t + R p_i, at the platform position (x, y, Z) [m] and the held orientation."""
    B = np.array([x, y, Z]) + P @ R_HELD.T
    d = B - A
    u = d / np.linalg.norm(d, axis=1, keepdims=True)
    return float(np.linalg.det(np.hstack([u, np.cross(A, u)])))


def plucker_dets(xy: np.ndarray) -> np.ndarray:
    """:func:`plucker_det` at many positions: ``xy`` (..., 2) [m] -> (...)."""
    pos = np.concatenate([xy, np.full((*xy.shape[:-1], 1), Z)], axis=-1)[..., None, :]
    d = pos + P @ R_HELD.T - A
    u = d / np.linalg.norm(d, axis=-1, keepdims=True)
    return np.asarray(np.linalg.det(np.concatenate([u, np.cross(A, u)], axis=-1)))


def off_locus(x: float, y: float, eps: float = 1e-6) -> float:
    """|det| / |∇det| [m]: to first order, the distance from (x, y) to the locus."""
    g = np.array([plucker_det(x + eps, y) - plucker_det(x - eps, y),
                  plucker_det(x, y + eps) - plucker_det(x, y - eps)]) / (2 * eps)
    return abs(plucker_det(x, y)) / float(np.linalg.norm(g))


def reachable(x: float, y: float, margin: float = 0.0) -> bool:
    """Every leg length within the stroke (less a margin [m]) at (x, y, Z)."""
    n = np.linalg.norm(np.array([x, y, Z]) + P @ R_HELD.T - A, axis=1)
    return bool(np.all((n > STROKE[0] + margin) & (n < STROKE[1] - margin)))


@functools.cache
def locus_points(n: int = 65) -> np.ndarray:
    """Reachable points (x, y) [m] of the locus: the roots of the determinant on n vertical
    and n horizontal lines across the slice (sign changes on a 0.01 m grid, then Brent)."""
    out = []
    fine = np.linspace(*SPAN, 641)
    for c in np.linspace(*SPAN, n):
        for vertical in (True, False):
            def f(t: float, c: float = c, vertical: bool = vertical) -> float:
                return plucker_det(c, t) if vertical else plucker_det(t, c)
            line = np.column_stack([np.full_like(fine, c), fine])
            vals = plucker_dets(line if vertical else line[:, ::-1])
            for t0, t1, f0, f1 in zip(fine[:-1], fine[1:], vals[:-1], vals[1:], strict=True):
                if f0 * f1 < 0:
                    t = brentq(f, t0, t1, xtol=1e-13)
                    p = (c, t) if vertical else (t, c)
                    if reachable(*p, margin=0.03):
                        out.append(p)
    return np.array(out)


@pytest.fixture(scope="module")
def sliced() -> tuple[cc.Mechanism, cc.ScanResult]:
    mech = cc.load(SPEC)
    return mech, cc.scan(mech, resolution=RESOLUTION, quiet=True,
                         hold=parse_holds(HOLD, mech))


def poses(mech: cc.Mechanism, Q: np.ndarray) -> np.ndarray:
    """Platform positions (x, y) [m] of configurations, by :func:`platform_pose`, checked to
    be on the held slice (height and orientation to 1e-9)."""
    C = mech.coordinates(Q)
    out = []
    for row in C:
        t, R = platform_pose(dict(zip(mech.joint_names, map(float, row), strict=True)))
        assert abs(t[2] - Z) < 1e-9 and np.abs(R - R_HELD).max() < 1e-9
        out.append(t[:2])
    return np.array(out)


def actuator_polylines(mech: cc.Mechanism, r: cc.ScanResult) -> list[np.ndarray]:
    return [poses(mech, b.q) for b in r.singular_branches
            if "actuator" in b.types and len(b.q) > 1]


def test_geometry_of_the_test_is_the_urdfs():
    """The URDF read here closes at the nominal pose: every leg's platform joint, placed
    by leg 1's forward kinematics, is at its leg's length p_i from its base joint; and the
    nominal platform is level at Z."""
    mech = cc.load(SPEC)
    q0 = cc.assemble_nominal(mech).q
    j = dict(zip(mech.joint_names, map(float, mech.coordinates(q0[None])[0]), strict=True))
    t, R = platform_pose(j)
    assert abs(t[2] - Z) < 1e-6 and np.abs(R - np.eye(3)).max() < 1e-6
    legs = np.linalg.norm(t + P @ R.T - A, axis=1)
    assert legs == pytest.approx([j[f"p{i}"] for i in range(1, 7)], abs=1e-9)


def test_leg_one_spherical_joint_is_far_from_gimbal_lock_on_the_slice():
    """The URDF's spherical joint on leg 1 is three revolutes (x, y, z): at s1y = ±π/2 they
    lose a rank and, with the legs locked, turn without moving the platform -- an actuator
    singularity of this chain (Park & Kim) that is not one of the Gough–Stewart's, and not
    on the Plücker locus. At other orientations (roll -0.4, pitch 0.6, yaw -1.5 at 0.9 m,
    say) the reachable slice crosses it and the scan rightly reports it; on this slice it
    does not: |sin s1y| = |(R_leg x̂)·(R ẑ)| stays below 0.9 everywhere reachable (the leg's
    universal joint from the leg direction d: Rx(a) Ry(b) ẑ = d, b = asin d_x,
    a = atan2(−d_y, d_z)), so the Plücker determinant is the whole actuator locus here."""
    g = np.linspace(*SPAN, 129)
    worst = 0.0
    for x in g:
        for y in g:
            if not reachable(x, y):
                continue
            d = np.array([x, y, Z]) + R_HELD @ P[0] - A[0]
            d /= np.linalg.norm(d)
            a, b = math.atan2(-d[1], d[2]), math.asin(d[0])
            worst = max(worst, abs(float((_rx(a) @ _ry(b))[:, 0] @ R_HELD[:, 2])))
    assert worst < 0.9


def test_the_slice_is_mobility_two_and_has_actuator_curves(sliced):
    mech, r = sliced
    assert r.slice_mobility == 2 and r.mobility == 6
    poses(mech, r.cover.q)  # the whole cover keeps the holds
    assert r.counts()["actuator"]["branches"] >= 1
    assert r.counts()["configuration_space"] == {"points": 0, "branches": 0}


def test_every_traced_actuator_sample_is_on_the_plucker_locus(sliced):
    """Each traced sample's platform position is within 1e-6 m of the locus, to first order
    (|det| / |∇det|). Samples are Newton-converged to ~1e-10 on the extended system, so the
    true offset is far smaller; a sample off the locus by a tracing step (h ≈ 2π/12 in the
    joints, centimetres here) would be 4 orders of magnitude above this bound."""
    mech, r = sliced
    pts = np.vstack(actuator_polylines(mech, r))
    assert len(pts) >= 20
    worst = max(off_locus(x, y) for x, y in pts)
    assert worst < 1e-6


def curvature(x: float, y: float, e: float = 1e-4) -> float:
    """Curvature [1/m] of the locus det = 0 at a point of it (implicit curve: |f_xx f_y² −
    2 f_xy f_x f_y + f_yy f_x²| / |∇f|³, central differences)."""
    f = plucker_det
    fx, fy = (f(x + e, y) - f(x - e, y)) / (2 * e), (f(x, y + e) - f(x, y - e)) / (2 * e)
    fxx = (f(x + e, y) - 2 * f(x, y) + f(x - e, y)) / e**2
    fyy = (f(x, y + e) - 2 * f(x, y) + f(x, y - e)) / e**2
    fxy = (f(x + e, y + e) - f(x + e, y - e) - f(x - e, y + e) + f(x - e, y - e)) / (4 * e * e)
    return abs(fxx * fy**2 - 2 * fxy * fx * fy + fyy * fx**2) / math.hypot(fx, fy) ** 3


def test_every_reachable_locus_point_is_near_a_traced_branch(sliced):
    """Completeness: every root of the determinant on the test lines, inside the reachable
    slice (3 cm from the stroke limits), lies near a traced actuator polyline -- within the
    chord sag of the polylines, s²/(8ρ) for samples s apart on an arc of radius ρ, with s
    the largest step of the traced polylines and ρ the locus' smallest radius of curvature
    at the roots, and a factor 1.5 for curvature between the roots (at resolution 12: s ≈
    0.3 m, ρ ≈ 0.49 m, about 3 cm). The two branches are ≳ 0.5 m apart: one that is not
    traced misses by far more."""
    mech, r = sliced
    polylines = actuator_polylines(mech, r)
    pts = locus_points()
    assert len(pts) > 40
    step = max(float(np.linalg.norm(np.diff(Pl, axis=0), axis=1).max()) for Pl in polylines)
    assert step < 0.4  # the traced samples are no sparser than at resolution 12
    rho = 1 / max(curvature(*p) for p in pts)
    tol = 1.5 * step**2 / (8 * rho)
    far = [p for p in pts if min(segments_distance(p, Pl) for Pl in polylines) > tol]
    assert not far, f"{len(far)} of {len(pts)} locus points beyond {tol:.3g} m, e.g. {far[:3]}"


def test_free_radius_is_the_distance_to_the_locus(sliced):
    """The largest singularity-free disk around the nominal (x, y): the distance to the
    reachable locus, minimised on det = 0 by SLSQP from the nearest locus points (to 1e-6
    m: the code refines its nearest sample to the foot of the perpendicular by Newton along
    the locus)."""
    mech, r = sliced
    q0 = cc.assemble_nominal(mech).q
    t, _ = platform_pose(dict(zip(mech.joint_names, map(float, mech.coordinates(q0[None])[0]),
                                  strict=True)))
    centre = t[:2]
    pts = locus_points()
    best = math.inf
    for p0 in pts[np.argsort(np.linalg.norm(pts - centre, axis=1))[:8]]:
        res = minimize(lambda p: float(np.sum((p - centre) ** 2)), p0, method="SLSQP",
                       constraints=[{"type": "eq", "fun": lambda p: plucker_det(*p)}],
                       options={"ftol": 1e-15, "maxiter": 200})
        if res.success and reachable(*res.x) and off_locus(*res.x) < 1e-9:
            best = min(best, float(np.sqrt(res.fun)))
    assert math.isfinite(best) and r.free_radius is not None
    assert r.free_radius == pytest.approx(best, abs=1e-6)
