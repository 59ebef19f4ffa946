"""Second-order conditions on the loop equations, shared by the tangent cone at a
bifurcation (:func:`closedchain.singular.tangent_cone`) and the locked-motion test
(:mod:`closedchain.degeneracy`).

A curve q(t) = q ⊕ (t v + ½t² w) through a point where the loops close stays on them to
second order only if H v = 0 and r''[v, v] ∈ range(H). Projected on the obstructions (the
left null space), r''[v, v] is a quadratic map of v on a kernel basis N, v = Nα; its zeros
on the unit sphere are the directions that can continue.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .constraints import kinematics_batch
from .mechanism import Mechanism


def second_derivative(mech: Mechanism, q: np.ndarray, v: np.ndarray, eps: float = 1e-5
                       ) -> np.ndarray:
    """d²/dt² of the nondimensional loop residual along t ↦ q ⊕ t v (v nondimensional),
    by central differences of the exact Jacobian."""
    dv = v / mech.v_scale * eps
    k = kinematics_batch(mech, np.stack([mech.integrate(q, dv), mech.integrate(q, -dv)]),
                         scaled=True)
    return (k.H[0] - k.H[1]) @ v / (2 * eps)


def polarize(N: np.ndarray, f: Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
    """The symmetric bilinear form of a quadratic map f on span(N) by polarisation:
    Q_ij = ¼ (f(n_i + n_j) − f(n_i − n_j)), Q_ii = f(n_i); shape (k, k, p)."""
    k = N.shape[1]
    Q = None
    for i in range(k):
        for j in range(i, k):
            val = f(N[:, i]) if i == j else 0.25 * (f(N[:, i] + N[:, j]) - f(N[:, i] - N[:, j]))
            if Q is None:
                Q = np.zeros((k, k, len(val)))
            Q[i, j] = Q[j, i] = val
    return Q if Q is not None else np.zeros((0, 0, 0))


def quadratic_zeros(Q: np.ndarray, rng: np.random.Generator, thresh: float
                          ) -> list[np.ndarray]:
    """Unit α with ‖Σ α_i α_j Q_ij‖ ≈ 0 (Q: k×k×p symmetric), by sampling + refinement
    (Gauss–Newton on the sphere: minimise ‖q(α)‖² with α ← α/‖α‖ after each step; the
    4k best of 65k starts refined together, each until its step is below 1e-14)."""
    k = Q.shape[0]
    A = np.concatenate([np.eye(k), rng.normal(size=(64 * k, k))])
    A /= np.linalg.norm(A, axis=1, keepdims=True)
    vals = np.linalg.norm(np.einsum("si,sj,ijp->sp", A, A, Q), axis=1)
    order = np.argsort(vals, kind="stable")[: 4 * k]
    a = A[order]
    run = np.ones(len(a), dtype=bool)
    for _ in range(50):
        i = np.flatnonzero(run)
        if not len(i):
            break
        ai = a[i]
        J = 2 * np.einsum("sj,ijp->spi", ai, Q)  # ∂q/∂α
        J = J - np.einsum("sp,si->spi", np.einsum("spi,si->sp", J, ai), ai)  # on the sphere
        qa = np.einsum("si,sj,ijp->sp", ai, ai, Q)
        step = -np.einsum("sip,sp->si", np.linalg.pinv(J), qa)  # least squares, min norm
        ai = ai + step
        a[i] = ai / np.linalg.norm(ai, axis=1, keepdims=True)
        run[i] = np.linalg.norm(step, axis=1) >= 1e-14
    res = np.linalg.norm(np.einsum("si,sj,ijp->sp", a, a, Q), axis=1)
    out: list[np.ndarray] = []
    for x, r in zip(a, res.tolist(), strict=True):
        if r <= thresh and not any(abs(abs(x @ o) - 1) < 1e-6 for o in out):
            out.append(x)
    return out
