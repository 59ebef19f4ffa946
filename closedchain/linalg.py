"""The linear algebra every analysis shares: tangent frames, S_a, ranks, σ_min, manipulability.

Everything here is plain numpy on *nondimensional* matrices (lengths divided by the
characteristic length, see :mod:`closedchain.mechanism`) and works on batches: a leading
axis N of stacked matrices, decomposed by one stacked SVD. The classifier
(:mod:`closedchain.classify`), the scan, the extended systems, the degeneracy test and the
sweep metrics all call these, so each formula exists once.
"""

from __future__ import annotations

import numpy as np


def cross(a: np.ndarray, b: np.ndarray, axis: int = -1) -> np.ndarray:
    """Cross products of the 3-vectors along ``axis`` of ``a`` and ``b`` (broadcast): three
    component products into one array (``np.cross`` costs ~40 µs a call in argument
    handling, and 5x this on ``(K, 3, n)`` stacks)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    if axis == -1 or axis == a.ndim - 1 == b.ndim - 1:  # (plain indexing: no moveaxis calls)
        a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
        b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
        o = [out[..., 0], out[..., 1], out[..., 2]]
    elif axis == 1:
        a0, a1, a2 = a[:, 0], a[:, 1], a[:, 2]
        b0, b1, b2 = b[:, 0], b[:, 1], b[:, 2]
        o = [out[:, 0], out[:, 1], out[:, 2]]
    else:
        a0, a1, a2 = np.moveaxis(a, axis, 0)
        b0, b1, b2 = np.moveaxis(b, axis, 0)
        o = list(np.moveaxis(out, axis, 0))
    np.subtract(a1 * b2, a2 * b1, out=o[0])
    np.subtract(a2 * b0, a0 * b2, out=o[1])
    np.subtract(a0 * b1, a1 * b0, out=o[2])
    return out


def selection(indices: np.ndarray, n: int) -> np.ndarray:
    """The selection matrix S (``len(indices)`` × n) with S v = v[indices]: S_a for the
    actuated tangent indices."""
    S = np.zeros((len(indices), n))
    S[np.arange(len(indices)), np.asarray(indices, dtype=int)] = 1.0
    return S


def null_space(vt: np.ndarray, rank: np.ndarray | int) -> np.ndarray:
    """Orthonormal null-space bases (columns) from the right singular vectors of a batch.

    Args:
        vt: ``V^T`` of full SVDs, shape ``(N, n, n)``.
        rank: The matrices' common rank.

    Returns:
        Shape ``(N, n, n - rank)``: T with H T = 0, TᵀT = I.
    """
    return np.swapaxes(vt[:, int(rank):, :], 1, 2)


def null_bases(H: np.ndarray, rank: np.ndarray | int) -> np.ndarray:
    """Orthonormal null-space bases of a batch ``H`` ``(N, m, n)`` of common rank: the last
    ``n - rank`` right singular vectors of full SVDs (:func:`null_space`), shape
    ``(N, n, n - rank)``."""
    return null_space(np.linalg.svd(H, full_matrices=True)[2], rank)


def lsq_operator(A: np.ndarray) -> np.ndarray:
    """P (n × m) with P b the least-squares solution of A x = b, for a small A (m × n) or a
    stack of them (leading axis N).

    The corrector's and tangent's linear algebra: P = (AᵀA + λI)⁻¹Aᵀ, the normal equations
    with a Tikhonov term λ = 1e-15·tr(AᵀA) (so an A without full column rank, e.g. at a
    bifurcation, still gives a finite, nearly minimum-norm step). For A of full column rank
    it equals the pseudo-inverse to ≈ cond(A)²·1e-16 relative, and costs one small inverse
    instead of an SVD: a Newton step needs no more (it converges on the residual).
    """
    At = np.swapaxes(A, -1, -2)
    M = At @ A
    diag = np.einsum("...ii->...i", M)  # a writable view of the diagonals
    diag += 1e-15 * diag.sum(axis=-1, keepdims=True) + 1e-300
    return np.linalg.inv(M) @ At


#: :func:`full_rank_pinv` leaves to the SVD the matrices whose max|A|·max|A⁺| exceeds this
#: (a lower bound of cond(A) to within max(m, n)^1.5: far below the SVD's own cut-off, 1e15).
FULL_RANK_COND = 1e10


def full_rank_pinv(A: np.ndarray) -> np.ndarray:
    """The pseudo-inverse A⁺ (n × m) of a stack of small matrices A (N × m × n) of full rank,
    of their rows or of their columns, without an SVD (``scripts/bench_linalg.py``: 0.17×
    its cost at 36 × 36, about 0.4× at 35 × 36 and 18 × 14; a rank-deficient matrix pays
    the QR on top of the SVD, 1.4×).

    Square A: A⁻¹ from an LU factorisation with partial pivoting. Tall A = Q R (Householder):
    A⁺ = R⁻¹Qᵀ; wide A, Aᵀ = Q R: A⁺ = Q R⁻ᵀ, the minimum-norm right inverse. All backward
    stable, as the SVD is, and equal to ``np.linalg.pinv`` to about cond(A)·1e-16 relative.
    Neither factorisation reveals a rank reliably, so a matrix whose result is not finite or
    shows cond(A) ≳ :data:`FULL_RANK_COND` (rank-deficient or nearly: rows that vanish
    identically, a bifurcation) takes ``np.linalg.pinv`` itself, with its cut-off. A matrix
    with a NaN or infinite entry (a corrector iterate where the equations are undefined),
    or whose SVD does not converge, gets NaN, not an exception: its row's Newton step
    fails, the stack's others go on.
    """
    N, m, n = A.shape
    out = None
    if m == n:
        try:
            out = np.linalg.inv(A)
        except np.linalg.LinAlgError:  # an exactly singular one stops the stack's LU
            pass
    if out is None:
        out = np.full((N, n, m), np.nan)
        Q, R = np.linalg.qr(np.swapaxes(A, 1, 2) if m < n else A)
        d = np.abs(np.einsum("kii->ki", R))
        ok = np.flatnonzero(d.min(axis=1, initial=np.inf) > 1e-300)  # solvable
        X = np.linalg.solve(R[ok], np.swapaxes(Q[ok], 1, 2))
        out[ok] = np.swapaxes(X, 1, 2) if m < n else X
    with np.errstate(invalid="ignore"):
        cond = np.abs(A).max(axis=(1, 2), initial=0.0) * np.abs(out).max(axis=(1, 2), initial=0.0)
    bad = ~(cond <= FULL_RANK_COND)  # NaN too
    finite = np.isfinite(A).all(axis=(1, 2))
    out[~finite] = np.nan  # no pseudo-inverse: the caller's step fails on that row
    bad &= finite
    if bad.any():
        out[bad] = _pinv_or_nan(A[bad])
    return out


def _pinv_or_nan(A: np.ndarray) -> np.ndarray:
    """``np.linalg.pinv`` of a stack; a matrix whose SVD does not converge (finite, but
    with entries of wildly different magnitudes: a diverging corrector iterate) gets NaN."""
    try:
        return np.linalg.pinv(A)
    except np.linalg.LinAlgError:
        out = np.full(A.shape[:-2] + A.shape[:-3:-1], np.nan)
        for k in range(len(A)):
            try:
                out[k] = np.linalg.pinv(A[k])
            except np.linalg.LinAlgError:
                pass
        return out


def right_singular(H: np.ndarray, rank: int, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """σ(H) ``(N, min(nr, nv))`` and an orthonormal ``vt`` ``(N, nv, nv)`` for a batch of
    Jacobians ``H`` ``(N, nr, nv)`` of generic rank ``rank``: what a full SVD gives for
    ranks and null spaces (:func:`null_space`), at half its cost or less.

    Where the rows of H that are not zero throughout the batch number exactly ``rank`` (the
    loops' equations independent, the planar ones' out-of-plane rows dropped), a
    Householder QR of their transpose, Hᵀ = Q R, gives it: vt = Qᵀ (the first ``rank``
    rows span H's row space, the others its null space, orthogonal to working precision
    whatever H's conditioning) and σ(H) = σ(R), R ``rank`` × ``rank`` (both backward
    stable, as the SVD is). A row where σ(R) shows a rank below ``rank`` by ``tol`` (a
    configuration-space singularity: the null space is larger than Q's last columns) takes
    the SVD's σ and vt. The null-space basis differs from the SVD's by a rotation within
    the null space; everything computed from it (σ of S_a T and J_e T, |det|, their ranks)
    does not depend on the basis. Elsewhere, the SVD throughout.
    """
    N, nr, nv = H.shape
    keep = np.flatnonzero(np.any(H != 0.0, axis=(0, 2))) if N else np.zeros(0, dtype=int)
    if not N or rank < 1 or rank >= nv or len(keep) != rank:
        _, s, vt = np.linalg.svd(H, full_matrices=True)
        return s, vt
    Q, R = np.linalg.qr(np.swapaxes(H[:, keep], 1, 2), mode="complete")
    s = np.zeros((N, min(nr, nv)))
    s[:, :rank] = singular_values(R[:, :rank])
    vt = np.swapaxes(Q, 1, 2)
    low = np.flatnonzero(s[:, rank - 1] <= tol * s[:, 0])
    if len(low):
        _, s[low], vt[low] = np.linalg.svd(H[low], full_matrices=True)
    return s, vt


def singular_values(M: np.ndarray) -> np.ndarray:
    """σ of each matrix in a batch ``(N, p, q)``, descending ``(N, min(p, q))``:
    ``np.linalg.svd(M, compute_uv=False)``, in closed form for 2 × 2 matrices (a planar
    two-DoF mechanism's S_a T and J_e T, the R of its H), where LAPACK's per-matrix cost
    (≈ 1.5 µs) is most of the work, and from the Gram matrix where the smaller dimension
    is 3 to 6 (:func:`_gram_singular_values`: a spatial or three-DoF mechanism's).

    For M = [[a, b], [c, d]]: σ₁ = √(E² + H²) + √(F² + G²) with E, F = (a ± d)/2 and G, H =
    (c ± b)/2 (no cancellation), and σ₂ = |ad − bc| / σ₁. Both are accurate to a few ε·σ₁,
    as the SVD's are (an absolute error of round-off times the largest singular value;
    tested against it down to σ₂/σ₁ = 1e-13).
    """
    if M.shape[1:] != (2, 2):
        if GRAM_SIZES[0] <= min(M.shape[1:]) <= GRAM_SIZES[1] and len(M):
            return _gram_singular_values(M)
        return np.linalg.svd(M, compute_uv=False)
    a, b, c, d = M[:, 0, 0], M[:, 0, 1], M[:, 1, 0], M[:, 1, 1]
    s1 = np.hypot(0.5 * (a + d), 0.5 * (c - b)) + np.hypot(0.5 * (a - d), 0.5 * (c + b))
    out = np.empty((len(M), 2))
    out[:, 0] = s1
    with np.errstate(invalid="ignore", divide="ignore"):
        out[:, 1] = np.where(s1 > 0, np.abs(a * d - b * c) / s1, 0.0)
    return out


#: The smaller dimensions (inclusive) whose singular values :func:`singular_values` takes
#: from the Gram matrix: where LAPACK's symmetric eigensolver costs half its SVD.
GRAM_SIZES = (3, 6)
#: Below this σ_min / σ₁ a row's singular values are the SVD's (see
#: :func:`_gram_singular_values`).
GRAM_RATIO = 1e-2


def _gram_singular_values(M: np.ndarray) -> np.ndarray:
    """σ of a batch ``(N, p, q)`` as the square roots of the smaller Gram matrix's
    eigenvalues (M Mᵀ or MᵀM, LAPACK's ``syevd``: about half the SVD's cost at 3 × 3 to
    6 × 6; ``scripts/bench_analyze.py``'s σ(SaT) columns time it).

    Forming and solving G = MᵀM is backward stable in G, so each eigenvalue carries an
    absolute error of a few ε·σ₁² and σ_i one of a few ε·σ₁²/σ_i: as accurate as the SVD
    (a few ε·σ₁) while σ_i is within a small factor of σ₁, worse as σ_i shrinks. Rows
    where σ_min < :data:`GRAM_RATIO`·σ₁ (singular and nearly singular matrices: where the
    small values matter) therefore take the SVD's values; the others keep an absolute
    error below about 100 ε·σ₁.
    """
    lam = np.linalg.eigvalsh(smaller_gram(M))[:, ::-1]  # descending
    s = np.sqrt(np.maximum(lam, 0.0))
    low = np.flatnonzero(~(s[:, -1] >= GRAM_RATIO * s[:, 0]) | ~(s[:, 0] > 0))
    if len(low):
        s[low] = np.linalg.svd(M[low], compute_uv=False)
    return s


def smaller_gram(M: np.ndarray) -> np.ndarray:
    """The smaller Gram matrix of each matrix of a batch ``(N, p, q)``: M Mᵀ ``(N, p, p)``
    where p ≤ q, else MᵀM ``(N, q, q)`` (its eigenvalues are the squared singular
    values)."""
    Mt = np.swapaxes(M, 1, 2)
    return M @ Mt if M.shape[1] <= M.shape[2] else Mt @ M


def tangent_basis(H: np.ndarray, rank: int) -> np.ndarray:
    """Orthonormal basis (columns, shape ``(n, n - rank)``) of the null space of one ``H``
    given its rank."""
    _, _, vt = np.linalg.svd(H, full_matrices=True)
    return vt[rank:].T.copy()


def row_space(H: np.ndarray, rank: int) -> np.ndarray:
    """Basis (columns) of the span of H's top ``rank`` left singular vectors."""
    return np.linalg.svd(H)[0][:, :rank]


def rank(s: np.ndarray, tol: float, scale: np.ndarray | float | None = None) -> np.ndarray:
    """Numerical ranks of a batch of descending singular-value rows.

    A singular value counts when it exceeds ``tol`` times the matrix's scale.

    Args:
        s: Singular values, shape ``(..., k)``, descending.
        tol: Relative tolerance.
        scale: The matrices' scales, shape ``(...)`` (default: their own σ₁).
    """
    if s.shape[-1] == 0:
        return np.zeros(s.shape[:-1], dtype=int)
    top = s[..., 0] if scale is None else np.broadcast_to(scale, s.shape[:-1])
    return np.sum((s > tol * top[..., None]) & (top[..., None] > 0), axis=-1)


def relative_sigma(s: np.ndarray, k: int, scale: np.ndarray | float | None = None
                   ) -> np.ndarray:
    """σ_k / scale for each row of ``s`` (shape ``(N, p)``; 1-based k; default scale σ₁).

    NaN where undefined (k ≤ 0); 0 where the matrix has fewer than k singular values or a
    zero scale.
    """
    n = s.shape[0]
    if k <= 0:
        return np.full(n, np.nan)
    if k > s.shape[1]:  # fewer rows than k: the missing singular values are zero
        return np.zeros(n)
    top = s[:, 0] if scale is None else np.broadcast_to(scale, (n,))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(top > 0, s[:, k - 1] / top, 0.0)


def top_singular_value(M: np.ndarray) -> np.ndarray:
    """σ₁ of each matrix in a batch ``(N, p, n)``; zeros when ``p == 0``.

    The scale of the end-effector test: σ₁(J_e) of the open tree's Jacobian. σ₁² is the
    largest eigenvalue of the smaller Gram matrix (M Mᵀ or MᵀM), which a symmetric
    eigensolver gets to full relative precision (only small eigenvalues lose it): σ₁
    agrees with the SVD's to ≈ 1e-15 and costs a third of it.
    """
    if M.shape[1] == 0:
        return np.zeros(M.shape[0])
    G = smaller_gram(M)
    if G.shape[1] == 2:  # the larger root of a 2 × 2 symmetric matrix's characteristic
        # polynomial, without cancellation (both terms are non-negative)
        lam = 0.5 * (G[:, 0, 0] + G[:, 1, 1]) + np.hypot(0.5 * (G[:, 0, 0] - G[:, 1, 1]),
                                                          G[:, 0, 1])
        return np.sqrt(np.maximum(lam, 0.0))
    return np.sqrt(np.maximum(np.linalg.eigvalsh(G)[:, -1], 0.0))


def manipulability(A: np.ndarray, B: np.ndarray, re: int) -> tuple[np.ndarray, np.ndarray]:
    """Park & Kim's manipulability (eqs. 3–4) for a batch where G = AᵀA is invertible.

    The proper values λ₁ ≥ … ≥ λ_re of J G⁻¹ Jᵀ with J = B = J_e T and G = (S_a T)ᵀ(S_a T),
    A = S_a T: condition number λ₁/λ_re and volume (λ₁⋯λ_re)^½.

    Args:
        A: S_a T, shape ``(N, n_a, m)``.
        B: J_e T, shape ``(N, n_out, m)``.
        re: Generic end-effector rank (how many proper values count).

    Returns:
        ``(condition_number, volume)``, each shape ``(N,)`` (inf where λ_re = 0).
    """
    G = np.swapaxes(A, 1, 2) @ A
    Mq = B @ np.linalg.solve(G, np.swapaxes(B, 1, 2))
    lam = np.clip(np.sort(np.linalg.eigvalsh(Mq), axis=1)[:, ::-1][:, :re], 0.0, None)
    volume = np.sqrt(np.prod(lam, axis=1))
    with np.errstate(divide="ignore", invalid="ignore"):
        cond = lam[:, 0] / lam[:, -1]
    return cond, volume


def manipulability_volume(A: np.ndarray, B: np.ndarray, re: int, *, invertible: float = 1e-9,
                          sigma_a: np.ndarray | None = None,
                          dets: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """The volume of :func:`manipulability` per sample; NaN where G is not invertible
    (σ_min(A) ≤ ``invertible``: at or next to an actuator singularity). ``sigma_a``: the
    singular values of ``A`` ``(N, min(n_a, m))``, and ``dets``: det A and det B ``(N,)``
    (square case), if the caller has them.

    Where A and B are square and ``re`` is their size (as many actuators and outputs as
    the mobility), the proper values' product is det(B G⁻¹ Bᵀ) = det(B)² / det(A)², so the
    volume is |det B| / |det A|: two LU factorisations instead of a solve and an
    eigensolver, and no round-off from forming G."""
    if sigma_a is None:
        sigma_a = np.linalg.svd(A, compute_uv=False)
    ok = sigma_a[:, -1] > invertible
    vol = np.full(len(A), np.nan)
    if ok.any():
        m = A.shape[2]
        if A.shape[1] == B.shape[1] == m == re:
            da, db = dets if dets is not None else (np.linalg.det(A), np.linalg.det(B))
            vol[ok] = np.abs(db[ok] / da[ok])
        else:
            vol[ok] = manipulability(A[ok], B[ok], re)[1]
    return vol


def sigma_min_at_least(C: np.ndarray, c: float) -> np.ndarray:
    """Whether σ_min(C) ≥ ``c`` for each square matrix of a batch ``(N, k, k)`` (``c`` > 0).

    σ_min(C) ≥ c exactly when CᵀC − c²I is positive semidefinite; up to the boundary
    (σ_min = c, where either answer is round-off) that is Sylvester's criterion on its
    leading principal minors, in closed form for k ≤ 3 (a few stacked products instead of
    an SVD a matrix); the SVD's σ_min for larger k.
    """
    k = C.shape[1]
    if k > 3:
        return np.linalg.svd(C, compute_uv=False)[:, -1] >= c
    M = np.swapaxes(C, 1, 2) @ C
    M[:, np.arange(k), np.arange(k)] -= c * c
    ok = M[:, 0, 0] > 0
    if k >= 2:
        m2 = M[:, 0, 0] * M[:, 1, 1] - M[:, 0, 1] * M[:, 1, 0]
        ok &= m2 > 0
    if k == 3:
        ok &= np.linalg.det(M) > 0
    return ok


#: Newton–Schulz iterations :func:`orthogonal_factor` allows before a row takes the SVD.
POLAR_ITERATIONS = 12


def orthogonal_factor(X: np.ndarray) -> np.ndarray:
    """The orthogonal polar factor W Vᵀ (X = W Σ Vᵀ) of each square matrix of a batch
    ``(N, k, k)``: the orthogonal matrix nearest to X (orthogonal Procrustes).

    By the Newton–Schulz iteration X ← X (I + E/2), E = I − XᵀX, which keeps X's singular
    vectors and maps each σ to σ(3 − σ²)/2, so that E' = ¾E² + ¼E³: quadratic convergence
    from any σ in (0, √3), in a few steps for the nearly orthogonal matrices of
    neighbouring bases (each a few stacked products, against an SVD a matrix). A row is
    done after the step taken at ‖E‖_F < 1e-8 (then |E'| < 1e-16); rows not done within
    :data:`POLAR_ITERATIONS` (σ near 0), or whose ‖E‖_F is 2 or more (a σ may be beyond
    √3, whose image σ(3 − σ²)/2 is negative: it would converge to another orthogonal
    matrix), take the SVD's W Vᵀ.
    """
    X0 = np.asarray(X, dtype=float)
    X = X0.copy()
    eye = np.eye(X.shape[1])
    act = np.arange(len(X))
    fall = [np.zeros(0, dtype=int)]  # rows for the SVD
    for _ in range(POLAR_ITERATIONS):
        if not len(act):
            break
        Xa = X[act]
        E = eye - np.swapaxes(Xa, 1, 2) @ Xa
        X[act] = Xa + 0.5 * (Xa @ E)
        # ‖E‖_F bounds every |1 − σ²|: below 2, every σ is below √3
        err = np.sqrt(np.einsum("nij,nij->n", E, E))
        fall.append(act[~(err < 2.0)])  # σ ≥ √3 may converge elsewhere (or not finite)
        act = act[(err >= 1e-8) & (err < 2.0)]
    rows = np.concatenate([*fall, act])
    if len(rows):
        W, _, Vt = np.linalg.svd(X0[rows])
        X[rows] = W @ Vt
    return X
