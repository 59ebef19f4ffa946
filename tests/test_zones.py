"""The singularity-free disk in the robot's own mode (closedchain.scan.zones) against the
geometry of the Delta and of the 3-RRR.

The Delta's level platform, in the nominal's working mode (every elbow root 0 of
tests/geometry.py's ``delta_forearms``), is singular where det[s_i] or det[t_i × s_i]
vanishes, cannot go past where an arm is stretched or folded, and stops at its joints'
limits. The disk's radius is the first of those met along rays from the centre, minimised
over the rays' angle (``geometry.free_disk``) -- numpy and scipy on the numbers of
scripts/make_models.py, not the code under test.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from conftest import MODELS
from geometry import (
    DELTA,
    RRR,
    circle_intersections,
    delta_forearms,
    delta_mode_barriers,
    delta_platform,
    delta_q,
    delta_rods,
    free_disk,
    three_rrr_points,
)

import closedchain as cc
from closedchain.assembly import assemble, assemble_nominal
from closedchain.constraints import kinematics_batch
from closedchain.holds import HoldEquations, parse_holds
from closedchain.linalg import row_space
from closedchain.scan import zones
from closedchain.scan.cover import JointLimits
from closedchain.scan.results import SingularBranch

SPEC = MODELS / "delta" / "delta.toml"


@pytest.fixture(scope="module")
def delta():
    mech = cc.load(SPEC)
    generic = cc.generic_ranks(mech)
    q0 = assemble_nominal(mech).q
    P = row_space(kinematics_batch(mech, q0[None], scaled=True).H[0], generic.constraint)
    return mech, generic, q0, P


def centre(delta) -> np.ndarray:
    """The nominal platform's (x, y) as the spec's joint values put it (from its rods)."""
    mech, _, q0, _ = delta
    return delta_platform(delta_rods(mech.coordinates(q0[None]), mech.joint_names)[1])[0][0, :2]


def disk_in_mode(mech: cc.Mechanism, generic: cc.GenericRanks, hold: list[str],
                 q0: np.ndarray, P: np.ndarray, step: float, h: float, **kw) -> float | None:
    """``zones.mode_free_radius`` of the slice ``hold`` about the nominal ``q0``."""
    lim = JointLimits(mech)
    at = zones.slice_centre(mech, generic, parse_holds(hold, mech), q0, lim)
    assert at is not None
    return zones.mode_free_radius(mech, generic, at, P, step, h, cc.DEFAULT_TOL, lim, **kw)


def radius(delta, z: float, **kw) -> float | None:
    mech, generic, q0, P = delta
    return disk_in_mode(mech, generic, [f"z={z}"], q0, P, 0.01, 2 * math.pi / 48, **kw)


@pytest.mark.parametrize("z, what", [(-0.35, "limit"), (-0.4, "det[s_i]")])
def test_delta_disk_in_the_nominal_mode_is_the_geometric_one(delta, z, what):
    """At the nominal height the disk ends at the joints' limits (0.3897 m); 5 cm lower,
    where three forearms become parallel to a plane (0.3617 m), just inside the rim."""
    barriers = delta_mode_barriers(z)
    c = centre(delta)
    expected = free_disk(barriers, c, 0.6)
    r = radius(delta, z)
    assert r is not None and r == pytest.approx(expected, abs=1e-6)
    # which barrier it is: the one that vanishes at the disk's edge
    edge = min((abs(b), k) for k, b in enumerate(
        min((barriers(*(c + expected * np.array([math.cos(t), math.sin(t)]))) for t in
             np.linspace(0, 2 * math.pi, 721)), key=lambda v: np.abs(v).min())))
    assert ["det[s_i]", "det[t_i x s_i]", "rim", "limit"][edge[1]] == what


def test_home_is_the_nominal_working_mode(delta):
    """The home of a slice 5 cm above the nominal is assembled in the nominal's working mode:
    its arm angles are the elbows-0 roots at the centre."""
    mech, _, q0, _ = delta
    hold = parse_holds(["z=-0.3"], mech)
    q = zones.home(mech, hold, q0, [0, 1])
    assert q is not None
    A = mech.coordinates(q[None])[0][[mech.joint_names.index(f"a{i}") for i in (1, 2, 3)]]
    angles, _, _ = delta_forearms(np.array([0.0, 0.0, -0.3]), (0, 0, 0))
    assert np.abs(np.angle(np.exp(1j * (A - np.asarray(angles))))).max() < 1e-9


def test_fewer_rays_give_a_bound_from_above(delta):
    """At the nominal height, one ray (along x) meets the rim 4 mm farther off than the
    joint limits that end the disk off its axis; the fan finds them."""
    one, fan = radius(delta, -0.35, rays=1), radius(delta, -0.35)
    assert one is not None and fan is not None and one > fan + 1e-3


def test_a_limit_is_refined_between_rays(delta):
    """Seven rays miss the limit's nearest direction by up to 26°; rays closer together
    about the nearest find its edge (1.1 mm farther off without them)."""
    expected = free_disk(delta_mode_barriers(-0.35), centre(delta), 0.6)
    assert radius(delta, -0.35, rays=7) == pytest.approx(expected, abs=1e-5)


def test_three_rrr_disk_in_the_nominal_elbows_is_the_geometric_one():
    """The 3-RRR at constant orientation, in the nominal's elbows (each leg's elbow on the
    side it is at the nominal): its disk ends where the three distal links' lines are
    concurrent (det[u_i, C_i × u_i] = 0), where a leg is stretched or folded (the elbow's
    cross product vanishes), or where a leg cannot reach: the first along rays
    (``geometry.free_disk``), with the elbows by circle intersection."""
    mech = cc.load(MODELS / "three_rrr" / "three_rrr.toml")
    generic = cc.generic_ranks(mech)
    q0 = assemble_nominal(mech).q
    P = row_space(kinematics_batch(mech, q0[None], scaled=True).H[0], generic.constraint)
    v = dict(zip(mech.joint_names, mech.coordinates(q0[None])[0], strict=True))
    side = [math.copysign(1.0, math.sin(v[f"b{i}"])) for i in (1, 2, 3)]
    l1, l2, rp = RRR["l1"], RRR["l2"], RRR["rp"]

    def u(a: float) -> np.ndarray:
        return np.array([math.cos(a), math.sin(a)])

    # the nominal platform's centre from leg 1's joints (phi = a1 + b1 + c1)
    A1 = three_rrr_points((0.0, 0.0), 0.0)[0][0]
    phi0 = v["a1"] + v["b1"] + v["c1"]
    centre = A1 + l1 * u(v["a1"]) + l2 * u(v["a1"] + v["b1"]) - rp * u(math.radians(90) + phi0)

    def cross(a: np.ndarray, b: np.ndarray) -> float:
        return float(a[0] * b[1] - a[1] * b[0])

    def barriers(yaw: float):
        def f(x: float, y: float) -> np.ndarray:
            A, C = three_rrr_points((x, y), yaw)
            reach = [l1 + l2 - float(np.linalg.norm(C[i] - A[i])) for i in range(3)]
            if min(reach) <= 0:
                return np.array([1.0, 1.0, 1.0, 1.0, *reach])
            bends, lines = [], []
            for i in range(3):
                B = next(b for b in circle_intersections(A[i], l1, C[i], l2)
                         if math.copysign(1.0, cross(b - A[i], C[i] - b)) == side[i])
                bends.append(side[i] * cross(B - A[i], C[i] - B))
                w = (C[i] - B) / l2
                lines.append([w[0], w[1], cross(C[i], w)])
            return np.array([np.linalg.det(np.array(lines)), *bends, *reach])
        return f

    for yaw in (-0.8, 0.2):
        r = disk_in_mode(mech, generic, [f"yaw={yaw}"], q0, P, 0.02, 2 * math.pi / 24)
        assert r == pytest.approx(free_disk(barriers(yaw), centre, 1.5), abs=1e-9)


def test_a_scanned_singular_set_counts_where_the_robots_own_sheet_reaches_it(delta,
                                                                          monkeypatch):
    """The scan's singular sets nearer than the rays' edge are checked on the robot's own
    sheet: a (stand-in) branch sample 5 cm from the centre in the nominal's working mode
    ends the disk there; the same position in another working mode (arm 1's elbow
    flipped) does not."""
    mech, _, q0, _ = delta
    monkeypatch.setattr(zones, "_foot_distance", lambda *a, **k: math.inf)
    hold = parse_holds(["z=-0.35"], mech)
    c = centre(delta)
    at = HoldEquations(mech, [*hold, *parse_holds([f"x={c[0] + 0.05}", f"y={c[1]}"], mech)])
    home = zones.home(mech, hold, q0, [0, 1])
    own = assemble(mech, home, extra=at).q
    other = assemble(mech, mech.q_from_values(delta_q([c[0] + 0.05, c[1], -0.35], (1, 0, 0))),
                     extra=at).q
    assert mech.distance(own, other) > 1.0
    fan = radius(delta, -0.35)

    def with_branch(q: np.ndarray) -> float | None:
        b = SingularBranch(("actuator",), "nondegenerate", "II", (), False, "actuator",
                           q[None])
        return radius(delta, -0.35, branches=[b])

    assert with_branch(own) == pytest.approx(0.05, abs=1e-12)
    assert with_branch(other) == pytest.approx(fan, abs=1e-12)


def test_a_ray_step_onto_another_working_mode_is_not_taken(delta, monkeypatch):
    """A ray at 45° whose third step's Gauss-Newton lands on another working mode (arm 1's
    elbow flipped, as ``geometry.delta_q`` builds it: the same determinant sign, four
    nondimensional units away) does not follow it: the step moved the joints far more than
    ``JUMP`` times the last one did, so the ray approaches it again from just before, on
    its own sheet, and ends where it does without the fault, at its actuator singularity.
    Followed (the jump test off), the ray would end at the flipped elbow's rim 3 mm
    farther out."""
    mech, generic, q0, P = delta
    hold = parse_holds(["z=-0.35"], mech)
    lim = JointLimits(mech)
    at = zones.slice_centre(mech, generic, hold, q0, lim)
    assert at is not None
    u = np.array([1.0, 1.0]) / math.sqrt(2.0)
    target = at.c + 0.03 * u
    solve = zones._Rays.gauss_newton

    def march(fault: bool) -> tuple[float, str]:
        done = []

        def gauss_newton(self, Q, targets):
            R, J, ok = solve(self, Q, targets)  # J: H's rows, then the holds
            hit = np.flatnonzero(np.abs(targets[:, -2:] - target).max(axis=1) < 1e-12)
            if fault and not done and len(hit):
                done.append(True)
                k = hit[0]
                here = HoldEquations(mech, [*hold, *parse_holds(
                    [f"x={float(target[0])!r}", f"y={float(target[1])!r}"], mech)])
                flipped = assemble(mech, mech.q_from_values(
                    delta_q([*target, -0.35], (1, 0, 0))), extra=here)
                assert flipped.is_closed() and mech.distance(flipped.q, R[k]) > 3.0
                R, J = R.copy(), J.copy()
                R[k] = flipped.q
                J[k, :mech.nr] = kinematics_batch(mech, flipped.q[None], scaled=True).H[0]
            return R, J, ok

        monkeypatch.setattr(zones._Rays, "gauss_newton", gauss_newton)
        eqs = HoldEquations(mech, zones.centre_holds(at.hold, at.axes, at.c))
        det = zones.actuator_values_of(mech, generic, P, kinematics_batch(
            mech, at.home[None], scaled=True).H)[0]
        ray = zones._Rays(mech, generic, P, eqs, at.c, cc.DEFAULT_TOL, lim,
                          float(np.sign(det[0])))
        s, kind, _ = ray.march_along(at.home, u[None], 0.01, nearest=False)
        assert done == ([True] if fault else [])
        return float(s[0]), str(kind[0])

    clean = march(False)
    assert clean[1] == "actuator"
    faulty = march(True)
    assert faulty[1] == clean[1] and faulty[0] == pytest.approx(clean[0], abs=1e-12)
    monkeypatch.setattr(zones, "JUMP", 1e9)  # the jump test off: the fault is followed
    taken = march(True)
    assert taken[1] == "end_effector" and taken[0] > clean[0] + 2e-3


@pytest.mark.parametrize("fore", [0.40, 0.50])
def test_a_design_change_moves_the_disk_as_the_geometry_does(fore, monkeypatch):
    """What ``sweep --metric mode_free_radius`` ranks: the Delta with other forearms (the
    spec's ``forearm`` parameter) against the same barriers with that rod length."""
    mech = cc.load(SPEC)
    mech.set_parameters({"forearm": fore})
    generic = cc.generic_ranks(mech)
    q0 = assemble_nominal(mech).q
    P = row_space(kinematics_batch(mech, q0[None], scaled=True).H[0], generic.constraint)
    monkeypatch.setitem(DELTA, "fore", fore)
    c = delta_platform(delta_rods(mech.coordinates(q0[None]), mech.joint_names)[1])[0][0]
    r = disk_in_mode(mech, generic, ["z=-0.35"], q0, P, 0.01, 2 * math.pi / 48)
    assert r == pytest.approx(free_disk(delta_mode_barriers(-0.35), c[:2], 0.7), abs=1e-6)


# ------------------------------------------------------------ the range of a default stack
def first_change(f, z0: float, direction: float, dz: float = 1e-3) -> float:
    """The first z from ``z0`` (upwards for ``direction`` 1, downwards for -1) where a
    component of ``f(z)`` changes sign: steps of ``dz``, then bisection to 1e-12."""
    s0, z = np.sign(f(z0)), z0
    while np.all(np.sign(f(z + direction * dz)) == s0):
        z += direction * dz
    a, b = z, z + direction * dz
    while abs(b - a) > 1e-12:
        m = 0.5 * (a + b)
        a, b = (m, b) if np.all(np.sign(f(m)) == s0) else (a, m)
    return 0.5 * (a + b)


def test_mode_range_of_the_delta_ends_at_its_level_platforms_singularities(delta):
    """The default stack's z range: from the nominal height, straight up and down at the
    nominal (x, y), the level platform in the nominal's elbows first meets det[t_i × s_i]
    = 0 (a Type II singularity) both ways, before its rim and its joints' limits."""
    mech, generic, q0, _ = delta
    x, y = centre(delta)
    z0 = float(delta_platform(delta_rods(mech.coordinates(q0[None]),
                                         mech.joint_names)[1])[0][0, 2])

    def f(z: float) -> np.ndarray:
        return delta_mode_barriers(z)(x, y)

    lo, hi = zones.mode_range(mech, generic, (), "z", JointLimits(mech))
    assert hi == pytest.approx(first_change(f, z0, 1.0), abs=1e-6)
    assert lo == pytest.approx(first_change(f, z0, -1.0), abs=1e-6)
    assert lo < z0 < hi


def test_mode_range_of_solo12_on_its_feet_ends_where_its_legs_stretch_and_fold_flat(
        monkeypatch):
    """Redundantly actuated (12 motors, mobility 6): no actuator determinant, so the range
    ends at the body's end-effector singularities. Its feet stand straight below its hips
    (the nominal stance), so the level body going straight up has every leg straight at
    z = foot height + l1 + l2, and going down every knee folded flat at foot height +
    |l1 - l2| -- four legs at once, where det [PᵀH; J_e] only touches zero: the march finds
    the touch, not the body passing below its feet. Link lengths from the URDF's joint
    and frame placements; the foot's height from Pinocchio at the nominal."""
    from closedchain.scan.stack import default_stack

    mech = cc.load(MODELS / "solo12_stance" / "solo12_stance.toml")
    generic = cc.generic_ranks(mech)
    assert mech.n_actuated > generic.mobility
    model = mech.model
    thigh = model.jointPlacements[model.getJointId("FL_KFE")].translation
    foot = model.frames[model.getFrameId("FL_FOOT")]
    shank = foot.placement.translation
    hfe = model.jointPlacements[model.getJointId("FL_HAA")].translation \
        + model.jointPlacements[model.getJointId("FL_HFE")].translation
    l1, l2 = -thigh[2], -shank[2]
    data = model.createData()
    pin.framesForwardKinematics(model, data, assemble_nominal(mech).q)
    z_foot = data.oMf[model.getFrameId("FL_FOOT")].translation[2] - hfe[2]
    hold = parse_holds(["roll=0", "pitch=0", "yaw=0"], mech)
    lo, hi = zones.mode_range(mech, generic, hold, "z", JointLimits(mech))
    assert hi == pytest.approx(z_foot + l1 + l2, abs=1e-6)
    assert lo == pytest.approx(z_foot + abs(l1 - l2), abs=1e-6)
    # the march's points just past the fold and just short of it: either way the touch
    # is found between the points around the smallest σ
    down = float(ee_position(mech)[2]) - lo
    for k in (19.8, 20.2):
        monkeypatch.setattr(zones, "RANGE_STEP", down / k / mech.length_scale)
        assert zones.mode_range(mech, generic, hold, "z", JointLimits(mech))[0] == \
            pytest.approx(lo, abs=1e-6)
    monkeypatch.undo()
    plan = default_stack(mech, generic.mobility)
    assert plan.axis is not None and (plan.axis.lo, plan.axis.hi) == pytest.approx(
        (lo + 0.05 * (hi - lo), hi - 0.05 * (hi - lo)), abs=1e-4)
    assert "the range the nominal's mode reaches" in plan.reason


def test_mode_range_of_the_gough_stewart_ends_at_the_base_plane_and_the_strokes():
    """The level, not turned Gough-Stewart platform above the nominal (x, y): its leg lines
    (Plücker rows from the URDF's numbers) turn dependent where the platform reaches the
    base plane, and its legs reach their 3 m stroke going up; the default stack slices the
    range between, 5 % in from each end."""
    from test_stewart_slice import SPEC, STROKE, A, P

    from closedchain.scan.stack import default_stack

    mech = cc.load(SPEC)
    generic = cc.generic_ranks(mech)
    hold = parse_holds(["roll=0", "pitch=0", "yaw=0"], mech)

    def f(z: float) -> np.ndarray:
        B = np.array([0.0, 0.0, z]) + P
        d = B - A
        n = np.linalg.norm(d, axis=1)
        u = d / n[:, None]
        return np.array([np.linalg.det(np.hstack([u, np.cross(A, u)])),
                         *(n - STROKE[0]), *(STROKE[1] - n)])

    x, y, z0 = ee_position(mech)
    assert abs(x) < 1e-9 and abs(y) < 1e-9
    lo, hi = zones.mode_range(mech, generic, hold, "z", JointLimits(mech))
    assert hi == pytest.approx(first_change(f, z0, 1.0), abs=1e-6)
    assert lo == pytest.approx(first_change(f, z0, -1.0), abs=1e-6)
    assert abs(lo) < 1e-6  # the base plane
    plan = default_stack(mech, generic.mobility)
    assert plan.axis is not None and (plan.axis.lo, plan.axis.hi) == pytest.approx(
        (lo + 0.05 * (hi - lo), hi - 0.05 * (hi - lo)), abs=1e-4)
    assert "the range the nominal's mode reaches" in plan.reason


def ee_position(mech: cc.Mechanism) -> np.ndarray:
    """The end effector's position at the assembled nominal configuration [m]."""
    from closedchain.holds import ee_poses

    return ee_poses(mech, assemble_nominal(mech).q)[0, :3]


def test_a_ray_step_that_jumps_to_another_euler_sheet_is_no_singularity():
    """The level Gough-Stewart platform near its base plane (z = 0.1468 m) with rays of a
    coarse cover's step (0.0765 m, ``--resolution 12``): a step there turns leg 1's middle
    spherical revolute past 90° onto the other Euler angles of the same poses, whose
    actuator determinant has the other sign. That is not a crossing: approached from just
    before it the ray's own sheet goes on, and the disk is the leg geometry's (Plücker
    determinant and 0.1-3 m strokes along 72 rays: 2.377 m), not 0.138 m."""
    from test_stewart_slice import SPEC, STROKE, A, P

    mech = cc.load(SPEC)
    generic = cc.generic_ranks(mech)
    q0 = assemble_nominal(mech).q
    Pr = row_space(kinematics_batch(mech, q0[None], scaled=True).H[0], generic.constraint)
    z = 0.1468

    def barriers(x: float, y: float) -> np.ndarray:
        d = np.array([x, y, z]) + P - A
        n = np.linalg.norm(d, axis=1)
        u = d / n[:, None]
        return np.array([np.linalg.det(np.hstack([u, np.cross(A, u)])),
                         *(n - STROKE[0]), *(STROKE[1] - n)])

    r = disk_in_mode(mech, generic, ["roll=0", "pitch=0", "yaw=0", f"z={z}"], q0, Pr, 0.0765,
                     2 * math.pi / 12, extent=2.7)
    assert r == pytest.approx(free_disk(barriers, (0.0, 0.0), 3.5), abs=1e-5)
