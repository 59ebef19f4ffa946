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
The left and C-space forms need the whole ∂(Hᵀv)/∂q, and other joints (a free flyer) do
not commute: there the Lie brackets of the joints' twists give every column of the
derivative from the Jacobians at q alone, in one kinematics pass
(:mod:`closedchain.brackets`), where the mechanism has no mimic joints and its loops are of
types that give their derivatives (``point``). The rest take one central difference per
tangent coordinate (:meth:`ExtendedSystem.fd_jacobian` builds the full one for the tests).
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Hashable

import numpy as np

from . import linalg
from .classify import GenericRanks
from .constraints import (
    Kinematics,
    directional_derivatives,
    kinematics_batch,
    scaled_single,
    second_order,
    weighted_derivatives,
)
from .continuation import Equations, extra_evaluate, extra_residual, joint_bound, system_key
from .loops.base import FrameBatch
from .mechanism import Mechanism
from .second_order import polarize, quadratic_zeros, second_derivative

FD_EPS = 1e-6
#: Elements of the largest array (the neighbours' H) a block of finite-difference rows forms.
FD_BLOCK = 4_000_000
#: Singular values of an extended system's Jacobian below this fraction of its largest
#: count towards its nullity (one at a regular point of a singular curve).
NULLITY_TOL = 1e-7


class ExtendedSystem:
    """Loop equations plus a rank-loss condition; unknowns z = (q, y).

    Its Jacobian needs 3 kinematics evaluations for the right forms on one-degree-of-freedom
    joints; one, with the Jacobians' brackets, for the other forms and joints where the
    mechanism allows (:mod:`closedchain.brackets`); 2·nv + 1 otherwise. The tracer uses
    chord steps.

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
        #: Otherwise ∂c/∂q from the Jacobians' Lie brackets in one kinematics pass where the
        #: mechanism allows it (:func:`closedchain.constraints.second_order`), else central
        #: differences, 2·nv + 1 passes.
        self.brackets = bool(not self.directional and second_order(mech))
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
        #: For :func:`closedchain.continuation._rejoined` (a singular curve that reaches a
        #: cycle not through its seed goes round it until the sample limit otherwise): the
        #: q part's joint values and their distance, as the loop systems' (``LoopSystem.
        #: metric``), where every joint has one degree of freedom.
        self.metric = (mech.coordinates, mech.coordinate_distances) \
            if mech.scalar_joints else None
        #: Without the metric: lower bounds of the distances (a free flyer's joints' part,
        #: no SE(3) logarithm), so that _rejoined takes the full ones only where they are
        #: in doubt.
        self.distance_bounds = mech.joint_part_distances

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
        return k.residual, k.H, self._m(k), k.end_effector

    def _m(self, k: Kinematics) -> np.ndarray:
        """M at the rows of the scaled kinematics ``k``: S_a, J_e or nothing (``(K, 0,
        nv)``), by the rank-loss condition's kind."""
        K = len(k.H)
        if self.kind == "actuator":
            return np.broadcast_to(self._S, (K, *self._S.shape))
        if self.kind == "end_effector":
            return k.J_e
        return np.zeros((K, 0, self.nv))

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
        """The rank-loss residual (without the normalisation), on stacks: ``H``
        ``(..., nr, nv)``, ``M`` ``(..., nm, nv)``, ``y`` ``(..., ny)``."""
        if self.form == "right":
            return np.concatenate([np.einsum("...ij,...j->...i", H, y),
                                   np.einsum("...ij,...j->...i", M, y)], axis=-1)
        assert self.P is not None
        if self.form == "left":
            u, mu = y[..., : self.nm], y[..., self.nm:]
            return np.einsum("...ji,...j->...i", M, u) \
                - np.einsum("...ji,...j->...i", H, mu @ self.P.T)
        return np.einsum("...ji,...j->...i", H, y @ self.P.T)

    def _cond_matrix(self, H: np.ndarray, M: np.ndarray) -> np.ndarray:
        """The rank-loss residual's matrix in y, :meth:`_cond` = A y (``(K, nc, ny)`` from
        ``H`` ``(K, nr, nv)`` and ``M`` ``(K, nm, nv)``): [H; M], [Mᵀ, −HᵀP] or HᵀP."""
        if self.form == "right":
            return np.concatenate([H, M], axis=1)
        assert self.P is not None
        HP = np.swapaxes(H, 1, 2) @ self.P
        return np.concatenate([np.swapaxes(M, 1, 2), -HP], axis=2) if self.form == "left" \
            else HP

    def split(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return z[: self._nq], z[self._nq:]

    def evaluate(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        F, J = self.evaluate_batch(z[None])
        return F[0], J[0]

    def fd_jacobian(self, z: np.ndarray) -> np.ndarray:
        """The Jacobian with ∂c/∂q by one central difference per tangent coordinate, as for
        any joints (what :meth:`evaluate`'s directional derivative must agree with)."""
        return self._fd_batch(np.asarray(z, dtype=float)[None])[1][0]

    def _held_rows(self, holds: Equations | None, a: int, b: int, K: int
                   ) -> Equations | None:
        """``holds`` for rows ``a:b`` of a batch of ``K``: their values of those rows where
        they hold a value a row (a stack's slices advanced together,
        :class:`closedchain.continuation.TaggedSystem`)."""
        targets = getattr(holds, "targets", None)
        if targets is None or np.ndim(targets) != 2 or len(targets) != K:
            return holds
        return holds.with_values(targets[a:b])  # type: ignore[union-attr]

    def _fd_batch(self, Z: np.ndarray, holds: Equations | None = None
                  ) -> tuple[np.ndarray, np.ndarray]:
        """F and J at the rows of ``Z`` with ∂c/∂q by one central difference per tangent
        coordinate (any joints): each row and its 2·nv neighbours q ⊕ ±ε e_i in one
        kinematics pass, in blocks of rows that bound its arrays (``holds``: the hold
        equations of these rows, default the system's)."""
        block = FD_BLOCK // ((2 * self.nv + 1) * (self.mech.nr + self.nm + 1) * self.nv)
        return self._blocks(Z, self.holds if holds is None else holds, max(1, block),
                            self._fd_rows)

    def _bracket_batch(self, Z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """F and J at the rows of ``Z`` with ∂c/∂q from the Jacobians' Lie brackets
        (:mod:`closedchain.brackets`): one kinematics pass, in blocks of rows that bound
        its ``(K, nv, nv)`` arrays."""
        block = FD_BLOCK // (8 * self.nv * max(self.nv, self.mech.nr + self.nm))
        return self._blocks(np.asarray(Z, dtype=float), self.holds, max(1, block),
                            self._bracket_rows)

    def _blocks(self, Z: np.ndarray, holds: Equations | None, block: int,
                rows: Callable[[np.ndarray, Equations | None],
                               tuple[np.ndarray, np.ndarray]]
                ) -> tuple[np.ndarray, np.ndarray]:
        """``rows(Z, holds)`` in blocks of at most ``block`` rows, each with its rows'
        hold equations."""
        K = len(Z)
        if K <= block:
            return rows(Z, holds)
        parts = [rows(Z[a:a + block], self._held_rows(holds, a, a + block, K))
                 for a in range(0, K, block)]
        return np.concatenate([f for f, _ in parts]), np.concatenate([j for _, j in parts])

    def _fd_rows(self, Z: np.ndarray, holds: Equations | None
                 ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`_fd_batch` of one block."""
        K, nq, nv = len(Z), self._nq, self.nv
        Q, Y = Z[:, :nq], Z[:, nq:]
        E = np.tile(np.diag(FD_EPS / self._vs), (K, 1))  # row k·nv + i: coordinate i
        Qr = np.repeat(Q, nv, axis=0)
        r, H, M, ee = self._kinematics(np.concatenate([
            Q, self.mech.integrate_batch(Qr, E), self.mech.integrate_batch(Qr, -E)]))
        n = K * nv

        def cond(a: int) -> np.ndarray:  # c at the neighbours from row a on, (K, nv, nc)
            return self._cond(H[a:a + n].reshape(K, nv, *H.shape[1:]),
                              M[a:a + n].reshape(K, nv, *M.shape[1:]), Y[:, None])

        dc_dq = np.swapaxes(cond(K) - cond(K + n), 1, 2) / (2 * FD_EPS)
        return self._assembled(Q, Y, r[:K], H[:K], M[:K], _first_rows(ee, K), dc_dq, holds)

    def _bracket_rows(self, Z: np.ndarray, holds: Equations | None
                      ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`_bracket_batch` of one block: c's derivative in q as one directional
        derivative of [H; M] along y (right forms) or one weighted derivative of
        Mᵀu − HᵀPμ (left) and HᵀPμ (C-space) -- :func:`closedchain.constraints.
        directional_derivatives` and :func:`~closedchain.constraints.weighted_derivatives`."""
        nq = self._nq
        Q, Y = Z[:, :nq], Z[:, nq:]
        ee_kind = self.kind == "end_effector"
        if self.form == "right":
            k, dH, dM = directional_derivatives(self.mech, Q, Y)
            dc_dq = np.concatenate([dH, dM if ee_kind else np.zeros((len(Z), self.nm,
                                                                     self.nv))], axis=1)
        else:
            assert self.P is not None
            if self.form == "left":  # c = Mᵀu − HᵀPμ
                u, V = Y[:, : self.nm], -(Y[:, self.nm:] @ self.P.T)
            else:  # c = HᵀPμ
                u, V = None, Y @ self.P.T
            k, dc_dq = weighted_derivatives(self.mech, Q, V, u if ee_kind else None)
        return self._assembled(Q, Y, k.residual, k.H, self._m(k), k.end_effector, dc_dq,
                               holds)

    def _assembled(self, Q: np.ndarray, Y: np.ndarray, r: np.ndarray, H: np.ndarray,
                   M: np.ndarray, ee: FrameBatch | None, dc_dq: np.ndarray,
                   holds: Equations | None) -> tuple[np.ndarray, np.ndarray]:
        """F and J of rows from their residuals, H, M, end-effector frames and ∂c/∂q
        ``(K, nc, nv)``."""
        K, nv = len(Q), self.nv
        c0 = self._cond(H, M, Y)
        dc_dy = self._cond_matrix(H, M)
        norm_y = Y if self.form != "left" else np.concatenate(
            [Y[:, : self.nm], np.zeros((K, self.ny - self.nm))], axis=1)
        nr, nc = r.shape[1], c0.shape[1]
        F = np.empty((K, self._size))
        J = np.zeros((K, self._size, self.n))
        F[:, :nr], F[:, nr:nr + nc] = r, c0
        F[:, nr + nc] = 0.5 * (np.einsum("ij,ij->i", norm_y, norm_y) - 1.0)
        J[:, :nr, :nv] = H
        J[:, nr:nr + nc, :nv] = dc_dq
        J[:, nr:nr + nc, nv:] = dc_dy
        J[:, nr + nc, nv:] = norm_y
        if holds is not None:
            F[:, nr + nc + 1:], J[:, nr + nc + 1:, :nv] = extra_evaluate(holds, Q, ee)
        return F, J

    def residual(self, z: np.ndarray) -> np.ndarray:
        if self.form != "right":
            return self.residual_batch(np.asarray(z, dtype=float)[None])[0]
        q, y = self.split(z)
        r, H, Je = scaled_single(self.mech, q)
        # filled in place (the tracer's most frequent call)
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
        directional neighbours (other forms: one for every row, :meth:`_bracket_batch`,
        where the mechanism allows; else :meth:`_fd_batch`, every row and its 2·nv)."""
        if self.brackets:
            return self._bracket_batch(Z)
        if not self.directional:
            return self._fd_batch(np.asarray(Z, dtype=float))
        K, nq, nv = len(Z), self._nq, self.nv
        Q, Y = Z[:, :nq], Z[:, nq:]
        E = FD_EPS * Y / self._vs
        k = kinematics_batch(self.mech, np.concatenate([
            Q, self.mech.integrate_batch(Q, E), self.mech.integrate_batch(Q, -E)]),
            scaled=True)
        H = k.H
        M = self._m(k)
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
        J[:, nr:nr + nc, nv:] = self._cond_matrix(H0, M0)
        J[:, nr + nc, nv:] = Y
        if self.holds is not None:
            F[:, nr + nc + 1:], J[:, nr + nc + 1:, :nv] = extra_evaluate(
                self.holds, Q, _first_rows(k.end_effector, K))
        return F, J

    def residual_batch(self, Z: np.ndarray) -> np.ndarray:
        """:meth:`residual` on rows (the right forms in one kinematics pass)."""
        K, nq = len(Z), self._nq
        Q, Y = Z[:, :nq], Z[:, nq:]
        if self.form != "right":
            r, H, M, ee = self._kinematics(Q)
            ny = Y[:, : self.nm] if self.form == "left" else Y
            F = np.concatenate([r, self._cond(H, M, Y),
                                0.5 * (np.einsum("ij,ij->i", ny, ny) - 1.0)[:, None]], axis=1)
            if self.holds is None:
                return F
            return np.concatenate([F, extra_residual(self.holds, Q, ee)], axis=1)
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

    def distances(self, q: np.ndarray, Q: np.ndarray) -> np.ndarray:
        """Nondimensional joint-space distances from configuration ``q`` to the rows of
        ``Q`` (the q part's metric; :func:`closedchain.continuation._rejoined` without
        :attr:`metric`)."""
        return self.mech.distances(q, Q)

    def config_batch(self, Z: np.ndarray) -> np.ndarray:
        return Z[:, : self._nq]

    # ------------------------------------------------------------------ start values
    def start_batch(self, Q: np.ndarray) -> np.ndarray:
        """z = (q, y) for each row of ``Q``, y the best rank-loss vector at q (the smallest
        right singular vector of the condition's matrix; for the left forms scaled to a
        unit actuator or output part where it has one), every row in one pass."""
        _, H, M = self._mats(Q)
        Y = np.linalg.svd(self._cond_matrix(H, M))[2][:, -1]
        if self.form == "left":
            nu = np.linalg.norm(Y[:, : self.nm], axis=1)
            Y = np.where(nu[:, None] > 1e-12, Y / np.where(nu > 1e-12, nu, 1.0)[:, None], Y)
        return np.concatenate([Q, Y], axis=1)

    def start(self, q: np.ndarray) -> np.ndarray:
        """:meth:`start_batch` of one configuration."""
        return self.start_batch(np.asarray(q, dtype=float)[None])[0]

    def nullity(self, J: np.ndarray) -> np.ndarray:
        """The nullity of each of the Jacobians ``J`` ``(K, size, n)`` (:data:`NULLITY_TOL`)."""
        return self._nullity(np.linalg.svd(J, compute_uv=False))

    def _nullity(self, s: np.ndarray) -> np.ndarray:
        """:meth:`nullity` from the Jacobians' singular values ``s`` ``(K, size)``."""
        return self.n - np.sum(s > NULLITY_TOL * s[:, :1], axis=1)

    def curve_tangents(self, Z: np.ndarray, J: np.ndarray | None = None
                       ) -> tuple[np.ndarray, np.ndarray]:
        """Tangents of the singular curve at solutions ``Z`` where this (right-form) system
        is degenerate in the one way a curve of two coincident singular sets makes it.

        Along such a curve [H; M] has a two-dimensional null space (Solo-12's front and
        hind legs of a side straight at once: each foot stands below its hip), so the
        solutions (q, y) are the curve times the circle of unit y in that null space, and
        the Jacobian's kernel is spanned by the curve's tangent and the turn r = (0, y₂) of
        y within it (y₂ ⟂ y). The tangent is the kernel vector ⟂ r; traced along it, the
        bordered corrector's minimum-norm steps add no turn of y, and the curve is followed
        as a regular one (the slice may be singular along it too -- its two sheets crossing
        there -- which leaves the corrector's steps defined all the same).

        Args:
            Z: The solutions, ``(K, nq + ny)``.
            J: The Jacobians there, ``(K, size, n)``, where the caller has them.

        Returns:
            (unit tangents ``(K, n)``, zero where not such a point; per row whether it is:
            nullity 2, y in the two-dimensional null space of [H; M], r in the kernel)
        """
        K, nq, nv = len(Z), self._nq, self.nv
        T, ok = np.zeros((K, self.n)), np.zeros(K, dtype=bool)
        if self.form != "right" or not K:
            return T, ok
        if J is None:
            J = self.evaluate_batch(Z)[1]
        _, s, vt = np.linalg.svd(J)
        nullity = self._nullity(s)
        _, H, M = self._mats(Z[:, :nq])
        A = self._cond_matrix(H, M)
        sa, N = np.linalg.svd(A)[1:]
        N = N[:, -2:]  # (K, 2, ny): the two smallest right singular vectors
        Y = Z[:, nq:]
        a = np.einsum("kij,kj->ki", N, Y)  # y in that basis
        y2 = a[:, 1:2] * N[:, 0] - a[:, 0:1] * N[:, 1]
        r = np.concatenate([np.zeros((K, nv)), y2], axis=1)
        kern = vt[:, -2:]  # (K, 2, n)
        c = np.einsum("kij,kj->ki", kern, r)
        t = c[:, 1:2] * kern[:, 0] - c[:, 0:1] * kern[:, 1]
        norm = np.linalg.norm(t, axis=1)
        two = (sa[:, -2] <= NULLITY_TOL * sa[:, 0]) & (np.abs(np.linalg.norm(a, axis=1) - 1.0)
                                                        < 1e-6)
        turn = np.linalg.norm(np.einsum("kij,kj->ki", J, r), axis=1) <= NULLITY_TOL * s[:, 0]
        ok = (nullity == 2) & two & turn & (norm > 0.5)
        T[ok] = t[ok] / norm[ok, None]
        return T, ok


def _first_rows(ee: FrameBatch | None, K: int) -> FrameBatch | None:
    """The first ``K`` rows of a pass's end-effector frame (the configurations themselves,
    before their finite-difference neighbours)."""
    if ee is None:
        return None
    return FrameBatch(ee.p[:K], None if ee.R is None else ee.R[:K],
                      None if ee.J is None else ee.J[:K])


def tangent_cone(mech: Mechanism, q: np.ndarray, generic: GenericRanks, P: np.ndarray, *,
                 tol: float = 1e-6, seed: int = 0) -> list[np.ndarray]:
    """Directions (nondimensional, unit) of the C-space branches through a singular point.

    A curve q(t) = q ⊕ (t v + ½t² w) stays on the loops to second order only if
    H v = 0 and r''[v, v] ∈ range(H); on null(H) this is a quadratic condition, solved on
    the unit sphere (for a simple bifurcation of a mobility-1 chain: two lines, four rays).

    Args:
        mech: The mechanism.
        q: The singular point.
        generic: Generic ranks.
        P: The generic row space of H (columns: :func:`closedchain.linalg.row_space` at a
            regular configuration). The left null space of H(q) holds the rows that vanish
            identically (no condition: their second derivatives vanish too) and, inside P,
            the obstructions the rank drop adds; only the latter condition r''[v, v]. (At q
            itself the top left singular vectors are no such basis: beyond H(q)'s rank
            they are an arbitrary part of its left null space.)
        tol: Relative singular-value tolerance.
        seed: Seed of the sphere's random starts.
    """
    k = kinematics_batch(mech, q[None], scaled=True)
    U, s, vt = np.linalg.svd(k.H[0], full_matrices=True)
    rank = int(np.sum(s > tol * s[0]))
    N = vt[rank:].T
    if N.shape[1] <= generic.mobility:
        return []
    W = P @ (P.T @ U[:, rank:])  # the obstructions: left null vectors' parts in P
    u, sw, _ = np.linalg.svd(W, full_matrices=False)
    Uperp = u[:, sw > 0.5]

    def second(v: np.ndarray) -> np.ndarray:
        return Uperp.T @ second_derivative(mech, q, v)

    alphas = quadratic_zeros(polarize(N, second), np.random.default_rng(seed), 1e-6)
    out = []
    for a in alphas:
        v = N @ a
        out += [v, -v]
    return out
