"""``weld``: frames A and B coincide (a rigid cut), 6 equations.

r = log6(A⁻¹B) [m, rad];  H = Jlog6(A⁻¹B) (J_B − Ad(B⁻¹A) J_A) with LOCAL frame Jacobians
(the right-trivialised derivative of log6, Pinocchio's ``Jlog6``).

Batched in numpy with Pinocchio's formulas (``pinocchio/spatial/log.hxx``): with
M = A⁻¹B = (R, p), θ the rotation angle and ω = log3(R),

* log6(M) = (α p − ½ ω × p + β (ω·p) ω, ω), α = θ sin θ / (2 (1 − cos θ)),
  β = 1/θ² − sin θ / (2 θ (1 − cos θ));
* Jlog6(M) = [[J3, C J3], [0, J3]] with Jlog3 J3 = α I + β ω ωᵀ + ½ [ω] and
  C = u ωᵀ + β ω pᵀ + β (ω·p) I + ½ [p], u = γ (ω·p) ω − (θ² γ + 2 β) p,
  γ = −2/θ⁴ + (1 + sin θ / θ) / (2 θ² (1 − cos θ));

α, β, γ by their Taylor series below θ = 0.1 (:func:`closedchain.liegroups.
log6_coefficients`). Rows within 0.05 rad of a half turn (where the
axis from R − Rᵀ loses its digits) are Pinocchio's own ``log6`` / ``Jlog6``, row by row.
``tests/test_loops.py`` checks both against Pinocchio at random placements and small and
near-half-turn angles; ``tests/test_constraints.py`` checks H against finite differences.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from ..liegroups import log6_coefficients
from ..linalg import cross
from .base import FrameBatch, LoopType, register

#: Below this angle [rad] θ / (2 sin θ) is its Taylor series.
SMALL = 1e-3
#: Within this of π [rad] a row is Pinocchio's (the axis from R − Rᵀ loses digits there).
HALF_TURN = 0.05


def _skew(v: np.ndarray) -> np.ndarray:
    """[v]× of rows ``(K, 3)``: ``(K, 3, 3)``."""
    S = np.zeros((*v.shape[:-1], 3, 3))
    S[..., 0, 1], S[..., 0, 2], S[..., 1, 2] = -v[..., 2], v[..., 1], -v[..., 0]
    S[..., 1, 0], S[..., 2, 0], S[..., 2, 1] = v[..., 2], -v[..., 1], v[..., 0]
    return S


def _relative(A: FrameBatch, B: FrameBatch) -> tuple[np.ndarray, np.ndarray]:
    """A⁻¹B as (R ``(K, 3, 3)``, p ``(K, 3)``)."""
    assert A.R is not None and B.R is not None  # (a weld reads orientations)
    Rt = np.swapaxes(A.R, 1, 2)
    return Rt @ B.R, np.einsum("kij,kj->ki", Rt, B.p - A.p)


def _log3(R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Angles θ ``(K,)`` and rotation vectors ω ``(K, 3)`` of rotations away from a half
    turn."""
    vee = np.empty((len(R), 3))  # 2 sin θ · axis
    vee[:, 0] = R[:, 2, 1] - R[:, 1, 2]
    vee[:, 1] = R[:, 0, 2] - R[:, 2, 0]
    vee[:, 2] = R[:, 1, 0] - R[:, 0, 1]
    s = 0.5 * np.sqrt(np.einsum("ki,ki->k", vee, vee))
    theta = np.arctan2(s, 0.5 * (np.einsum("kii->k", R) - 1.0))  # well conditioned
    small = theta < SMALL
    if small.all():
        f = 0.5 + theta**2 * (1 / 12 + 7 * theta**2 / 720)
    else:
        f = np.where(small, 0.5 + theta**2 * (1 / 12 + 7 * theta**2 / 720),
                     theta / (2.0 * np.where(small, 1.0, s)))
    return theta, f[:, None] * vee


def _log6(R: np.ndarray, p: np.ndarray
          ) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
    """log6 rows ``(K, 6)``, and what :func:`_jlog6` needs (θ, ω, ω·p, α, β, γ); rows within
    :data:`HALF_TURN` of a half turn are left to :func:`_pinocchio_rows`."""
    theta, w = _log3(R)
    alpha, beta, gamma = log6_coefficients(theta)
    wp = np.einsum("ki,ki->k", w, p)
    out = np.empty((len(R), 6))
    out[:, :3] = alpha[:, None] * p - 0.5 * cross(w, p) + (beta * wp)[:, None] * w
    out[:, 3:] = w
    return out, (theta, w, wp, alpha, beta, gamma)


def _jlog6(p: np.ndarray, parts: tuple[np.ndarray, ...]) -> np.ndarray:
    """Jlog6 rows ``(K, 6, 6)`` from p and :func:`_log6`'s parts."""
    theta, w, wp, alpha, beta, gamma = parts
    ww = w[:, :, None] * w[:, None, :]
    J3 = beta[:, None, None] * ww + 0.5 * _skew(w)
    J3[:, [0, 1, 2], [0, 1, 2]] += alpha[:, None]
    u = (gamma * wp)[:, None] * w - (theta**2 * gamma + 2.0 * beta)[:, None] * p
    C = u[:, :, None] * w[:, None, :] + beta[:, None, None] * (w[:, :, None] * p[:, None, :]) \
        + 0.5 * _skew(p)
    C[:, [0, 1, 2], [0, 1, 2]] += (wp * beta)[:, None]
    out = np.zeros((len(theta), 6, 6))
    out[:, :3, :3] = J3
    out[:, 3:, 3:] = J3
    out[:, :3, 3:] = C @ J3
    return out


def _pinocchio_rows(R: np.ndarray, p: np.ndarray, rows: np.ndarray, jacobian: bool = True
                    ) -> tuple[np.ndarray, np.ndarray | None]:
    """Pinocchio's log6 ``(k, 6)`` and (with ``jacobian``) Jlog6 ``(k, 6, 6)`` of the given
    rows."""
    Ms = [pin.SE3(R[i], p[i]) for i in rows.tolist()]
    return (np.array([pin.log6(M).vector for M in Ms]),
            np.array([pin.Jlog6(M) for M in Ms]) if jacobian else None)


@register
class Weld(LoopType):
    name = "weld"
    size = 6
    length_rows = (0, 1, 2)  # the linear part of log6
    summary = "the two frames coincide (6 equations)"

    def residual_batch(self, A: FrameBatch, B: FrameBatch) -> np.ndarray:
        R, p = _relative(A, B)
        r, parts = _log6(R, p)
        half = np.flatnonzero(parts[0] > math.pi - HALF_TURN)
        if len(half):
            r[half] = _pinocchio_rows(R, p, half, jacobian=False)[0]
        return r

    def evaluate_batch(self, A: FrameBatch, B: FrameBatch) -> tuple[np.ndarray, np.ndarray]:
        R, p = _relative(A, B)
        r, parts = _log6(R, p)
        Jl = _jlog6(p, parts)
        half = np.flatnonzero(parts[0] > math.pi - HALF_TURN)
        if len(half):
            r[half], Jl[half] = _pinocchio_rows(R, p, half)
        # J_B − Ad(B⁻¹A) J_A on LOCAL Jacobians is B's rotation (transposed, both rows)
        # of the world-aligned relative twist: ω_B − ω_A, and v_B − v_A − ω_A × (p_B − p_A)
        assert A.J is not None and B.J is not None and B.R is not None
        D = B.J - A.J
        D[:, :3] += cross((B.p - A.p)[:, :, None], A.J[:, 3:], axis=1)  # (p_B − p_A) × ω_A
        RbT = np.swapaxes(B.R, 1, 2)
        G = np.empty_like(Jl)  # Jlog6 · blockdiag(R_Bᵀ, R_Bᵀ)
        G[:, :, :3] = Jl[:, :, :3] @ RbT
        G[:, :, 3:] = Jl[:, :, 3:] @ RbT
        return r, G @ D
