"""The extended systems' Jacobians against finite differences of their own residuals."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import MODELS, spatial_urdf

import closedchain as cc
from closedchain.assembly import assemble_nominal
from closedchain.classify import generic_ranks
from closedchain.constraints import kinematics_batch
from closedchain.continuation import newton_batch, trace_many
from closedchain.linalg import row_space
from closedchain.singular import ExtendedSystem


def residual_fd(system: ExtendedSystem, z: np.ndarray, eps: float = 1e-6) -> np.ndarray:
    """Central differences of ``system.residual`` along each tangent coordinate (through
    ``retract``): independent of how ``evaluate`` builds its Jacobian."""
    cols = []
    for k in range(system.n):
        e = np.zeros(system.n)
        e[k] = eps
        cols.append((system.residual(system.retract(z, e))
                     - system.residual(system.retract(z, -e))) / (2 * eps))
    return np.column_stack(cols)


def systems(mech: cc.Mechanism, kinds: tuple[str, ...]):
    generic = generic_ranks(mech)
    q = assemble_nominal(mech).q
    P = row_space(kinematics_batch(mech, q[None], scaled=True).H[0], generic.constraint)
    rng = np.random.default_rng(1)
    for kind in kinds:
        system = ExtendedSystem(mech, kind, generic, P)
        # a point near the loops, not on the singular set: the Jacobian is exact anywhere
        z = system.retract(system.start(q), 0.05 * rng.normal(size=system.n))
        yield kind, system, z


@pytest.mark.parametrize("spec,kinds,directional,brackets", [
    ("five_bar/five_bar.toml", ("actuator", "end_effector"), True, False),
    ("five_bar/five_bar.toml", ("configuration_space",), False, True),
    ("three_rpr/three_rpr.toml", ("actuator",), True, False),
    ("three_rpr/three_rpr.toml", ("end_effector",), True, False),  # an angular output (rz)
    ("slider_crank/slider_crank.toml", ("actuator", "configuration_space"), None, None),
    # every form of a free flyer (its columns do not commute)
    ("solo12_stance/solo12_stance.toml", ("actuator", "end_effector", "configuration_space"),
     False, True),
    ("stewart_ss/stewart_ss.toml", ("configuration_space",), False, True),
    ("delta/delta.toml", ("configuration_space",), False, True),
    # a weld loop has no second-order rows: central differences
    ("five_bar/five_bar_weld.toml", ("configuration_space",), False, False),
])
def test_jacobian_matches_finite_differences(spec, kinds, directional, brackets):
    """Each form's Jacobian -- directional derivatives, Lie brackets or central differences
    -- against central differences of its residual, and against the central-difference
    Jacobian :meth:`ExtendedSystem.fd_jacobian`."""
    mech = cc.load(MODELS / spec)
    for kind, system, z in systems(mech, kinds):
        if directional is not None:
            assert system.directional is directional, kind
        if brackets is not None:
            assert system.brackets is brackets, kind
        F, J = system.evaluate(z)
        assert np.allclose(F, system.residual(z), atol=1e-12)
        Jfd = residual_fd(system, z)
        assert np.abs(J - Jfd).max() < 1e-7 * max(1.0, np.abs(Jfd).max()), kind
        assert np.abs(J - system.fd_jacobian(z)).max() < 1e-7, kind


@pytest.mark.parametrize("loop,actuated,outputs,directional", [
    ("weld", ["aj0", "bj0"], None, {"actuator": True, "end_effector": True}),
    ("revolute", ["aj0", "bj0", "aj1"], ["x", "y", "z"],
     {"actuator": True, "end_effector": True}),
    ("point", ["aj0", "bj0"], None, {"actuator": False, "end_effector": False}),
])
def test_jacobian_matches_finite_differences_spatial(tmp_path, loop, actuated, outputs,
                                                     directional):
    """A spatial chain (revolute, prismatic, continuous joints) with each loop type: the
    directional derivative holds for every loop type's H (the derivative of its residual),
    not only for point loops, and for J_e: its position rows, and its angular rows with the
    bracket term ω_i × (J_ω y) (the weld's six outputs)."""
    (tmp_path / "spatial.urdf").write_text(spatial_urdf(np.random.default_rng(0)))
    (tmp_path / "spatial.toml").write_text(
        'name = "spatial"\nurdf = "spatial.urdf"\n[[loops]]\nname = "cut"\n'
        f'frames = ["a_tip", "b_tip"]\ntype = "{loop}"\n'
        f'[actuation]\njoints = {json.dumps(actuated)}\n'
        '[end_effector]\nframe = "a2"\n'
        + (f"outputs = {json.dumps(outputs)}\n" if outputs else ""))
    mech = cc.load(tmp_path / "spatial.toml")
    for kind, system, z in systems(mech, ("actuator", "end_effector")):
        assert system.directional is directional[kind], kind
        assert system.brackets is (loop == "point" and not directional[kind]), kind
        J = system.evaluate(z)[1]
        Jfd = residual_fd(system, z)
        assert np.abs(J - Jfd).max() < 1e-7 * max(1.0, np.abs(Jfd).max()), (loop, kind)


@pytest.mark.parametrize("spec,kind,hold", [
    ("five_bar/five_bar.toml", "configuration_space", None),
    ("slider_crank/slider_crank.toml", "configuration_space", None),
    ("three_rpr/three_rpr.toml", "end_effector", "yaw=0.5"),
    ("delta/delta.toml", "configuration_space", "z=-0.35"),
    ("five_bar/five_bar_weld.toml", "configuration_space", None),
])
def test_batched_rows_are_the_rows_alone(monkeypatch, spec, kind, hold):
    """The finite-difference and bracket forms' batch (every row and its 2·nv neighbours,
    or every row, in one pass, in blocks of rows: here two a block) gives each row what it
    gets alone, its Jacobian still the finite differences of the residual, and its
    residuals and starts too; with a slice's holds where given."""
    from closedchain import singular
    from closedchain.holds import HoldEquations, parse_holds

    mech = cc.load(MODELS / spec)
    generic = generic_ranks(mech)
    q = assemble_nominal(mech).q
    P = row_space(kinematics_batch(mech, q[None], scaled=True).H[0], generic.constraint)
    holds = HoldEquations(mech, parse_holds([hold], mech)) if hold else None
    system = ExtendedSystem(mech, kind, generic, P, holds)
    rng = np.random.default_rng(2)
    Q = np.array([cc.assemble(mech, mech.random_configuration(rng)).q for _ in range(5)])
    Z = np.array([system.retract(z, 0.02 * rng.normal(size=system.n))
                  for z in system.start_batch(Q)])
    monkeypatch.setattr(singular, "FD_BLOCK", 2 * 8 * mech.nv * max(
        mech.nv, mech.nr + system.nm) if system.brackets else 2 * (2 * mech.nv + 1)
        * (mech.nr + system.nm + 1) * mech.nv)
    F, J = system.evaluate_batch(Z)
    R = system.residual_batch(Z)
    S = system.start_batch(Q)
    for i, z in enumerate(Z):
        Fi, Ji = system.evaluate(z)
        assert np.allclose(F[i], Fi, rtol=0, atol=1e-12) and np.allclose(J[i], Ji, atol=1e-9)
        assert np.allclose(R[i], system.residual(z), rtol=0, atol=1e-12)
        assert np.allclose(F[i], R[i], rtol=0, atol=1e-12)
        assert np.allclose(S[i], system.start(Q[i]), rtol=0, atol=1e-12)
    Jfd = residual_fd(system, Z[3])  # a row of the second block
    assert np.abs(J[3] - Jfd).max() < 1e-6 * max(1.0, np.abs(Jfd).max())
    if holds is None:
        return
    # the held values a row each, as a stack's slices advanced together: each block its own
    # rows' values (Solo-12's merged refinement had 316 rows a block against 2,841 values)
    values = holds.targets + 0.01 * np.arange(len(Z))[:, None]
    F, J = system.with_held(holds.with_values(values)).evaluate_batch(Z)
    for i, z in enumerate(Z):
        Fi, Ji = system.with_held(holds.with_values(values[i])).evaluate(z)
        assert np.allclose(F[i], Fi, rtol=0, atol=1e-12) and np.allclose(J[i], Ji, atol=1e-9)


# The rhombus four-bar (all links 1.25 m, models/four_bar/README.md): three branches in
# joint values (j1, j2, j3) -- the parallelogram (j1, -j1, j1), the crank locked at j1 = 0
# with coupler and rocker turning together (0, t, t), the rocker locked at j3 = pi with the
# coupler folded back on the crank (t, pi, pi) -- crossing two at a time at three points.
# Each branch is a straight line in joint space, so its tangent there is its direction.
RHOMBUS_CROSSINGS = [
    ((0.0, 0.0, 0.0), [(1, -1, 1), (0, 1, 1)]),
    ((np.pi, np.pi, np.pi), [(1, -1, 1), (1, 0, 0)]),
    ((0.0, np.pi, np.pi), [(0, 1, 1), (1, 0, 0)]),
]


@pytest.mark.parametrize("point, lines", RHOMBUS_CROSSINGS)
def test_tangent_cone_at_the_rhombus_crossings_is_its_two_branches(point, lines):
    """The tangent cone at each crossing is the two branches' directions (four rays), not
    a degenerate cone: the obstructions are the left null vectors inside the generic row
    space (at the point itself, its top left singular vectors are not that space)."""
    from closedchain.singular import tangent_cone

    mech = cc.load(MODELS / "four_bar" / "rhombus.toml")
    generic = generic_ranks(mech)
    q0 = assemble_nominal(mech).q
    P = row_space(kinematics_batch(mech, q0[None], scaled=True).H[0], generic.constraint)
    q = mech.q_from_values(dict(zip(mech.joint_names, point, strict=True)), "test")
    rays = tangent_cone(mech, q, generic, P)
    assert len(rays) == 4
    # joint velocities [rad/s] of each ray (nondimensional v / v_scale), as unit lines
    found = [v / mech.v_scale / np.linalg.norm(v / mech.v_scale) for v in rays]
    for d in lines:
        u = np.array(d, dtype=float) / np.linalg.norm(d)
        assert max(abs(float(u @ f)) for f in found) > 1 - 1e-6, (d, found)


@pytest.mark.parametrize("metric", [True, False, None])
def test_a_singular_curve_stops_after_one_lap_of_a_cycle_not_through_its_start(metric):
    """A singular-curve head that reaches a cycle its start is not on stops after going
    round it once (the rejoin check, by the system's joint-value metric), not at the sample
    limit: at the Delta's held slice z=-0.3905 two heads went round 5,000 samples and took
    40 of the slice's 57 s. The five-bar's largest closed actuator singular curve, traced
    from one step h off it, across the curve (so that the closure test -- back within
    0.75 h of the start -- never fires); the metric measures what the tracer's own steps
    measure. Without the metric (a mechanism with a joint of several coordinates) the check
    measures each head's samples by :meth:`ExtendedSystem.distances`, where their lower
    bounds (``distance_bounds``) leave them in doubt (``None``: without bounds either)."""
    mech = cc.load(MODELS / "five_bar" / "five_bar.toml")
    generic = generic_ranks(mech)
    result = cc.scan(mech, generic)
    branch = max((b for b in result.singular_branches if b.traced == "actuator" and b.closed),
                 key=lambda b: len(b.q))
    P = row_space(kinematics_batch(mech, branch.q[:1], scaled=True).H[0], generic.constraint)
    system = ExtendedSystem(mech, "actuator", generic, P)
    if not metric:
        system.metric = None
    if metric is None:
        system.distance_bounds = None
    Z, _, ok = newton_batch(system, system.start_batch(branch.q), tol=1e-13, max_iter=40)
    assert ok.all()
    h = 2 * math.pi / 48  # the scan's step
    t = np.linalg.svd(system.evaluate_batch(Z[:1])[1][0])[2][-1]
    off = np.zeros(system.n)
    off[:system.nv] = np.random.default_rng(0).normal(size=system.nv)
    off -= t * (off @ t) / (t @ t)
    off *= h / np.linalg.norm(system.q_part_batch(off[None])[0])
    curve = trace_many(system, system.retract_batch(Z[:1], off[None]), t[None], h=h,
                       max_points=2000)[0]
    assert curve.end in ("closed", "joined")
    assert len(curve.points) < 1.5 * len(branch.q)  # one lap (the scan's is its length)
    steps = np.linalg.norm(system.q_part_batch(system.diff_batch(Z[:-1], Z[1:])), axis=1)
    Q = system.config_batch(Z)
    np.testing.assert_allclose([system.distances(Q[i], Q[i + 1:i + 2])[0]
                                for i in range(len(Q) - 1)], steps, rtol=1e-12)
    if metric:
        C = mech.coordinates(Q)
        assert system.metric is not None
        np.testing.assert_allclose(system.metric[1](C[:-1], C[1:]), steps, rtol=1e-12)
