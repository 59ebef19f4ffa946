"""Small batched linear algebra (closedchain.linalg) against NumPy's own answers."""

from __future__ import annotations

import numpy as np
import pytest

from closedchain import linalg


@pytest.mark.parametrize("shape", [(50, 3, 7), (50, 6, 6), (50, 7, 3), (20, 1, 4)])
def test_top_singular_value_is_the_spectral_norm(shape):
    rng = np.random.default_rng(3)
    M = rng.normal(size=shape) * np.logspace(-3, 3, shape[0])[:, None, None]
    expected = np.array([np.linalg.norm(m, 2) for m in M])
    np.testing.assert_allclose(linalg.top_singular_value(M), expected, rtol=1e-13)


def test_top_singular_value_of_rank_one_and_empty_matrices():
    u, v = np.array([1.0, 2.0, 2.0]), np.array([0.0, 3.0, 4.0, 0.0])
    M = np.stack([np.outer(u, v), np.zeros((3, 4))])
    np.testing.assert_allclose(linalg.top_singular_value(M), [15.0, 0.0], rtol=1e-14)
    assert linalg.top_singular_value(np.zeros((4, 0, 5))).tolist() == [0.0] * 4


@pytest.mark.parametrize("shape", [((40, 3, 3), (40, 3, 3), 3), ((40, 4, 3), (40, 3, 3), 3),
                                   ((40, 3, 3), (40, 2, 3), 2), ((40, 2, 2), (40, 2, 2), 2)])
def test_manipulability_volume_is_the_square_root_of_the_proper_values_product(shape):
    """Park & Kim eq. 4, (λ₁⋯λ_re)^½ of J G⁻¹ Jᵀ from its eigenvalues, against the volume
    (the closed form |det B| / |det A| where A and B are square)."""
    sa, sb, re = shape
    rng = np.random.default_rng(4)
    A, B = rng.normal(size=sa), rng.normal(size=sb)
    G = np.swapaxes(A, 1, 2) @ A
    M = B @ np.linalg.inv(G) @ np.swapaxes(B, 1, 2)
    lam = np.sort(np.linalg.eigvalsh(M), axis=1)[:, ::-1][:, :re]
    expected = np.sqrt(np.prod(lam, axis=1))
    np.testing.assert_allclose(linalg.manipulability_volume(A, B, re), expected, rtol=1e-9)


def test_manipulability_volume_is_nan_where_the_actuators_lose_rank():
    A = np.stack([np.eye(3), np.diag([1.0, 1.0, 0.0])])
    vol = linalg.manipulability_volume(A, np.stack([np.eye(3)] * 2), 3)
    assert vol[0] == pytest.approx(1.0) and np.isnan(vol[1])
