"""The Delta robot at constant height (``scan --hold z=-0.3``) against the geometry of its
rods.

With the three arms locked, each of the six rods (a universal joint at the elbow bar, a
ball joint at the platform) keeps its two ends at the rod's length: six distance
constraints on the platform. The platform can move -- an actuator (Type II) singularity
-- exactly where the six rod lines are linearly dependent: the 6×6 matrix of their
Plücker coordinates (unit direction u_j, moment T_j × u_j at the rod's tip T_j) is
singular. That covers every assembly mode of the slice, the level platform of the robot
in use and the tilted and upside-down ones of the ideal joints alike. With the platform
level, each arm's two rods are parallel and the determinant factorises: det[s_i] (three
forearms parallel to one plane: the platform translates) times det[t_i × s_i] (the
parallelograms' planes through one line: it tilts, where the level sheet meets a tilted
one -- a configuration-space singularity too).

Everything true here is computed from the numbers of scripts/make_models.py (base and
platform radii, arm and rod lengths, the joints' axes) with numpy (tests/geometry.py):
the rods of a configuration by this file's own forward kinematics, the platform's pose by
fitting its attachment points to the rods' tips, the locus's nearest point by constrained
minimisation; not by the code under test.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from conftest import MODELS
from geometry import (
    DELTA,
    delta_elbow_ends,
    delta_forearms,
    delta_line_det,
    delta_mode_barriers,
    delta_platform,
    delta_platform_offsets,
    delta_q,
    delta_rods,
    free_disk,
    segments_distance,
)
from held_assemblies import far_assemblies
from scipy.optimize import brentq, minimize
from scipy.spatial.transform import Rotation

import closedchain as cc
from closedchain.holds import parse_holds
from closedchain.scan.detect import curve_distances

SPEC = MODELS / "delta" / "delta.toml"
Z = -0.3  # [m] below the base: the three forearms are parallel on a circle of radius 0.125
RESOLUTION = 16  # 39-53 s on this project's 2-core machine (24: 59-68 s)
W3 = DELTA["width"] ** 3  # the determinant's scale: each arm's two rods are 0.05 m apart


@pytest.fixture(scope="module")
def sliced():
    mech = cc.load(SPEC)
    return mech, cc.scan(mech, hold=parse_holds([f"z={Z}"], mech), resolution=RESOLUTION)


def rods(mech: cc.Mechanism, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return delta_rods(mech.coordinates(Q), mech.joint_names)


def test_every_sample_holds_the_height_and_closes(sliced):
    mech, r = sliced
    assert r.slice_mobility == 2 and r.mobility == 3
    for Q in [r.cover.q] + [b.q for b in r.singular_branches]:
        E, T = rods(mech, Q)
        c, R = delta_platform(T)
        assert np.abs(np.linalg.norm(T - E, axis=2) - DELTA["fore"]).max() < 1e-9
        fit = c[:, None] + np.einsum("kab,jb->kja", R, delta_platform_offsets())
        assert np.abs(T - fit).max() < 1e-9  # the tips are the platform's points
        assert np.abs(c[:, 2] - Z).max() < 1e-9


def test_every_traced_actuator_sample_is_on_the_rod_line_locus(sliced):
    """Soundness, over every assembly mode: the Plücker determinant vanishes at each
    actuator-singular sample (to 1e-9 of its scale; across the slice's cover its median is
    ≈ 1e-2 of it), and the level ones are where three forearms are parallel to a plane or
    the parallelograms' planes pass through one line."""
    mech, r = sliced
    act = [b for b in r.singular_branches if "actuator" in b.types]
    assert len(act) >= 10 and sum(len(b.q) for b in act) > 300
    typical = np.median(np.abs(delta_line_det(*rods(mech, r.cover.q)))) / W3
    assert typical > 1e-3
    level = 0
    for b in act:
        E, T = rods(mech, b.q)
        assert np.abs(delta_line_det(E, T)).max() / W3 < 1e-9
        _, R = delta_platform(T)
        flat = np.abs(R[:, 2, 2] - 1.0) < 1e-12
        s = (T - E)[flat][:, ::2] / DELTA["fore"]  # one rod of each arm
        t = np.array([[-math.sin(a), math.cos(a), 0.0] for a in np.radians([0, 120, 240])])
        both = np.abs(np.linalg.det(s)) * np.abs(np.linalg.det(np.cross(t, s)))
        assert np.all(both < 1e-12)
        level += int(flat.sum())
    assert level > 20  # the robot's own, level platform: on the locus too


PHI = np.radians([0, 120, 240])
T_HAT = np.column_stack([-np.sin(PHI), np.cos(PHI), np.zeros(3)])


def level_factors(x: np.ndarray, y: np.ndarray, elbows: tuple[int, int, int]
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """det[s_i] and det[t_i × s_i] (unit forearms s_i) of the level platform at (x, y, Z) in
    a working mode (``delta_forearms``, as ``delta_q``), and each point's largest |K/R|
    over the arms (≥ 1: an arm cannot reach)."""
    _, S, reach = delta_forearms(np.stack([x, y, np.full_like(x, Z)], axis=-1), elbows)
    S = S / np.linalg.norm(S, axis=-1, keepdims=True)
    return np.linalg.det(S), np.linalg.det(np.cross(T_HAT, S)), reach


def level_locus(n: int = 21, fine: int = 401) -> list[tuple[np.ndarray, dict[str, float]]]:
    """Points of the level platform's actuator locus in the slice, in each of the eight
    working modes, by root finding of either factor on lines x = c and y = c: where every
    arm reaches with a margin (|K/R| < 0.97) and the universal and ball joints bend less
    than 1 rad (inside the URDF's ±π/3). Each with its joint values (``delta_q``)."""
    out = []
    t = np.linspace(-0.5, 0.5, fine)
    for el in itertools.product((0, 1), repeat=3):
        for c in np.linspace(-0.5, 0.5, n):
            for vertical in (True, False):
                for which in (0, 1):
                    def f(u: float, c: float = c, vertical: bool = vertical,
                          which: int = which, el: tuple = el) -> float:
                        x, y = (np.array(c), np.array(u)) if vertical else (np.array(u),
                                                                           np.array(c))
                        return float(level_factors(x, y, el)[which])
                    xs, ys = (np.full(fine, c), t) if vertical else (t, np.full(fine, c))
                    F = level_factors(xs, ys, el)
                    vals = np.where(F[2] < 1, F[which], np.nan)
                    for k in np.flatnonzero(vals[:-1] * vals[1:] < 0).tolist():
                        u = brentq(f, t[k], t[k + 1], xtol=1e-13)
                        x, y = (c, u) if vertical else (u, c)
                        if level_factors(np.array(x), np.array(y), el)[2] > 0.97:
                            continue
                        v = delta_q([x, y, Z], el)
                        bend = max(abs(v[j]) for j in v if j[0] == "r" and j.endswith("2"))
                        if bend < 1.0 and abs(v["s1x"]) < 1.0:
                            out.append((np.array([x, y]), v))
    return out


def test_the_level_locus_lies_on_traced_branches_of_its_working_mode(sliced):
    """Completeness, for the robot's own level platform: the points of its locus in every
    working mode -- among them the circle of radius 0.125 where two or three forearms are
    parallel, on which those arms' angles stay fixed (a1 among them: no cover curve at
    another a1 crosses it) -- lie within 2.5 cm (the samples' spacing at this resolution)
    of a traced actuator branch in the same mode (arm angles within 0.15 rad). All but a
    few near the workspace's rim (0.41 m from the centre, arms almost stretched: 10 of 92
    at this resolution, 4 within 2 cm at 24); with the cover's seeds carried one way only,
    50 were missed, most of them on the circle."""
    mech, r = sliced
    pts = level_locus()
    assert len(pts) > 60
    names = mech.joint_names
    polys = []
    for b in r.singular_branches:
        if "actuator" in b.types and len(b.q) > 1:
            C = mech.coordinates(b.q)
            c, _ = delta_platform(delta_rods(C, names)[1])
            polys.append((c[:, :2], C[:, [names.index(f"a{i}") for i in (1, 2, 3)]]))
    far = []
    for xy, v in pts:
        a = np.array([v["a1"], v["a2"], v["a3"]])
        best = math.inf
        for P, A in polys:
            same = np.abs(np.angle(np.exp(1j * (A - a)))).max(axis=1) < 0.15
            for k in np.flatnonzero(same).tolist():  # a sample, and its segments on
                seg = P[k:k + 2] if k + 1 < len(P) and same[k + 1] else P[k:k + 1]
                best = min(best, segments_distance(xy, seg) if len(seg) > 1
                           else float(np.linalg.norm(seg[0] - xy)))
        if best > 2.5e-2:
            far.append(xy)
    assert len(far) <= 0.12 * len(pts), f"{len(far)} of {len(pts)} missed, e.g. {far[:4]}"
    assert all(np.hypot(*xy) > 0.39 for xy in far), far


def rim_points(mech: cc.Mechanism, n: int = 21, fine: int = 401
               ) -> list[tuple[np.ndarray, dict[str, float], int, tuple[int, int, int]]]:
    """Points of the level platform's rim in the slice: arm i stretched or folded (|K/R| = 1,
    its two elbow roots one), by root finding on lines x = c and y = c, in each mode of the
    other two arms, where those reach with a margin (|K/R| < 0.97) and every joint is within
    the URDF's limits. Each with its joint values (``delta_q``), the arm and the mode."""
    out = []
    t = np.linspace(-0.6, 0.6, fine)
    for i, el in itertools.product(range(3), itertools.product((0, 1), repeat=3)):
        if el[i]:
            continue  # arm i at its double root: either root is the same
        for c, vertical in itertools.product(np.linspace(-0.6, 0.6, n), (True, False)):
            def f(u: float, c: float = c, vertical: bool = vertical, i: int = i,
                  el: tuple[int, int, int] = el) -> float:
                xy = (c, u) if vertical else (u, c)
                return float(arm_reach(*xy, el)[i] - 1)
            g = arm_reach(*((np.full(fine, c), t) if vertical else (t, np.full(fine, c))), el)
            vals = np.where(np.delete(g, i, axis=-1).max(axis=-1) < 0.97, g[:, i] - 1, np.nan)
            for k in np.flatnonzero(vals[:-1] * vals[1:] < 0).tolist():
                u = brentq(f, t[k], t[k + 1], xtol=1e-13)
                xy = np.array((c, u) if vertical else (u, c))
                v = delta_q([*xy, Z], el)
                if in_limits(mech, v):
                    out.append((xy, v, i, el))
    return out


def arm_reach(x, y, el: tuple[int, int, int]) -> np.ndarray:
    """Each arm's |K/R| at the level platform's (x, y, Z), (..., 3)."""
    P = np.stack(np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float),
                                     np.asarray(Z, float)), axis=-1)
    return delta_forearms(P, el, per_arm=True)[2]


def in_limits(mech: cc.Mechanism, v: dict[str, float]) -> bool:
    return mech.in_limits(mech.q_from_values(v), 1e-12)


def rim_arc_a1(mech: cc.Mechanism, xy: np.ndarray, i: int, el: tuple[int, int, int],
               dpsi: float = 0.002) -> tuple[float, float]:
    """The range of a1 [rad] over the rim arc through ``xy`` (arm i's |K/R| = 1, followed in
    steps of ``dpsi`` in the polar angle of (x, y)) while every joint is within its limits
    and the other arms reach."""
    rho0, psi0 = float(np.hypot(*xy)), float(np.arctan2(xy[1], xy[0]))
    a1 = []
    for sign in (1, -1):
        rho, psi = rho0, psi0
        while True:
            def f(rho: float, psi: float = psi) -> float:
                return float(arm_reach(rho * math.cos(psi), rho * math.sin(psi), el)[i] - 1)
            brackets = [(rho - d, rho + d) for d in (0.005, 0.01, 0.02)]
            ab = next(((a, b) for a, b in brackets if f(a) * f(b) < 0), None)
            if ab is None:
                break
            rho = brentq(f, *ab, xtol=1e-13)
            x, y = rho * math.cos(psi), rho * math.sin(psi)
            v = delta_q([x, y, Z], el)
            if np.delete(arm_reach(x, y, el), i).max() >= 1 or not in_limits(mech, v):
                break
            a1.append(v["a1"])
            psi += sign * dpsi
    return min(a1), max(a1)


def test_the_level_rim_lies_on_traced_end_effector_branches(sliced):
    """Completeness of the end-effector (Type I) set for the level platform: where an arm
    is stretched or folded (``rim_points``) it turns with the platform held, so J_e T loses
    rank there. Every rim point whose arc (the rim within the joint limits, ``rim_arc_a1``)
    crosses one of the cover's held a1 values lies within one step (joint space) of a
    traced end-effector branch. The others lie on arcs between two consecutive a1 values,
    ended by the joint limits at both ends (arms folded inwards: 0.015 or 0.002 rad of a1
    against the grid's 0.39 rad step), which no cover curve crosses; the limit boundaries
    traced from the cover's ends (:mod:`closedchain.scan.boundary`) find most of them:
    3 of the 28 points are missed at this resolution (15 before the boundaries were
    traced), none at the default (13 before).
    """
    mech, r = sliced
    pts = rim_points(mech)
    assert len(pts) >= 12
    h = r.cover.step
    assert r.cover.slice_joint == "a1"
    held = np.unique(np.round(mech.coordinates(r.cover.q)[:, mech.joint_names.index("a1")],
                              9))
    ee = [b.q for b in r.singular_branches if "end_effector" in b.types]
    assert ee, "no end-effector branch traced"
    EE = np.concatenate(ee)
    crossed, missed = [], []
    for xy, v, i, el in pts:
        lo, hi = rim_arc_a1(mech, xy, i, el)
        d = mech.distances(mech.q_from_values(v), EE).min() / h
        if ((held >= lo) & (held <= hi)).any():
            crossed.append(d)
        elif d > 1:
            missed.append((xy, i, el, round(lo, 4), round(hi, 4)))
    assert len(crossed) >= 12 and max(crossed) < 1, crossed
    assert len(missed) <= 3, missed


#: A configuration of the Delta at z = -0.39045 m (a slice of its default stack) near an
#: actuator arc that lies between two held values of a1 (a1 = a3 along it, arm 2 turning
#: by 0.8 rad) with both ends at s1x's lower bound [rad].
CORNER_ARC = {"a1": 2.41886, "r1m1": 0.19017, "r1m2": -0.14902, "r1p1": 0.08612,
              "r1p2": -0.2964, "s1y": 0.92751, "s1x": -0.8924, "s1z": 2.16474, "a2": 1.98653,
              "r2m1": -0.017, "r2m2": 0.94767, "r2p1": -0.017, "r2p2": 0.94767, "a3": 2.41886,
              "r3m1": -1.69054, "r3m2": -0.54682, "r3p1": -1.68305, "r3p2": -0.7256}


def test_an_actuator_arc_reached_only_from_a_corner_of_the_limit_boundaries():
    """Completeness where no cover curve leads: at z = -0.39045 m, with a2 held at 1.98653,
    the rod-line determinant changes sign between a1 = 2.40886 and 2.42886 (both closed on
    the loops inside the limits; its root by Brent's method), so an actuator arc crosses
    there. It lies between two of the cover's held a1 values and ends on s1x's lower
    bound, a boundary no cover curve ends on; the boundaries traced from the corners of
    those traced before (closedchain.scan.boundary.CORNER_ROUNDS) reach it. Within 0.26 h
    of a traced actuator branch at this resolution; 2.73 h without the corners."""
    from scipy.optimize import brentq

    from closedchain.assembly import assemble
    from closedchain.holds import HoldEquations

    mech = cc.load(SPEC)
    z = ["z=-0.39045"]
    slice_eqs = HoldEquations(mech, parse_holds(z, mech))

    def at(a1: float) -> np.ndarray:
        res = assemble(mech, mech.q_from_values({**CORNER_ARC, "a1": a1}), hold=["a1", "a2"],
                       extra=slice_eqs)
        assert res.is_closed() and mech.in_limits(res.q), a1
        return res.q

    def det(a1: float) -> float:
        return float(delta_line_det(*rods(mech, at(a1)[None]))[0] / W3)

    lo, hi = CORNER_ARC["a1"] - 0.01, CORNER_ARC["a1"] + 0.01
    assert det(lo) * det(hi) < 0
    root = at(brentq(det, lo, hi, xtol=1e-12))
    r = cc.scan(mech, hold=parse_holds(z, mech), resolution=RESOLUTION)
    held = np.unique(np.round(mech.coordinates(r.cover.q)[:, mech.joint_names.index("a1")],
                              9))
    assert not ((held > lo) & (held < hi)).any()  # no cover curve crosses it
    A = np.concatenate([b.q for b in r.singular_branches if "actuator" in b.types])
    assert mech.distances(root, A).min() < 0.5 * r.cover.step


def test_every_assembly_at_a_held_value_lies_on_the_cover(sliced):
    """Completeness of the cover itself: 4,000 random guesses, each with a1 set to one of
    the cover's held values, closed on the loops with z and a1 held; each of those inside
    the joint limits lies within 1.5 h (the cover's own "reached" radius) of a cover sample
    at its a1. Before the cover was completed from its limit boundaries' crossings of the
    held values (closedchain.scan.boundary.complete_cover), 9 of 219 lay 2.8-7.0 h away:
    pieces of slices cut off by the limits, which no seed met."""
    mech, r = sliced
    closed, far = far_assemblies(mech, r)
    assert closed > 150
    assert not far, far


def test_no_branch_repeats_another(sliced):
    """Every branch adds at least two samples farther than h/2 from every other branch of
    its type: a singular curve traced from the cover and again from a limit boundary (its
    first tracing stopped short of the bound) is one branch, not two."""
    mech, r = sliced
    h = r.cover.step
    B = r.singular_branches
    C = [mech.coordinates(b.q) for b in B]
    box = [(c.min(axis=0) - h, c.max(axis=0) + h) for c in C]
    repeats = []
    for (i, a), (j, b) in itertools.permutations(enumerate(B), 2):
        if a.traced != b.traced or np.any(C[j].min(axis=0) > box[i][1]) \
                or np.any(C[j].max(axis=0) < box[i][0]):
            continue
        if int((curve_distances(mech, b.q, a.q, a.closed) > 0.5 * h).sum()) < 2:
            repeats.append((j, i))
    assert len(B) > 150 and not repeats, repeats


def test_the_rod_line_determinant_changes_sign_only_near_traced_branches(sliced):
    """Completeness in every mode the cover reached, tilted ones too (no closed form
    enumerates those): wherever the Plücker determinant of the rod lines changes sign
    between two consecutive samples of a cover curve, a traced actuator branch passes
    within one step. All but a few: 3 of 178 at this resolution (tilted platforms near the
    rim, σ_a ≈ 1e-2 at both samples; 3 of 280 at resolution 24)."""
    mech, r = sliced
    d = delta_line_det(*rods(mech, r.cover.q))
    cur = np.asarray(r.cover.curve)
    Q = r.cover.q
    B = np.concatenate([b.q for b in r.singular_branches if "actuator" in b.types])
    h = 2 * math.pi / RESOLUTION
    i = np.flatnonzero((cur[:-1] == cur[1:]) & (d[:-1] * d[1:] < 0))
    assert len(i) > 100
    far = [k for k in i.tolist()
           if min(mech.distances(Q[k], B).min(), mech.distances(Q[k + 1], B).min()) > h]
    assert len(far) <= 0.03 * len(i), f"{len(far)} of {len(i)} sign changes missed"


def test_slice_points_classify_as_the_mechanism(sliced):
    """A slice's branches carry the types that ``analyze`` gives the unheld mechanism."""
    mech, r = sliced
    for b in r.singular_branches:
        for c in cc.classify_batch(mech, b.q[:: max(1, len(b.q) // 3)], r.generic):
            assert c.types == b.types and c.mobility == 3


def test_free_radius_is_the_distance_to_the_rod_line_locus(sliced):
    """The largest singularity-free disk around the nominal (x, y) = (0, 0): minimise x² + y²
    over platform poses at z = Z and arm angles with six rods of the rod's length and a
    singular Plücker matrix, from the traced actuator samples nearest the centre."""
    mech, r = sliced
    P = delta_platform_offsets()
    d = DELTA

    def pose(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Elbow ends and rod tips of (x, y, rotation vector, arm angles)."""
        tips = np.array([v[0], v[1], Z]) + P @ Rotation.from_rotvec(v[2:5]).as_matrix().T
        return delta_elbow_ends(v[None, 5:8])[0], tips

    def lengths(v: np.ndarray) -> np.ndarray:
        E, T = pose(v)
        return np.linalg.norm(T - E, axis=1) - d["fore"]

    def det(v: np.ndarray) -> float:
        E, T = pose(v)
        return float(delta_line_det(E[None], T[None])[0]) / W3

    starts = []
    for b in r.singular_branches:
        if "actuator" not in b.types:
            continue
        _, T = rods(mech, b.q)
        c, R = delta_platform(T)
        for k in np.argsort(np.hypot(c[:, 0], c[:, 1]))[:2]:
            w = Rotation.from_matrix(R[k]).as_rotvec()
            a = mech.coordinates(b.q[k:k + 1])[0][[mech.joint_names.index(f"a{i}")
                                                  for i in (1, 2, 3)]]
            starts.append((math.hypot(c[k, 0], c[k, 1]), np.concatenate([c[k, :2], w, a])))
    starts.sort(key=lambda s: s[0])
    best = math.inf
    for _, v0 in starts[:6]:
        assert np.abs(lengths(v0)).max() < 1e-9 and abs(det(v0)) < 1e-9  # a locus point
        res = minimize(lambda v: v[0] ** 2 + v[1] ** 2, v0, method="SLSQP",
                       constraints=[{"type": "eq", "fun": lengths},
                                    {"type": "eq", "fun": lambda v: [det(v)]}],
                       options={"ftol": 1e-14, "maxiter": 300})
        if res.success and np.abs(lengths(res.x)).max() < 1e-9 and abs(det(res.x)) < 1e-9:
            best = min(best, math.hypot(res.x[0], res.x[1]))
    assert r.free_radius is not None and 0 < r.free_radius < 0.125
    assert r.free_radius == pytest.approx(best, abs=2e-4)


def test_mode_free_radius_is_the_nominal_working_modes_disk(sliced):
    """In the robot's own mode (the level platform, every elbow as at the nominal) the disk
    ends at the circle where the parallelograms' planes pass through one line
    (det[t_i × s_i] = 0, 0.1250 m; ``geometry.free_disk`` along rays): not at the 1.7 mm
    of ``free_radius``, which avoids every mode's locus. Configurations within 1.5 µm of
    the circle have an actuator σ_min below the tolerance, so the scan's disk ends there."""
    mech, r = sliced
    c = delta_platform(rods(mech, r.nominal[None])[1])[0][0, :2]
    expected = free_disk(delta_mode_barriers(Z), c, 0.6, n=24)
    assert r.free_radius is not None and r.free_radius < 0.01
    assert r.mode_free_radius is not None
    assert r.mode_free_radius == pytest.approx(expected, abs=5e-6)
    assert r.mode_free_radius <= expected
