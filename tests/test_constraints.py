"""Every Jacobian against central finite differences of its own residual / output."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import MODELS, shipped_specs

import closedchain as cc
from closedchain.loops import loop_type as loop_type_of
from closedchain.loops import names as loop_type_names
from closedchain.loops.base import frame_batch


def fd_loop_jacobian(mech: cc.Mechanism, q: np.ndarray, eps: float = 1e-6) -> np.ndarray:
    H = np.zeros((mech.nr, mech.nv))
    for i in range(mech.nv):
        e = np.zeros(mech.nv)
        e[i] = eps
        H[:, i] = (cc.residual(mech, mech.integrate(q, e))
                   - cc.residual(mech, mech.integrate(q, -e))) / (2 * eps)
    return H


def ee_pose(mech: cc.Mechanism, q: np.ndarray) -> pin.SE3:
    data = mech.model.createData()
    pin.forwardKinematics(mech.model, data, q)
    return pin.updateFramePlacement(mech.model, data, mech.ee_frame_id)


def fd_ee_jacobian(mech: cc.Mechanism, q: np.ndarray, eps: float = 1e-6) -> np.ndarray:
    """World position rates and world angular velocity, by finite differences of poses."""
    rows = {"x": 0, "y": 1, "z": 2, "rx": 3, "ry": 4, "rz": 5}
    J = np.zeros((6, mech.nv))
    for i in range(mech.nv):
        e = np.zeros(mech.nv)
        e[i] = eps
        Mp, Mm = ee_pose(mech, mech.integrate(q, e)), ee_pose(mech, mech.integrate(q, -e))
        J[:3, i] = (Mp.translation - Mm.translation) / (2 * eps)
        J[3:, i] = pin.log3(Mp.rotation @ Mm.rotation.T) / (2 * eps)
    return J[[rows[o] for o in mech.outputs]]


@pytest.mark.parametrize("spec", shipped_specs(), ids=lambda p: p.stem)
def test_shipped_jacobians_match_finite_differences(spec):
    mech = cc.load(spec)
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = mech.random_configuration(rng)
        k = cc.kinematics(mech, q)
        np.testing.assert_allclose(k.H, fd_loop_jacobian(mech, q), atol=1e-7)
        if mech.ee_frame_id is not None:
            np.testing.assert_allclose(k.J_e, fd_ee_jacobian(mech, q), atol=1e-7)


@pytest.mark.parametrize("loop_type", loop_type_names())
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_spatial_loop_jacobians_match_finite_differences(spatial, loop_type, seed):
    """Every registered loop type: its Jacobian is the derivative of its residual."""
    mech = spatial(loop_type, seed)
    assert mech.nr == loop_type_of(loop_type).size
    rng = np.random.default_rng(seed)
    for _ in range(4):
        q = mech.random_configuration(rng)
        k = cc.kinematics(mech, q)
        assert np.abs(k.residual).max() > 1e-3  # off the loops: the full residual is exercised
        np.testing.assert_allclose(k.H, fd_loop_jacobian(mech, q), atol=2e-7)
        np.testing.assert_allclose(k.J_e, fd_ee_jacobian(mech, q), atol=2e-7)


def test_batch_equals_single_and_scaling_is_consistent(spatial):
    mech = spatial("weld", 4)
    rng = np.random.default_rng(0)
    Q = np.array([mech.random_configuration(rng) for _ in range(6)])
    kb = cc.kinematics_batch(mech, Q)
    ks = cc.kinematics_batch(mech, Q, scaled=True)
    for i, q in enumerate(Q):
        k = cc.kinematics(mech, q)
        # to round-off: one configuration takes Pinocchio's frame Jacobians, a batch moves
        # the joints' Jacobians to the frames (constraints.SMALL_BATCH)
        np.testing.assert_allclose(kb.H[i], k.H, rtol=0, atol=1e-13)
        np.testing.assert_allclose(kb.residual[i], k.residual, rtol=0, atol=1e-13)
        # scaled H maps scaled velocities to scaled residual rates
        v = rng.normal(size=mech.nv)
        np.testing.assert_allclose(ks.H[i] @ (v * mech.v_scale), (k.H @ v) * mech.r_scale,
                                   atol=1e-12)


def test_weld_residual_is_zero_iff_frames_coincide(spatial):
    mech = spatial("weld", 5)
    res = cc.assemble(mech, mech.neutral())
    assert res.is_closed()
    data = mech.model.createData()
    pin.forwardKinematics(mech.model, data, res.q)
    a, b = mech.loops[0].frame_ids
    Ma, Mb = pin.updateFramePlacement(mech.model, data, a), pin.updateFramePlacement(
        mech.model, data, b)
    np.testing.assert_allclose(Ma.homogeneous, Mb.homogeneous, atol=1e-9)


def test_revolute_loop_aligns_z_axes(spatial):
    mech = spatial("revolute", 6)
    res = cc.assemble(mech, mech.neutral())
    assert res.is_closed()
    data = mech.model.createData()
    pin.forwardKinematics(mech.model, data, res.q)
    a, b = mech.loops[0].frame_ids
    Ma, Mb = pin.updateFramePlacement(mech.model, data, a), pin.updateFramePlacement(
        mech.model, data, b)
    np.testing.assert_allclose(Ma.translation, Mb.translation, atol=1e-9)
    assert abs(abs(Ma.rotation[:, 2] @ Mb.rotation[:, 2]) - 1) < 1e-9


def test_mimic_joints_follow_their_joint(tmp_path):
    """Panda's second finger mimics the first: no coordinate of its own, and the Jacobians
    (finite differences through the mimicked joint) account for it."""
    (tmp_path / "p.toml").write_text(
        'name = "p"\nurdf = "example-robot-data:panda"\n[[loops]]\nname = "fingers"\n'
        'frames = ["panda_leftfinger", "panda_link0"]\ntype = "point"\n'
        '[end_effector]\nframe = "panda_rightfinger"\noutputs = ["x", "y", "z"]\n')
    mech = cc.load(tmp_path / "p.toml")
    assert mech.mimics == {"panda_finger_joint2": "panda_finger_joint1"}
    assert "panda_finger_joint2" not in mech.joint_names and mech.nv == 8
    rng = np.random.default_rng(0)
    q = mech.random_configuration(rng)
    np.testing.assert_allclose(cc.kinematics(mech, q).J_e, fd_ee_jacobian(mech, q), atol=1e-7)
    with pytest.raises(cc.ConfigurationError, match="mimics 'panda_finger_joint1'"):
        mech.q_from_values({"panda_finger_joint2": 0.01}, "--q", require_all=False)


@pytest.mark.parametrize("spec", shipped_specs(), ids=lambda p: p.stem)
def test_batched_kinematics_equal_pinocchio_one_configuration_at_a_time(spec):
    """The batch pass (joint Jacobians moved to frame origins, placements composed from
    parent joints) against Pinocchio's own frame placements and frame Jacobians, per
    configuration; and the batched Lie-group operations and limits against Pinocchio's."""
    mech = cc.load(spec)
    rng = np.random.default_rng(5)
    Q = np.array([mech.random_configuration(rng) for _ in range(7)])
    k = cc.kinematics_batch(mech, Q)
    model, data = mech.model, mech.model.createData()
    for i, q in enumerate(Q):
        pin.computeJointJacobians(model, data, q)
        for lp in mech.loops:
            if lp.kind.batched:  # reference: Pinocchio's frames, the type's own formula
                A, B = (frame_batch(model, data, f, True) for f in lp.frame_ids)
                r, H = lp.kind.evaluate_batch(A, B)
                np.testing.assert_allclose(k.residual[i, lp.rows], r[0], atol=1e-12)
                np.testing.assert_allclose(k.H[i, lp.rows], H[0], atol=1e-12)
        if mech.ee_frame_id is not None:
            M = pin.updateFramePlacement(model, data, mech.ee_frame_id)
            J = pin.getFrameJacobian(model, data, mech.ee_frame_id, pin.LOCAL_WORLD_ALIGNED)
            np.testing.assert_allclose(k.J_e[i], J[mech.ee_rows], atol=1e-12)
            np.testing.assert_allclose(k.end_effector.J[i], J, atol=1e-12)  # all 6 rows
            np.testing.assert_allclose(k.end_effector.p[i], M.translation, atol=1e-12)
            np.testing.assert_allclose(k.end_effector.R[i], M.rotation, atol=1e-12)
    r, _ = cc.constraints.residual_batch(mech, Q, scaled=False)
    np.testing.assert_allclose(r, k.residual, atol=1e-12)
    V = rng.normal(size=(7, mech.nv))
    np.testing.assert_allclose(mech.integrate_batch(Q, V),
                               [pin.integrate(model, q, v) for q, v in zip(Q, V, strict=True)],
                               atol=1e-12)
    Q1 = mech.integrate_batch(Q, V)
    np.testing.assert_allclose(mech.difference_batch(Q, Q1),
                               [pin.difference(model, a, b) for a, b in zip(Q, Q1, strict=True)],
                               atol=1e-12)
    assert mech.in_limits_batch(Q).tolist() == [mech.in_limits(q) for q in Q]
    Qn = Q.copy()  # off their manifolds (continuous joints' (cos, sin) scaled)
    Qn[:, :] *= 1.0 + 0.1 * rng.random(Qn.shape)
    np.testing.assert_allclose(mech.normalize_batch(Qn), [pin.normalize(model, q) for q in Qn],
                               atol=1e-15)


@pytest.mark.parametrize("spec", shipped_specs(), ids=lambda p: p.stem)
def test_an_empty_batch_gives_empty_arrays(spec):
    """No configurations in, arrays of no rows out, with the shapes of a full batch's: a
    cover's crossing point with no sample within reach asks for the Jacobians of none (the
    Delta's slice at z = -0.3309 m stopped on a reshape there)."""
    mech = cc.load(spec)
    E, V = np.empty((0, mech.nq)), np.empty((0, mech.nv))
    nout = len(mech.ee_rows) if mech.ee_frame_id is not None else 0
    for scaled in (False, True):
        k = cc.kinematics_batch(mech, E, scaled=scaled)
        assert k.residual.shape == (0, mech.nr)
        assert k.H.shape == (0, mech.nr, mech.nv)
        assert k.J_e.shape == (0, nout, mech.nv)
    assert cc.constraints.residual_batch(mech, E)[0].shape == (0, mech.nr)
    assert mech.integrate_batch(E, V).shape == (0, mech.nq)
    assert mech.difference_batch(E, E).shape == (0, mech.nv)
    assert mech.row_distances(E, E).shape == (0,)
    assert cc.classify_batch(mech, E, cc.generic_ranks(mech)) == []


def test_batched_rpy_and_rates_equal_pinocchio():
    from closedchain.holds import rpy_batch, rpy_rates_batch

    rng = np.random.default_rng(0)
    R = np.array([pin.rpy.rpyToMatrix(*x) for x in rng.uniform(-3, 3, size=(20, 3))]
                 + [pin.rpy.rpyToMatrix(0.3, np.pi / 2 - 1e-4, 0.2)])
    rpy = rpy_batch(R)
    np.testing.assert_allclose(rpy, [pin.rpy.matrixToRpy(r) for r in R], atol=1e-12)
    W = rng.normal(size=(len(R), 3, 4))
    ref = [pin.rpy.computeRpyJacobianInverse(x, pin.WORLD) @ w for x, w in
           zip(rpy, W, strict=True)]
    np.testing.assert_allclose(rpy_rates_batch(rpy, W), ref, rtol=1e-9, atol=1e-9)
    for rows in ([2], [0], [1, 2], [2, 0]):  # only some rows, in any order
        np.testing.assert_allclose(rpy_rates_batch(rpy, W, rows), np.array(ref)[:, rows],
                                   rtol=1e-9, atol=1e-9)


def test_stacked_least_squares_operator_equals_the_pseudo_inverse():
    from closedchain.linalg import lsq_operator

    A = np.random.default_rng(1).normal(size=(6, 5, 4))
    np.testing.assert_allclose(lsq_operator(A), np.linalg.pinv(A), atol=1e-10)
    np.testing.assert_allclose(lsq_operator(A[2]), np.linalg.pinv(A[2]), atol=1e-10)


@pytest.mark.parametrize("spec", shipped_specs(), ids=lambda p: p.stem)
def test_the_live_placement_view_holds_what_pinocchio_writes(spec):
    """The batch pass reads every joint placement from one live view of Pinocchio's
    ``data.oMi`` (one copy a configuration): it exists for every shipped model and, after
    each forward-kinematics call, holds Pinocchio's own placements."""
    mech = cc.load(spec)
    model, data = mech.model, mech.model.createData()
    view = cc.constraints.placement_view(model, data)
    assert view is not None and view.shape == (model.njoints, 12)
    rng = np.random.default_rng(2)
    for _ in range(3):
        pin.forwardKinematics(model, data, mech.random_configuration(rng))
        for j in range(model.njoints):
            M = data.oMi[j]
            np.testing.assert_array_equal(view[j, :9].reshape(3, 3).T, M.rotation)
            np.testing.assert_array_equal(view[j, 9:], M.translation)


@pytest.mark.parametrize("name", ["four_bar/crank_rocker", "five_bar/five_bar",
                                  "three_rpr/three_rpr"])
@pytest.mark.parametrize("K", [9, 150])  # both ways of placing the frames (below / above 64)
def test_rows_of_several_designs_share_one_pass(name, K):
    """kinematics_rows / residual_rows (a sweep's designs merged in lock-step): each row
    equals its own design's kinematics_batch, frames and scales of its own parameters."""
    from conftest import MODELS

    spec = MODELS / f"{name}.toml"
    mechs = [cc.load(spec) for _ in range(3)]
    for k, m in enumerate(mechs[1:], start=1):  # other link lengths, frames moved too
        m.set_parameters({p.name: p.default * (1 + 0.15 * k * (-1) ** i)
                          for i, p in enumerate(m.spec.parameters)})
    rng = np.random.default_rng(2)
    tags = rng.integers(0, 3, size=K)
    Q = np.array([mechs[t].random_configuration(rng) for t in tags])
    k = cc.constraints.kinematics_rows(mechs, tags, Q)
    r, ee = cc.constraints.residual_rows(mechs, tags, Q)
    for t, m in enumerate(mechs):
        rows = np.flatnonzero(tags == t)
        own = cc.kinematics_batch(m, Q[rows], scaled=True)
        np.testing.assert_allclose(k.residual[rows], own.residual, atol=1e-12)
        np.testing.assert_allclose(k.H[rows], own.H, atol=1e-12)
        np.testing.assert_allclose(k.J_e[rows], own.J_e, atol=1e-12)
        np.testing.assert_allclose(r[rows], own.residual, atol=1e-12)
        if own.end_effector is not None:
            for a, b in ((k.end_effector, own.end_effector), (ee, own.end_effector)):
                np.testing.assert_allclose(a.p[rows], b.p, atol=1e-12)
                np.testing.assert_allclose(a.R[rows], b.R, atol=1e-12)
            np.testing.assert_allclose(k.end_effector.J[rows], own.end_effector.J, atol=1e-12)
    # the same designs again, one of them at other parameters since: its new constants
    mechs[2].set_parameters({p.name: p.default * 0.9 for p in mechs[2].spec.parameters})
    k2 = cc.constraints.kinematics_rows(mechs, tags, Q)
    rows = np.flatnonzero(tags == 2)
    own = cc.kinematics_batch(mechs[2], Q[rows], scaled=True)
    np.testing.assert_allclose(k2.residual[rows], own.residual, atol=1e-12)
    np.testing.assert_allclose(k2.H[rows], own.H, atol=1e-12)
    other = cc.load(MODELS / "five_bar/five_bar.toml" if "four" in name
                    else MODELS / "four_bar/crank_rocker.toml")
    assert cc.constraints.kinematics_rows([mechs[0], other], np.array([0, 1]), Q[:2]) is None


def _fd_of(mech: cc.Mechanism, Q: np.ndarray, fn, eps: float = 1e-6) -> np.ndarray:
    """Central differences of ``fn(scaled kinematics)`` along each scaled tangent
    coordinate (q ⊕ ε e_a / v_scale_a), stacked last."""
    cols = []
    for a in range(mech.nv):
        E = np.zeros((len(Q), mech.nv))
        E[:, a] = eps / mech.v_scale[a]
        cols.append((fn(cc.kinematics_batch(mech, mech.integrate_batch(Q, E), scaled=True))
                     - fn(cc.kinematics_batch(mech, mech.integrate_batch(Q, -E),
                                              scaled=True))) / (2 * eps))
    return np.stack(cols, axis=-1)


@pytest.mark.parametrize("spec", ["five_bar/five_bar.toml", "three_rpr/three_rpr.toml",
                                  "delta/delta.toml", "solo12_stance/solo12_stance.toml"])
def test_second_order_derivatives_match_finite_differences(spec):
    """weighted_derivatives and directional_derivatives (one pass, Lie brackets) against
    central differences of the scaled H and J_e: revolute, prismatic (lengths scaled by
    1/L), continuous and free-flyer joints; and the kinematics they return are
    kinematics_batch's."""
    from closedchain.constraints import (
        directional_derivatives,
        second_order,
        weighted_derivatives,
    )

    mech = cc.load(MODELS / spec)
    assert second_order(mech)
    rng = np.random.default_rng(4)
    Q = np.array([mech.random_configuration(rng) for _ in range(3)])
    V, Y = rng.normal(size=(3, mech.nr)), rng.normal(size=(3, mech.nv))
    U = rng.normal(size=(3, len(mech.outputs)))
    k, D = weighted_derivatives(mech, Q, V, U)
    ref = cc.kinematics_batch(mech, Q, scaled=True)
    assert np.allclose(k.H, ref.H, rtol=0, atol=1e-12)
    assert np.allclose(k.J_e, ref.J_e, rtol=0, atol=1e-12)
    want = _fd_of(mech, Q, lambda kk: np.einsum("kri,kr->ki", kk.H, V)
                  + np.einsum("kri,kr->ki", kk.J_e, U))
    assert np.abs(D - want).max() < 1e-7 * np.abs(want).max()
    _, dH, dM = directional_derivatives(mech, Q, Y)
    want = _fd_of(mech, Q, lambda kk: np.einsum("kri,ki->kr", kk.H, Y))
    assert np.abs(dH - want).max() < 1e-7 * np.abs(want).max()
    want = _fd_of(mech, Q, lambda kk: np.einsum("kri,ki->kr", kk.J_e, Y))
    assert np.abs(dM - want).max() < 1e-7 * np.abs(want).max()


def test_second_order_needs_exponential_joints_and_second_order_loops(spatial):
    """A weld loop gives no second-order rows, a point loop does."""
    from closedchain.constraints import second_order

    assert second_order(spatial("point")) and not second_order(spatial("weld"))
