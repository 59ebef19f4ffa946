"""Small batched linear algebra (closedchain.linalg) against NumPy's own answers."""

from __future__ import annotations

import math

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


def _null_projector(vt: np.ndarray, rank: int) -> np.ndarray:
    N = linalg.null_space(vt, rank)
    return N @ np.swapaxes(N, 1, 2)


def test_right_singular_gives_the_svds_values_and_null_spaces():
    """Planar-like Jacobians: two rows zero throughout, four independent ones (the QR path),
    against the full SVD; vt orthonormal, its last rows annihilated by H."""
    rng = np.random.default_rng(5)
    H = np.zeros((30, 6, 7))
    H[:, [0, 1, 3, 4]] = rng.normal(size=(30, 4, 7)) * np.logspace(-2, 2, 30)[:, None, None]
    s, vt = linalg.right_singular(H, 4, 1e-6)
    _, s_ref, vt_ref = np.linalg.svd(H, full_matrices=True)
    np.testing.assert_allclose(s / s_ref[:, :1], s_ref / s_ref[:, :1], atol=1e-13)
    np.testing.assert_allclose(vt @ np.swapaxes(vt, 1, 2), np.broadcast_to(np.eye(7), vt.shape),
                               atol=1e-14)
    np.testing.assert_allclose(_null_projector(vt, 4), _null_projector(vt_ref, 4), atol=1e-12)
    assert np.abs(H @ linalg.null_space(vt, 4)).max() < 1e-12 * np.abs(H).max()


def test_right_singular_takes_the_svd_where_a_row_loses_rank_or_rows_depend():
    rng = np.random.default_rng(6)
    H = rng.normal(size=(5, 3, 5))
    H[2, 1] = -2 * H[2, 0]  # rank 2 at this configuration: a larger null space
    s, vt = linalg.right_singular(H, 3, 1e-6)
    r = linalg.rank(s, 1e-6)
    assert r.tolist() == [3, 3, 2, 3, 3]
    T = linalg.null_space(vt[2:3], 2)
    assert T.shape == (1, 5, 3) and np.abs(H[2] @ T[0]).max() < 1e-12
    # rows that depend on each other everywhere (four rows of rank 3): the SVD throughout
    D = np.concatenate([H[[0, 1, 3, 4]], H[[0, 1, 3, 4], :1] + H[[0, 1, 3, 4], 1:2]], axis=1)
    s, vt = linalg.right_singular(D, 3, 1e-6)
    _, s_ref, vt_ref = np.linalg.svd(D, full_matrices=True)
    np.testing.assert_array_equal(s, s_ref)
    np.testing.assert_array_equal(vt, vt_ref)


def test_two_by_two_singular_values_in_closed_form_equal_the_svd():
    """linalg.singular_values' 2 x 2 closed form against LAPACK's SVD: random matrices over
    twelve orders of magnitude of scale, nearly singular ones (sigma_2 / sigma_1 down to
    1e-13), exactly singular, zero and diagonal ones; to a few epsilon of sigma_1, as the
    SVD itself is accurate. Other shapes are the SVD's own."""
    rng = np.random.default_rng(4)
    U = np.linalg.qr(rng.normal(size=(600, 2, 2)))[0]
    V = np.linalg.qr(rng.normal(size=(600, 2, 2)))[0]
    s1 = 10.0 ** rng.uniform(-6, 6, size=600)
    ratio = np.concatenate([rng.uniform(0, 1, 200), 10.0 ** rng.uniform(-13, -3, 200),
                            np.zeros(200)])
    M = U @ (np.stack([s1, s1 * ratio], axis=1)[:, :, None] * V)
    M = np.concatenate([M, np.zeros((1, 2, 2)), np.diag([3.0, -4.0])[None],
                        np.array([[[0.0, 2.0], [0.0, 0.0]]])])
    got = linalg.singular_values(M)
    ref = np.linalg.svd(M, compute_uv=False)
    scale = np.maximum(ref[:, :1], 1e-300)
    assert np.all(np.abs(got - ref) <= 8e-16 * 4 * scale)
    np.testing.assert_allclose(got[-3:], [[0, 0], [4, 3], [2, 0]], atol=1e-15)
    np.testing.assert_allclose(got[:400, 0], s1[:400], rtol=1e-14)
    A = rng.normal(size=(50, 3, 2))
    np.testing.assert_array_equal(linalg.singular_values(A),
                                  np.linalg.svd(A, compute_uv=False))
    J = rng.normal(size=(50, 2, 5)) * 10.0 ** rng.uniform(-3, 3, size=(50, 1, 1))
    np.testing.assert_allclose(linalg.top_singular_value(J),
                               np.linalg.svd(J, compute_uv=False)[:, 0], rtol=1e-14)


@pytest.mark.parametrize("shape", [(3, 3), (4, 4), (6, 6), (3, 5), (6, 4)])
def test_gram_singular_values_equal_the_svd(shape):
    """linalg.singular_values from the Gram matrix (3 to 6): against LAPACK's SVD over
    twelve orders of magnitude of scale and with sigma_min / sigma_1 from 1 down to 0; to
    100 epsilon of sigma_1 (the SVD's own values below GRAM_RATIO), and to 1e-12 relative
    for every sigma_i above it."""
    rng = np.random.default_rng(7)
    p, q = shape
    k = min(p, q)
    n = 900
    U = np.linalg.qr(rng.normal(size=(n, p, p)))[0][:, :, :k]
    V = np.linalg.qr(rng.normal(size=(n, q, q)))[0][:, :k, :]
    s1 = 10.0 ** rng.uniform(-6, 6, size=n)
    ratio = np.concatenate([rng.uniform(0.02, 1, 300), 10.0 ** rng.uniform(-13, -1, 300),
                            np.zeros(300)])
    sig = np.repeat(s1[:, None], k, axis=1)
    sig[:, 1:-1] *= rng.uniform(ratio[:, None], 1.0, size=(n, k - 2))
    sig[:, -1] *= ratio
    sig = -np.sort(-sig, axis=1)
    M = U @ (sig[:, :, None] * V)
    M = np.concatenate([M, np.zeros((1, p, q)), np.eye(p, q)[None] * 3.0])
    got = linalg.singular_values(M)
    ref = np.linalg.svd(M, compute_uv=False)
    scale = np.maximum(ref[:, :1], 1e-300)
    assert np.all(np.abs(got - ref) <= 100 * 2.2e-16 * scale)
    well = ref[:, -1] >= linalg.GRAM_RATIO * ref[:, 0]
    assert well.sum() > 250  # the Gram path is exercised
    np.testing.assert_allclose(got[well], ref[well], rtol=1e-12)
    np.testing.assert_array_equal(got[~well], ref[~well])


@pytest.mark.parametrize("k", [1, 2, 3, 4])
def test_sigma_min_at_least_agrees_with_the_svd(k):
    """linalg.sigma_min_at_least (Sylvester's criterion on CᵀC − c²I) against the SVD's
    sigma_min, for products of orthonormal bases as the aspects build them (principal-angle
    cosines in [0, 1]) and for general matrices, on both sides of c and next to it."""
    rng = np.random.default_rng(k)
    n = 2000
    U = np.linalg.qr(rng.normal(size=(n, k, k)))[0]
    V = np.linalg.qr(rng.normal(size=(n, k, k)))[0]
    c = math.cos(math.radians(30.0))
    s = rng.uniform(0.0, 1.0, size=(n, k))
    s[: n // 2, :-1] = rng.uniform(c, 1.0, size=(n // 2, k - 1))
    s[: n // 2, -1] = c * (1 + rng.choice([-1, 1], n // 2) * 10.0 ** rng.uniform(-9, -1, n // 2))
    C = U @ (s[:, :, None] * V)
    C = np.concatenate([C, rng.normal(size=(n, k, k))])
    smin = np.linalg.svd(C, compute_uv=False)[:, -1]
    got = linalg.sigma_min_at_least(C, c)
    clear = np.abs(smin - c) > 1e-12
    np.testing.assert_array_equal(got[clear], smin[clear] >= c)
    assert got[clear].any() and not got[clear].all()


@pytest.mark.parametrize("k", [1, 2, 3, 5])
def test_orthogonal_factor_is_the_svds_polar_factor(k):
    """linalg.orthogonal_factor (Newton–Schulz) against W Vᵀ of the SVD: nearly orthogonal
    matrices (neighbouring bases), general ones with sigma in (0, 1], reflections, and
    matrices it cannot iterate on (sigma near 0, sigma beyond sqrt 3) that fall back."""
    rng = np.random.default_rng(10 + k)
    n = 600
    U = np.linalg.qr(rng.normal(size=(n, k, k)))[0]
    V = np.linalg.qr(rng.normal(size=(n, k, k)))[0]
    s = np.concatenate([1 - 10.0 ** rng.uniform(-12, -2, size=(n // 3, k)),
                        rng.uniform(0.05, 1.0, size=(n // 3, k)),
                        rng.uniform(1e-9, 3.0, size=(n // 3, k))])
    X = U @ (s[:, :, None] * V)
    W, _, Vt = np.linalg.svd(X)
    got = linalg.orthogonal_factor(X)
    np.testing.assert_allclose(got, W @ Vt, atol=5e-15)
    np.testing.assert_allclose(np.swapaxes(got, 1, 2) @ got,
                               np.broadcast_to(np.eye(k), (n, k, k)), atol=5e-15)


@pytest.mark.parametrize("shape", [(36, 36), (35, 36), (18, 14), (14, 18), (3, 3)])
def test_full_rank_pinv_equals_the_svds_pseudo_inverse(shape):
    """The corrector's operator from QR or LU is the pseudo-inverse (Penrose's four
    conditions, and the SVD's to cond·1e-15) over conditioning from 1 to 1e8; where the rank
    falls short (a zero matrix, a zero column, two equal rows, a near-repeated row) it is
    the SVD's own, cut-off included."""
    rng = np.random.default_rng(11)
    m, n = shape
    k = min(m, n)
    N = 60
    U = np.linalg.qr(rng.normal(size=(N, m, k)))[0]
    V = np.linalg.qr(rng.normal(size=(N, n, k)))[0]
    s = np.exp(-np.linspace(0, np.log(1e8), k))[None] * np.logspace(-3, 3, N)[:, None]
    A = np.einsum("nik,nk,njk->nij", U, s, V)
    P = linalg.full_rank_pinv(A)
    ref = np.linalg.pinv(A)
    cond = s[:, 0] / s[:, -1]
    scale = np.abs(ref).max(axis=(1, 2))
    assert np.all(np.abs(P - ref).max(axis=(1, 2)) <= 1e-15 * cond * scale * 10 * k)
    def penrose(X: np.ndarray) -> np.ndarray:  # A X A = A and A X symmetric, per matrix
        AX = A @ X
        return np.maximum(np.abs(AX @ A - A).max(axis=(1, 2)) / np.abs(A).max(axis=(1, 2)),
                          np.abs(AX - np.swapaxes(AX, 1, 2)).max(axis=(1, 2)))

    assert np.all(penrose(P) <= 1e-15 * cond * 10 * k)
    # short of full rank (a zero matrix, a zero singular value, one of 1e-13·σ₁): the SVD's
    s[:3, -1] = 0.0, 0.0, 1e-13 * s[2, 0]
    B = np.einsum("nik,nk,njk->nij", U[:3], s[:3], V[:3])
    B[0] = 0.0
    assert np.array_equal(linalg.full_rank_pinv(B), np.linalg.pinv(B))


@pytest.mark.parametrize("shape", [(6, 6), (5, 6), (6, 5)])
def test_full_rank_pinv_of_a_non_finite_matrix_is_nan_and_spares_the_others(shape):
    """A corrector iterate where the equations are undefined gives a matrix with NaN or inf
    entries: its operator is NaN (so that row's Newton step fails), and the stack's other
    matrices, rank-deficient ones included, are what they are alone -- no LinAlgError (the
    SVD of a NaN matrix does not converge)."""
    rng = np.random.default_rng(5)
    A = rng.normal(size=(4, *shape))
    A[1, 0, 0] = np.nan
    A[2, -1, -1] = np.inf
    A[3, 0] = A[3, 1]  # rank-deficient: the SVD's
    P = linalg.full_rank_pinv(A)
    assert np.isnan(P[1]).all() and np.isnan(P[2]).all()
    np.testing.assert_array_equal(P[[0, 3]], linalg.full_rank_pinv(A[[0, 3]]))
    np.testing.assert_allclose(P[3], np.linalg.pinv(A[3]), atol=1e-12)


def test_full_rank_pinv_survives_an_svd_that_does_not_converge(monkeypatch):
    """LAPACK's SVD can fail to converge on a finite matrix of wild magnitudes (a diverging
    corrector iterate, seen on the Delta's slice): that matrix's operator is NaN, the
    stack's other rank-deficient ones are the SVD's."""
    real = np.linalg.pinv

    def pinv(A, *args, **kwargs):
        if np.any(np.asarray(A) == 7.0):  # the marked matrix "does not converge"
            raise np.linalg.LinAlgError("SVD did not converge")
        return real(A, *args, **kwargs)

    monkeypatch.setattr(np.linalg, "pinv", pinv)
    A = np.zeros((3, 4, 5))
    A[:, 0, 0] = 1.0  # rank 1: every one takes the SVD
    A[1, 2, 3] = 7.0
    P = linalg.full_rank_pinv(A)
    assert np.isnan(P[1]).all()
    np.testing.assert_array_equal(P[[0, 2]], real(A[[0, 2]]))


def test_null_bases_are_orthonormal_and_annihilated():
    """Rank-3 products A B (5 × 3 times 3 × 6): three orthonormal columns a matrix, each
    orthogonal to every row, and they span what the rows do not (with the rows, all of R⁶)."""
    rng = np.random.default_rng(3)
    H = rng.normal(size=(40, 5, 3)) @ rng.normal(size=(40, 3, 6))
    T = linalg.null_bases(H, 3)
    assert T.shape == (40, 6, 3)
    assert np.abs(H @ T).max() < 1e-12 * np.abs(H).max()
    assert np.abs(np.swapaxes(T, 1, 2) @ T - np.eye(3)).max() < 1e-12
    full = np.concatenate([np.swapaxes(H, 1, 2), T], axis=2)
    assert np.all(np.linalg.matrix_rank(full) == 6)


@pytest.mark.parametrize("shape_a,shape_b,axis", [
    ((7, 3), (7, 3), -1), ((7, 3, 5), (7, 3, 5), 1), ((7, 3, 5), (7, 3, 1), 1),
    ((4, 2, 3), (4, 1, 3), -1), ((3, 4, 2), (3, 4, 2), 0)])
def test_cross_is_numpys_along_any_axis(shape_a, shape_b, axis):
    """linalg.cross against np.cross: rows, stacks of columns, broadcast, any axis."""
    rng = np.random.default_rng(0)
    a, b = rng.normal(size=shape_a), rng.normal(size=shape_b)
    assert np.allclose(linalg.cross(a, b, axis=axis), np.cross(a, b, axis=axis), rtol=0, atol=1e-14)
