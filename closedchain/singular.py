"""Singular sets as solutions of extended systems (refinement and tracing).

Each singularity type is the rank loss of a matrix built on the tangent space null(H):

* ``actuator``: [H; S_a] w = 0 has a solution w ≠ 0 (n_a ≥ m), or, under-actuated,
  S_aᵀ u ∈ row(H) for some u ≠ 0;
* ``end_effector``: [H; J_e] w = 0 (as many outputs as generic rank r_e = m), or
  J_eᵀ u ∈ row(H) (r_e = n_out < m);
* ``configuration_space``: Hᵀ P μ = 0 for some unit μ, with P a fixed basis of H's generic
  row space (this ignores rows that vanish identically, as in planar mechanisms).

Together with the loop equations these are Moore–Spence-type extended systems: regular at
simple singular points, so Gauss–Newton converges quadratically onto the singular set, and
for mobility 2 their solution sets are the singular curves, traced by
:mod:`closedchain.continuation`. Derivatives of H w (and J_e w) with respect to q are central
differences of the exact Jacobians (error O(ε²) with ε = 1e-6).

For the right forms on joints of one degree of freedom each (an abelian group: partial
derivatives commute), ∂(H y)/∂q is one directional derivative, ∂(H y)/∂q_i = Σ_j y_j
∂_i∂_j r = ∂_y H[:, i] (H is the derivative of the residual r), so the Jacobian costs three
kinematics evaluations (q and q ⊕ ±εy) instead of 2·nv + 1; likewise the position rows of
J_e (derivatives of the position). Angular rows of J_e are world angular velocities, not
derivatives of any function of q, and their partial derivatives do not commute; on a chain
of one-degree-of-freedom joints the world axis ω_j of joint j turns only with the joints
before it (∂ω_j/∂q_i = ω_i × ω_j for i before j, 0 otherwise), so

    ∂(J_ω y)/∂q_i = ∂_y J_ω[:, i] + ω_i × (J_ω y),

the directional derivative plus one cross product (the Lie bracket of the two motions).
Other joints keep one central difference per coordinate (:meth:`ExtendedSystem.fd_jacobian`
builds the full one for the tests).
"""

from __future__ import annotations

import copy
from collections.abc import Hashable

import numpy as np

from . import linalg
from .classify import GenericRanks
from .constraints import kinematics_batch, scaled_single
from .continuation import Equations, extra_evaluate, extra_residual, joint_bound, system_key
from .linalg import row_space
from .loops.base import FrameBatch
from .mechanism import Mechanism
from .second_order import polarize, quadratic_zeros, second_derivative

FD_EPS = 1e-6


class ExtendedSystem:
    """Loop equations plus a rank-loss condition; unknowns z = (q, y).

    Its Jacobian needs 3 kinematics evaluations for the right forms on one-degree-of-freedom
    joints, 2·nv + 1 otherwise; the tracer uses chord steps.

    Args:
        mech: The mechanism.
        kind: ``"actuator"``, ``"end_effector"`` or ``"configuration_space"``.
        generic: Generic ranks (decides the right- or left-null form).
        P: Generic row-space basis of H (nr × r_H), needed for the left forms.
        holds: Equations of a slice to satisfy too (:class:`closedchain.holds.
            HoldEquations`); the rank-loss condition stays the mechanism's.
    """

    def __init__(self, mech: Mechanism, kind: str, generic: GenericRanks,
                 P: np.ndarray | None = None, holds: Equations | None = None) -> None:
        self.mech, self.kind = mech, kind
        self.holds = holds
        m = generic.mobility
        na, nout = len(mech.actuated_v), len(mech.outputs)
        self.nv = mech.nv
        self.normal_equations = False
        if kind == "actuator":
            self.form = "right" if na >= m else "left"
            self.nm = na
        elif kind == "end_effector":
            re = generic.end_effector or 0
            self.form = "right" if re == m else "left"
            self.nm = nout
        elif kind == "configuration_space":
            self.form = "cspace"
            self.nm = 0
        else:
            raise ValueError(kind)
        if self.form in ("left", "cspace"):
            if P is None:
                raise ValueError("P (row-space basis) is required for this form")
            self.P: np.ndarray | None = P
            self.ny = (self.nm if self.form == "left" else 0) + P.shape[1]
        else:
            self.P = None
            self.ny = self.nv
        self.n = self.nv + self.ny
        self._nq = mech.nq
        #: rows of F: loops, rank-loss condition, normalisation, holds
        c_rows = {"right": mech.nr + self.nm, "left": self.nv}.get(self.form, self.nv)
        self._size = mech.nr + c_rows + 1 + (holds.size if holds is not None else 0)
        self._vs = mech.v_scale
        self._S = linalg.selection(mech.actuated_v, mech.nv)
        #: ∂(H y)/∂q (and ∂(M y)/∂q) as the one directional derivative ∂_y [H; M] (plus
        #: the bracket term on J_e's angular rows, :meth:`_bracket`)
        self.directional = bool(self.form == "right" and mech.scalar_joints)
        #: J_e's angular rows: (their indices among the outputs, the world axis 0-2 of each)
        ang = np.flatnonzero(mech.ee_rows >= 3) if kind == "end_effector" \
            else np.zeros(0, dtype=int)
        self._ang = (ang, mech.ee_rows[ang] - 3) if len(ang) else None
        #: With the directional derivative a Jacobian costs three kinematics: the corrector
        #: takes it at its start (else the chord reuses the last accepted point's).
        self.cheap_jacobian = self.directional
        #: diff_batch undoes retract_batch exactly (:class:`closedchain.continuation.
        #: LoopSystem`'s ``additive``)
        self.additive = mech.flat_groups
        #: the q part's distances are the mechanism's scaled joint differences: bounded
        #: below joint by joint (:func:`closedchain.continuation.joint_bound`)
        self.bound = joint_bound(mech)

    def merge_key(self) -> Hashable | None:
        """See :meth:`closedchain.continuation.LoopSystem.merge_key` (the right forms only:
        the others depend on their row-space basis P)."""
        if self.form != "right":
            return None
        return system_key(self.mech, self.holds, "extended", self.kind)

    @property
    def held(self) -> Equations | None:
        """The equations whose values a :class:`closedchain.continuation.TaggedSystem`
        sets per row."""
        return self.holds

    def with_held(self, holds: Equations | None) -> ExtendedSystem:
        """This system with other hold equations."""
        out = copy.copy(self)
        out.holds = holds
        return out

    # ------------------------------------------------------------------ pieces
    def _mats(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        r, H, M, _ = self._kinematics(Q)
        return r, H, M

    def _kinematics(self, Q: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, FrameBatch | None]:
        """Residuals, H and M (S_a, J_e or nothing), nondimensional, and the end-effector
        frame's placements and Jacobians [m, rad] at the rows of ``Q``."""
        k = kinematics_batch(self.mech, Q, scaled=True)
        if self.kind == "actuator":
            M = np.broadcast_to(self._S, (Q.shape[0], *self._S.shape))
        elif self.kind == "end_effector":
            M = k.J_e
        else:
            M = np.zeros((Q.shape[0], 0, self.nv))
        return k.residual, k.H, M, k.end_effector

    def _bracket(self, Jee: np.ndarray, Y: np.ndarray) -> np.ndarray:
        """The angular rows' correction to the directional derivative of J_e y: ω_i × (J_ω y)
        per tangent column i (module docstring), nondimensional like J_e.

        Args:
            Jee: The end-effector frame's LOCAL_WORLD_ALIGNED Jacobians [m, rad],
                ``(K, 6, nv)``.
            Y: The rank-loss vectors (nondimensional tangent coordinates), ``(K, nv)``.

        Returns:
            ``(K, n_out, nv)``: zero on the position rows.
        """
        assert self._ang is not None
        rows, axes = self._ang
        W = Jee[:, 3:]  # world axes ω_i [rad per unit of q_i]
        w = np.einsum("kij,kj->ki", W, Y / self._vs)  # J_ω y
        C = np.cross(W.transpose(0, 2, 1), w[:, None, :])  # (K, nv, 3): ω_i × w
        out = np.zeros((len(Y), self.nm, self.nv))
        out[:, rows] = C[:, :, axes].transpose(0, 2, 1) / self._vs
        return out * self.mech.out_scale[:, None]

    def _cond(self, H: np.ndarray, M: np.ndarray, y: np.ndarray) -> np.ndarray:
        """The rank-loss residual (without the normalisation)."""
        if self.form == "right":
            return np.concatenate([H @ y, M @ y])
        if self.form == "left":
            u, mu = y[: self.nm], y[self.nm:]
            return M.T @ u - H.T @ (self.P @ mu)
        return H.T @ (self.P @ y)

    def split(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return z[: self._nq], z[self._nq:]

    def evaluate(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self._evaluate(z, self.directional)

    def fd_jacobian(self, z: np.ndarray) -> np.ndarray:
        """The Jacobian with ∂c/∂q by one central difference per tangent coordinate, as for
        any joints (what :meth:`evaluate`'s directional derivative must agree with)."""
        return self._evaluate(z, False)[1]

    def _evaluate(self, z: np.ndarray, directional: bool) -> tuple[np.ndarray, np.ndarray]:
        q, y = self.split(z)
        nv = self.nv
        if directional:  # the configuration and q ⊕ ±εy in one batch
            e = FD_EPS * y / self._vs
            r, H, M, ee = self._kinematics(np.array([q, self.mech.integrate(q, e),
                                                     self.mech.integrate(q, -e)]))
            c0 = self._cond(H[0], M[0], y)
            dM = (M[1] - M[2]) / (2 * FD_EPS)
            if self._ang is not None:
                assert ee is not None and ee.J is not None
                dM = dM + self._bracket(ee.J[:1], y[None])[0]
            dc_dq = np.vstack([(H[1] - H[2]) / (2 * FD_EPS), dM])
        else:  # the configuration and 2·nv finite-difference neighbours in one batch
            Q = [q]
            for i in range(nv):
                e = np.zeros(nv)
                e[i] = FD_EPS / self._vs[i]
                Q += [self.mech.integrate(q, e), self.mech.integrate(q, -e)]
            r, H, M = self._mats(np.array(Q))
            c0 = self._cond(H[0], M[0], y)
            dc_dq = np.empty((len(c0), nv))
            for i in range(nv):
                dc_dq[:, i] = (self._cond(H[1 + 2 * i], M[1 + 2 * i], y)
                               - self._cond(H[2 + 2 * i], M[2 + 2 * i], y)) / (2 * FD_EPS)
        if self.form == "right":
            dc_dy = np.vstack([H[0], M[0]])
            norm_y = y
        elif self.form == "left":
            dc_dy = np.hstack([M[0].T, -H[0].T @ self.P])
            norm_y = np.concatenate([y[: self.nm], np.zeros(self.ny - self.nm)])
        else:
            dc_dy = H[0].T @ self.P
            norm_y = y
        nr, nc = len(r[0]), len(c0)
        F = np.empty(self._size)
        J = np.zeros((self._size, self.n))
        F[:nr], F[nr:nr + nc], F[nr + nc] = r[0], c0, 0.5 * (norm_y @ norm_y - 1.0)
        J[:nr, :nv] = H[0]
        J[nr:nr + nc, :nv] = dc_dq
        J[nr:nr + nc, nv:] = dc_dy
        J[nr + nc, nv:] = norm_y
        if self.holds is not None:
            F[nr + nc + 1:], J[nr + nc + 1:, :nv] = self.holds.evaluate(q)
        return F, J

    def residual(self, z: np.ndarray) -> np.ndarray:
        q, y = self.split(z)
        r, H, Je = scaled_single(self.mech, q)
        if self.form == "right":  # filled in place (the tracer's most frequent call)
            nr = len(r)
            F = np.empty(self._size)
            F[:nr] = r
            F[nr:2 * nr] = H @ y
            k = 2 * nr + self.nm
            F[2 * nr:k] = y[self.mech.actuated_v] if self.kind == "actuator" else Je @ y
            F[k] = 0.5 * (y @ y - 1.0)
            if self.holds is not None:  # scaled_single left q's placements in the workspace
                F[k + 1:] = self.holds.residual(q, self.mech.workspace())
            return F
        M = self._S if self.kind == "actuator" else (Je if self.kind == "end_effector" else
                                                      np.zeros((0, self.nv)))
        c = self._cond(H, M, y)
        r = r[None]
        if self.form == "left":
            ny = y[: self.nm]
        else:
            ny = y
        F = np.concatenate([r[0], c, [0.5 * (ny @ ny - 1.0)]])
        if self.holds is None:
            return F
        # scaled_single left q's joint placements in the workspace
        return np.concatenate([F, self.holds.residual(q, self.mech.workspace())])

    def retract(self, z: np.ndarray, dz: np.ndarray) -> np.ndarray:
        q, y = self.split(z)
        qn = self.mech.integrate(q, dz[: self.nv] / self._vs)
        return np.concatenate([qn, y + dz[self.nv:]])

    def diff(self, z0: np.ndarray, z1: np.ndarray) -> np.ndarray:
        q0, y0 = self.split(z0)
        q1, y1 = self.split(z1)
        return np.concatenate([self.mech.wrapped_difference(q0, q1) * self._vs, y1 - y0])

    def q_part(self, dz: np.ndarray) -> np.ndarray:
        return dz[: self.nv]

    def config(self, z: np.ndarray) -> np.ndarray:
        return self.split(z)[0]

    # ------------------------------------------------------------------ batched
    def evaluate_batch(self, Z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`evaluate` on rows: one kinematics pass for every row and its two
        directional neighbours (other forms: row by row)."""
        if not self.directional:
            out = [self._evaluate(z, False) for z in Z]
            return np.array([f for f, _ in out]), np.array([j for _, j in out])
        K, nq, nv = len(Z), self._nq, self.nv
        Q, Y = Z[:, :nq], Z[:, nq:]
        E = FD_EPS * Y / self._vs
        k = kinematics_batch(self.mech, np.concatenate([
            Q, self.mech.integrate_batch(Q, E), self.mech.integrate_batch(Q, -E)]),
            scaled=True)
        H = k.H
        M = (k.J_e if self.kind == "end_effector"
             else np.broadcast_to(self._S, (3 * K, *self._S.shape)))
        H0, M0 = H[:K], M[:K]
        nr = self.mech.nr
        nc = nr + self.nm
        F = np.empty((K, self._size))
        J = np.zeros((K, self._size, self.n))
        F[:, :nr] = k.residual[:K]
        F[:, nr:2 * nr] = np.einsum("kij,kj->ki", H0, Y)
        F[:, 2 * nr:nr + nc] = np.einsum("kij,kj->ki", M0, Y)
        F[:, nr + nc] = 0.5 * (np.einsum("ij,ij->i", Y, Y) - 1.0)
        J[:, :nr, :nv] = H0
        J[:, nr:2 * nr, :nv] = (H[K:2 * K] - H[2 * K:]) / (2 * FD_EPS)
        J[:, 2 * nr:nr + nc, :nv] = (M[K:2 * K] - M[2 * K:]) / (2 * FD_EPS)
        if self._ang is not None:
            assert k.end_effector is not None and k.end_effector.J is not None
            J[:, 2 * nr:nr + nc, :nv] += self._bracket(k.end_effector.J[:K], Y)
        J[:, nr:2 * nr, nv:] = H0
        J[:, 2 * nr:nr + nc, nv:] = M0
        J[:, nr + nc, nv:] = Y
        if self.holds is not None:
            ee = k.end_effector
            ee0 = None if ee is None else FrameBatch(ee.p[:K], None if ee.R is None
                                                     else ee.R[:K],
                                                     None if ee.J is None else ee.J[:K])
            F[:, nr + nc + 1:], J[:, nr + nc + 1:, :nv] = extra_evaluate(self.holds, Q, ee0)
        return F, J

    def residual_batch(self, Z: np.ndarray) -> np.ndarray:
        """:meth:`residual` on rows (the right forms in one kinematics pass)."""
        if self.form != "right":
            return np.array([self.residual(z) for z in Z])
        K, nq = len(Z), self._nq
        Q, Y = Z[:, :nq], Z[:, nq:]
        k = kinematics_batch(self.mech, Q, scaled=True)
        nr = self.mech.nr
        F = np.empty((K, self._size))
        F[:, :nr] = k.residual
        F[:, nr:2 * nr] = np.einsum("kij,kj->ki", k.H, Y)
        j = 2 * nr + self.nm
        F[:, 2 * nr:j] = Y[:, self.mech.actuated_v] if self.kind == "actuator" \
            else np.einsum("kij,kj->ki", k.J_e, Y)
        F[:, j] = 0.5 * (np.einsum("ij,ij->i", Y, Y) - 1.0)
        if self.holds is not None:
            F[:, j + 1:] = extra_residual(self.holds, Q, k.end_effector)
        return F

    def retract_batch(self, Z: np.ndarray, dZ: np.ndarray) -> np.ndarray:
        nq, nv = self._nq, self.nv
        return np.concatenate([self.mech.integrate_batch(Z[:, :nq], dZ[:, :nv] / self._vs),
                               Z[:, nq:] + dZ[:, nv:]], axis=1)

    def diff_batch(self, Z0: np.ndarray, Z1: np.ndarray) -> np.ndarray:
        nq = self._nq
        return np.concatenate([
            self.mech.wrapped_difference_batch(Z0[:, :nq], Z1[:, :nq]) * self._vs,
            Z1[:, nq:] - Z0[:, nq:]], axis=1)

    def q_part_batch(self, dZ: np.ndarray) -> np.ndarray:
        return dZ[:, : self.nv]

    def config_batch(self, Z: np.ndarray) -> np.ndarray:
        return Z[:, : self._nq]

    # ------------------------------------------------------------------ start values
    def start_batch(self, Q: np.ndarray) -> np.ndarray:
        """:meth:`start` for each row of ``Q`` (the right forms in one pass)."""
        if self.form != "right":
            return np.array([self.start(q) for q in Q])
        _, H, M = self._mats(Q)
        Y = np.linalg.svd(np.concatenate([H, M], axis=1))[2][:, -1]
        return np.concatenate([Q, Y], axis=1)

    def start(self, q: np.ndarray) -> np.ndarray:
        """z = (q, y) with y the best rank-loss vector at q (smallest singular vector)."""
        _, H, M = self._mats(q[None])
        H, M = H[0], M[0]
        if self.form == "right":
            y = np.linalg.svd(np.vstack([H, M]))[2][-1]
        elif self.form == "left":
            A = np.hstack([M.T, -H.T @ self.P])
            y = np.linalg.svd(A)[2][-1]
            nu = np.linalg.norm(y[: self.nm])
            y = y / nu if nu > 1e-12 else y
        else:
            y = np.linalg.svd(H.T @ self.P)[2][-1]
        return np.concatenate([q, y])


def tangent_cone(mech: Mechanism, q: np.ndarray, generic: GenericRanks, *, tol: float = 1e-6,
                 seed: int = 0) -> list[np.ndarray]:
    """Directions (nondimensional, unit) of the C-space branches through a singular point.

    A curve q(t) = q ⊕ (t v + ½t² w) stays on the loops to second order only if
    H v = 0 and r''[v, v] ∈ range(H); on null(H) this is a quadratic condition, solved on
    the unit sphere (for a simple bifurcation of a mobility-1 chain: two lines, four rays).
    """
    k = kinematics_batch(mech, q[None], scaled=True)
    U, s, vt = np.linalg.svd(k.H[0], full_matrices=True)
    rank = int(np.sum(s > tol * s[0]))
    N = vt[rank:].T
    if N.shape[1] <= generic.mobility:
        return []
    Uperp = U[:, rank:]
    # the generic left null space (rows that vanish identically) carries no condition
    P = row_space(k.H[0], generic.constraint)
    Uperp = Uperp - P @ (P.T @ Uperp)
    Uperp = Uperp[:, np.linalg.norm(Uperp, axis=0) > 0.5]

    def second(v: np.ndarray) -> np.ndarray:
        return Uperp.T @ second_derivative(mech, q, v)

    alphas = quadratic_zeros(polarize(N, second), np.random.default_rng(seed), 1e-6)
    out = []
    for a in alphas:
        v = N @ a
        out += [v, -v]
    return out
