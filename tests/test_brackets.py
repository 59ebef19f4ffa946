"""closedchain.brackets: frame Jacobians' derivatives from Lie brackets, against central
differences of Pinocchio's own frame Jacobians along Pinocchio's own ``integrate``."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from closedchain.brackets import (
    column_order,
    directional_derivative,
    exponential_joints,
    weighted_derivative,
)

LWA = pin.LOCAL_WORLD_ALIGNED


def _placement(rng: np.random.Generator) -> pin.SE3:
    return pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3))


def _unit(rng: np.random.Generator) -> np.ndarray:
    a = rng.normal(size=3)
    return a / np.linalg.norm(a)


def tree(rng: np.random.Generator) -> tuple[pin.Model, list[int]]:
    """Every exponential joint kind on a tree: a free flyer, then a spherical joint carrying
    a planar, a translation and an unaligned revolute joint, and beside it a branch of an
    unaligned prismatic and an unbounded revolute joint; a frame at the end of each branch
    and one on the spherical joint's body."""
    model = pin.Model()
    ff = model.addJoint(0, pin.JointModelFreeFlyer(), _placement(rng), "ff")
    sph = model.addJoint(ff, pin.JointModelSpherical(), _placement(rng), "sph")
    pl = model.addJoint(sph, pin.JointModelPlanar(), _placement(rng), "planar")
    tr = model.addJoint(pl, pin.JointModelTranslation(), _placement(rng), "trans")
    rv = model.addJoint(tr, pin.JointModelRevoluteUnaligned(_unit(rng)), _placement(rng), "rev")
    pr = model.addJoint(sph, pin.JointModelPrismaticUnaligned(_unit(rng)), _placement(rng),
                        "pri")
    ru = model.addJoint(pr, pin.JointModelRUBZ(), _placement(rng), "rub")
    frames = []
    for name, j in (("tip_a", rv), ("tip_b", ru), ("on_sph", sph)):
        frames.append(model.addFrame(pin.Frame(name, j, 0, _placement(rng),
                                               pin.FrameType.OP_FRAME)))
    return model, frames


def _jacobian(model: pin.Model, data: pin.Data, q: np.ndarray, f: int) -> np.ndarray:
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    return pin.getFrameJacobian(model, data, f, LWA)


def _central(model: pin.Model, q: np.ndarray, f: int, fn, eps: float = 1e-6) -> np.ndarray:
    """Central differences of ``fn(J)`` along each tangent coordinate, stacked last."""
    data = model.createData()
    cols = []
    for a in range(model.nv):
        e = np.zeros(model.nv)
        e[a] = eps
        cols.append((fn(_jacobian(model, data, pin.integrate(model, q, e), f))
                     - fn(_jacobian(model, data, pin.integrate(model, q, -e), f))) / (2 * eps))
    return np.stack(cols, axis=-1)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_derivatives_match_central_differences_on_every_exponential_joint(seed):
    rng = np.random.default_rng(seed)
    model, frames = tree(rng)
    assert exponential_joints(model)
    order = column_order(model)
    data = model.createData()
    q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
    for f in frames:
        J = _jacobian(model, data, q, f)
        u, y = rng.normal(size=6), rng.normal(size=model.nv)
        got = weighted_derivative(J[None], u[None, :3], order, u[None, 3:])[0]
        want = _central(model, q, f, lambda Jx, u=u: Jx.T @ u)
        assert np.abs(got - want).max() < 1e-7 * max(1.0, np.abs(want).max()), f
        got = directional_derivative(J[None], y[None], order)[0]
        want = _central(model, q, f, lambda Jx, y=y: Jx @ y)
        assert np.abs(got - want).max() < 1e-7 * max(1.0, np.abs(want).max()), f


def test_column_order_is_the_tree():
    """Columns are ordered where one joint supports the other (both ways within a joint),
    and not across the two branches."""
    model, _ = tree(np.random.default_rng(0))
    order = column_order(model)
    cols = {model.names[j]: range(model.joints[j].idx_v,
                                  model.joints[j].idx_v + model.joints[j].nv)
            for j in range(1, model.njoints)}

    def before(a: str, b: str) -> bool:
        return bool(all(order[i, k] for i in cols[a] for k in cols[b]))

    assert before("ff", "rev") and before("sph", "rub") and before("planar", "planar")
    assert not order[cols["rev"][0], cols["ff"][0]]
    assert not any(order[i, k] for i in cols["planar"] for k in cols["rub"])
    assert not any(order[i, k] for i in cols["pri"] for k in cols["rev"])


def test_a_serial_chain_of_one_dof_joints_gives_a_symmetric_hessian():
    """On revolute and prismatic joints the weighted derivative of the linear rows is the
    Hessian of u·p, symmetric; within the free flyer it is not (its coordinates do not
    commute), which the bracket gives and a symmetric formula would miss."""
    rng = np.random.default_rng(3)
    model = pin.Model()
    j = 0
    for k in range(5):
        jm = pin.JointModelRevoluteUnaligned(_unit(rng)) if k % 2 == 0 \
            else pin.JointModelPrismaticUnaligned(_unit(rng))
        j = model.addJoint(j, jm, _placement(rng), f"j{k}")
    f = model.addFrame(pin.Frame("tip", j, 0, _placement(rng), pin.FrameType.OP_FRAME))
    q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
    J = _jacobian(model, model.createData(), q, f)
    u = rng.normal(size=3)
    D = weighted_derivative(J[None], u[None], column_order(model))[0]
    assert np.allclose(D, D.T, atol=1e-12) and np.abs(D).max() > 0.1

    model, frames = tree(np.random.default_rng(0))
    q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
    J = _jacobian(model, model.createData(), q, frames[0])
    D = weighted_derivative(J[None], u[None], column_order(model), np.zeros((1, 3)))[0]
    assert np.abs(D[:6, :6] - D[:6, :6].T).max() > 1e-3


def test_joints_whose_motion_subspace_moves_are_not_exponential():
    model = pin.Model()
    model.addJoint(0, pin.JointModelSphericalZYX(), pin.SE3.Identity(), "zyx")
    assert not exponential_joints(model)
