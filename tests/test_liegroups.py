"""The batched free-flyer group operations against Pinocchio's own, row by row."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import MODELS

import closedchain as cc
from closedchain import liegroups

#: Rotation sizes [rad]: the Taylor series (1e-9, 1e-5), the closed forms, nearly a half turn
#: and beyond one (⊕ keeps the quaternion on q0's side of the sphere, ⊖ takes the shorter way).
SCALES = [1e-9, 1e-5, 1e-3, 0.5, 3.0, 4.0]


def free_flyer() -> pin.Model:
    model = pin.Model()
    model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
    return model


def pairs(model: pin.Model, scale: float, n: int = 200, seed: int = 0
          ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Configurations q0, tangents v of rotation about ``scale`` and q1 = q0 ⊕ v, Pinocchio's;
    every other q1's quaternion negated (the same rotation)."""
    rng = np.random.default_rng(seed)
    Q0 = np.array([pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
                   for _ in range(n)])
    V = rng.normal(size=(n, 6))
    V[:, 3:] *= scale / np.linalg.norm(V[:, 3:], axis=1, keepdims=True)
    Q1 = np.array([pin.integrate(model, q, v) for q, v in zip(Q0, V, strict=True)])
    Q1[1::2, 3:] *= -1
    return Q0, V, Q1


@pytest.mark.parametrize("scale", SCALES)
def test_difference_is_pinocchios(scale):
    model = free_flyer()
    Q0, V, Q1 = pairs(model, scale)
    got = liegroups.se3_difference(Q0[:, :3], Q0[:, 3:], Q1[:, :3], Q1[:, 3:])
    want = np.array([pin.difference(model, a, b) for a, b in zip(Q0, Q1, strict=True)])
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    if scale < np.pi:
        np.testing.assert_allclose(got, V, rtol=0, atol=1e-9)  # ⊖ undoes ⊕


@pytest.mark.parametrize("scale", SCALES)
def test_integrate_is_pinocchios(scale):
    model = free_flyer()
    Q0, V, _ = pairs(model, scale, seed=1)
    p, q = liegroups.se3_integrate(Q0[:, :3], Q0[:, 3:], V)
    want = np.array([pin.integrate(model, a, v) for a, v in zip(Q0, V, strict=True)])
    np.testing.assert_allclose(np.hstack([p, q]), want, rtol=0, atol=1e-12)


def test_mixed_batches_take_each_rows_branch():
    """One batch of every rotation size (the Taylor series and the closed forms side by side,
    which each function then picks row by row): Pinocchio's, and the same bits as each size
    alone (the all-series and no-series batches take shortcuts)."""
    model = free_flyer()
    parts = [pairs(model, scale, n=20, seed=k) for k, scale in enumerate(SCALES)]
    Q0, V, Q1 = (np.vstack(x) for x in zip(*parts, strict=True))
    got = liegroups.se3_difference(Q0[:, :3], Q0[:, 3:], Q1[:, :3], Q1[:, 3:])
    want = np.array([pin.difference(model, a, b) for a, b in zip(Q0, Q1, strict=True)])
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    p, q = liegroups.se3_integrate(Q0[:, :3], Q0[:, 3:], V)
    want = np.array([pin.integrate(model, a, v) for a, v in zip(Q0, V, strict=True)])
    np.testing.assert_allclose(np.hstack([p, q]), want, rtol=0, atol=1e-12)
    for k, (a, v, b) in enumerate(parts):
        rows = slice(20 * k, 20 * (k + 1))
        alone = liegroups.se3_difference(a[:, :3], a[:, 3:], b[:, :3], b[:, 3:])
        assert np.array_equal(got[rows], alone)
        assert np.array_equal(np.hstack([p, q])[rows],
                              np.hstack(liegroups.se3_integrate(a[:, :3], a[:, 3:], v)))


def test_log_undoes_exp_up_to_a_half_turn():
    rng = np.random.default_rng(2)
    W = rng.normal(size=(500, 3))
    W *= rng.uniform(0, np.pi - 1e-6, size=(500, 1)) / np.linalg.norm(W, axis=1, keepdims=True)
    W[:5] *= 1e-12
    np.testing.assert_allclose(liegroups.so3_log(liegroups.so3_exp(W)), W, rtol=0, atol=1e-12)
    np.testing.assert_allclose(liegroups.so3_log(-liegroups.so3_exp(W)), W, rtol=0, atol=1e-12)


def test_a_free_floating_mechanism_batches_as_pinocchio_row_by_row():
    """Solo-12 on its feet (a free flyer and twelve revolutes): the vectorised ⊕, ⊖,
    normalisation and distances against Pinocchio's, one row at a time; distances from one
    configuration to many and between rows pairwise."""
    mech = cc.load(MODELS / "solo12_stance" / "solo12_stance.toml")
    assert mech.vector_groups and not mech.flat_groups
    rng = np.random.default_rng(3)
    model = mech.model
    Q0 = np.array([pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
                   for _ in range(100)])
    V = 0.5 * rng.normal(size=(100, mech.nv))
    Q1 = mech.integrate_batch(Q0, V)
    np.testing.assert_allclose(
        Q1, [pin.integrate(model, a, v) for a, v in zip(Q0, V, strict=True)], atol=1e-12)
    np.testing.assert_allclose(
        mech.difference_batch(Q0, Q1),
        [pin.difference(model, a, b) for a, b in zip(Q0, Q1, strict=True)], atol=1e-12)
    np.testing.assert_allclose(mech.difference_batch(Q0[:1], Q1),
                               [pin.difference(model, Q0[0], b) for b in Q1], atol=1e-12)
    scaled = [np.linalg.norm(mech.wrapped_difference(Q0[0], b) * mech.v_scale) for b in Q1]
    np.testing.assert_allclose(mech.distances(Q0[0], Q1), scaled, atol=1e-12)
    np.testing.assert_allclose(mech.row_distances(Q0, Q1),
                               [mech.distance(a, b) for a, b in zip(Q0, Q1, strict=True)],
                               atol=1e-12)
    off = Q1.copy()
    off[:, 3:7] *= 1.01
    np.testing.assert_allclose(mech.normalize_batch(off), [pin.normalize(model, q) for q in off],
                               atol=1e-15)
