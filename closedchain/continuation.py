"""Pseudo-arclength continuation of one-dimensional solution sets.

A *system* has unknowns z (a configuration, possibly with extra vector unknowns), a residual
F(z) with Jacobian J(z) whose null space is one-dimensional along the curve, and a retraction
z ⊕ dz that keeps configurations on their Lie groups. The tracer steps along the tangent
(predictor), projects back with Gauss–Newton on [F(z); tᵀ(z ⊖ z_pred)] = 0 (corrector), and
finds the next tangent from the bordered system [J; t_prevᵀ] t = [0; 1], which passes
through simple bifurcation points without switching branch. Step length is measured in the
nondimensional joint-space part of z.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import pinocchio as pin

from . import linalg
from .constraints import scaled_residual, scaled_single
from .mechanism import Mechanism


class System(Protocol):
    """What :func:`trace` needs from a system of equations."""

    n: int  #: tangent dimension of the unknowns
    cheap_jacobian: bool  #: a Jacobian costs about a residual (use full Newton, not chord)
    #: well-conditioned bordered systems: solve them by the normal equations
    #: (:func:`closedchain.linalg.lsq_operator`) instead of a pseudo-inverse
    normal_equations: bool

    def evaluate(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Residual F(z) and Jacobian J(z) (columns: tangent coordinates)."""
        ...

    def residual(self, z: np.ndarray) -> np.ndarray:
        """F(z) alone (cheaper than :meth:`evaluate`)."""
        ...

    def retract(self, z: np.ndarray, dz: np.ndarray) -> np.ndarray:
        """z ⊕ dz."""
        ...

    def diff(self, z0: np.ndarray, z1: np.ndarray) -> np.ndarray:
        """Tangent dz with z0 ⊕ dz = z1."""
        ...

    def q_part(self, dz: np.ndarray) -> np.ndarray:
        """Nondimensional joint-space part of a tangent (measures step lengths)."""
        ...

    def config(self, z: np.ndarray) -> np.ndarray:
        """The configuration part of z."""
        ...


@dataclass
class Curve:
    """A traced curve: samples in order, whether it closed, and why it ended.

    Attributes:
        points: Samples z (rows).
        tangents: Unit tangents at the samples.
        closed: The curve came back to its start.
        end: ``"closed"``, ``"limit"`` (within h/64 of a joint limit), ``"failed"`` (the corrector
            did not converge: an end point, cusp or junction), ``"stationary"`` (the joint
            part stopped moving) or ``"length"`` (hit the sample limit).
    """

    points: list[np.ndarray] = field(default_factory=list)
    tangents: list[np.ndarray] = field(default_factory=list)
    closed: bool = False
    end: str = ""
    #: The samples' configurations as rows of one growing array (for :func:`_rejoined`,
    #: which compares each new sample with all earlier ones: built once, not every step).
    _configs: np.ndarray | None = field(default=None, repr=False)
    _n_configs: int = field(default=0, repr=False)

    def configs(self, system: System, n: int) -> np.ndarray:
        """The first ``n`` samples' configurations, shape ``(n, nq)``."""
        buf, k = self._configs, self._n_configs
        if buf is None or len(buf) < n:
            q0 = system.config(self.points[0])
            grown = np.empty((max(64, 2 * n), len(q0)))
            if buf is not None:
                grown[:k] = buf[:k]
            self._configs = buf = grown
        for i in range(k, n):
            buf[i] = system.config(self.points[i])
        self._n_configs = max(k, n)
        return buf[:n]


def newton(system: System, z: np.ndarray, *, extra: tuple[np.ndarray, np.ndarray] | None = None,
           tol: float = 1e-12, max_iter: int = 12, J0: np.ndarray | None = None
           ) -> tuple[np.ndarray, float, bool]:
    """Gauss–Newton on F(z) = 0, optionally with one extra row tᵀ(z ⊖ z_ref) = 0.

    With ``J0`` (a Jacobian of F near z) the chord method is used: J0 is factorised once and
    only residuals are evaluated; it falls back to full Newton if convergence stalls.

    Returns:
        (z, residual norm, converged)
    """
    def full(zz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        F, J = system.evaluate(zz)
        if extra is not None:
            F = np.concatenate([F, [extra[0] @ system.diff(extra[1], zz)]])
            J = np.vstack([J, extra[0][None]])
        return F, J

    def res(zz: np.ndarray) -> np.ndarray:
        F = system.residual(zz)
        if extra is not None:
            F = np.concatenate([F, [extra[0] @ system.diff(extra[1], zz)]])
        return F

    pinv = None
    if J0 is not None:
        A = J0 if extra is None else np.vstack([J0, extra[0][None]])
        pinv = _solver(A, extra is not None and system.normal_equations)
        F = res(z)
    else:
        F, J = full(z)
        pinv = _solver(J, extra is not None and system.normal_equations)
    nrm = math.sqrt(float(F @ F))
    for _ in range(max_iter):
        if nrm <= tol:
            return z, nrm, True
        dz = -(pinv @ F)
        if not math.isfinite(float(dz @ dz)):
            return z, nrm, False
        z_new = system.retract(z, dz)
        F_new = res(z_new)
        n_new = math.sqrt(float(F_new @ F_new))
        if n_new > 0.25 * nrm and n_new > tol:  # slow: refresh the Jacobian
            F_new, J = full(z_new)
            pinv = _solver(J, extra is not None and system.normal_equations)
            n_new = math.sqrt(float(F_new @ F_new))
        z, F, nrm = z_new, F_new, n_new
    return z, nrm, nrm <= tol


def _solver(A: np.ndarray, normal: bool) -> np.ndarray:
    """The Gauss–Newton step operator of A: with ``normal`` (a bordered system -- the
    curve's equations and one row across it, full column rank at a regular point of the
    curve -- of a well-conditioned system) :func:`closedchain.linalg.lsq_operator`;
    otherwise the pseudo-inverse: for a projection onto the solution set (rank-deficient by
    the curve's dimension) its minimum-norm step does not drift along the set, and for the
    extended systems (finite-difference Jacobians, conditioning squared by the normal
    equations) it keeps the feet of perpendiculars to 1e-6."""
    if normal and A.shape[0] >= A.shape[1]:
        return linalg.lsq_operator(A)
    return np.linalg.pinv(A)


def tangent(system: System, z: np.ndarray, t_prev: np.ndarray | None = None,
            J: np.ndarray | None = None) -> np.ndarray:
    """Unit tangent of the solution curve at z (oriented along ``t_prev`` when given)."""
    if J is None:
        J = system.evaluate(z)[1]
    if t_prev is None:
        t = np.linalg.svd(J, full_matrices=True)[2][-1]
    else:
        # least squares of [J; t_prevᵀ] t = [0; 1]: the last column of the step operator
        t = _solver(np.vstack([J, t_prev[None]]), system.normal_equations)[:, -1]
    return t / math.sqrt(float(t @ t))


def trace(system: System, z0: np.ndarray, t0: np.ndarray, *, h: float, max_points: int = 20000,
          in_limits=None, tol: float = 1e-12) -> Curve:
    """Trace the solution curve through z0 along t0.

    Per step: one Jacobian (at the accepted point, giving the tangent and the chord matrix of
    the next corrector) and a few residual evaluations.

    Args:
        system: The equations.
        z0: A solution.
        t0: Initial direction (tangent coordinates).
        h: Step length (nondimensional joint space).
        max_points: Sample limit.
        in_limits: Optional predicate on configurations; the curve ends where it fails.
        tol: Corrector tolerance on the residual norm.
    """
    curve = Curve()
    J = system.evaluate(z0)[1]
    z, t = z0, tangent(system, z0, t0, J)
    curve.points.append(z)
    curve.tangents.append(t)
    travelled = 0.0
    step = h
    while len(curve.points) < max_points:
        tp = system.q_part(t)
        tq = math.sqrt(float(tp @ tp))
        if tq < 1e-9:
            curve.end = "stationary"
            return curve
        zp = system.retract(z, (step / tq) * t)
        zn, _, ok = newton(system, zp, extra=(t, zp), tol=tol,
                           J0=None if system.cheap_jacobian else J)
        if ok:
            dq = system.q_part(system.diff(z, zn))
            d = math.sqrt(float(dq @ dq))
            ok = bool(d < 2.5 * step)  # no jump to another branch
        if not ok:
            if step > h / 64:
                step /= 2
                continue
            curve.end = "failed"
            return curve
        if in_limits is not None and not in_limits(system.config(zn)):
            if step > h / 64:  # close in on the limit: the curve ends within h/64 of it
                step /= 2
                continue
            curve.end = "limit"
            return curve
        J = system.evaluate(zn)[1]
        tn = tangent(system, zn, t, J)
        travelled += d
        z, t = zn, tn
        # closed: back near the start, moving the same way
        if travelled > 3 * h:
            back = np.linalg.norm(system.q_part(system.diff(z0, z)))
            if back < 0.75 * h and float(system.q_part(t) @ system.q_part(t0)) > 0:
                curve.closed = True
                curve.end = "closed"
                return curve
            j = _rejoined(system, curve, z, t, h)
            if j is not None:  # on a cycle already traced: from sample j on it repeats
                curve.closed = j <= 2  # within a few samples of the start: closed
                curve.end = "closed" if curve.closed else "joined"
                return curve
        curve.points.append(z)
        curve.tangents.append(t)
        step = min(h, step * 2)
    curve.end = "length"
    return curve


#: Samples just behind the tracer that :func:`_rejoined` ignores.
_RECENT = 8


def _rejoined(system: System, curve: Curve, z: np.ndarray, t: np.ndarray, h: float
              ) -> int | None:
    """The earlier sample the tracer has come back to, moving the same way, if any.

    A curve that reaches a cycle not through its start (after crossing, within the jump
    guard, onto another branch near a singular point) would otherwise go round it until
    the sample limit: at the Delta's held slices, 20000 samples a curve. Checked against
    the samples more than :data:`_RECENT` steps back, within h/2 and with tangents
    within 25° (so a crossing branch is not taken for the same one).
    """
    dist = getattr(system, "distances", None)
    n = len(curve.points) - _RECENT
    if dist is None or n <= 0:
        return None
    d = dist(system.config(z), curve.configs(system, n))
    j = int(np.argmin(d))
    if d[j] >= 0.5 * h:
        return None
    a, b = system.q_part(t), system.q_part(curve.tangents[j])
    if float(a @ b) <= 0.9 * float(np.linalg.norm(a) * np.linalg.norm(b)):
        return None
    return j


class Equations(Protocol):
    """Extra equations h(q) = 0 appended to a system (e.g. :class:`closedchain.holds.
    HoldEquations`): nondimensional residual and Jacobian (tangent columns)."""

    size: int

    def residual(self, q: np.ndarray, data: pin.Data | None = None) -> np.ndarray:
        """h(q); ``data``, if given, already holds q's joint placements (reused)."""
        ...

    def evaluate(self, q: np.ndarray, data: pin.Data | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
        """h(q) and ∂h/∂v, shape ``(size, nv)``; ``data``, if given, already holds q's joint
        Jacobians (reused)."""
        ...


class LoopSystem:
    """The loop equations with some joint coordinates held: unknowns are the free ones.

    Args:
        mech: The mechanism.
        held_v: Tangent indices kept fixed (a slice of the C-space).
        extra: Further equations to satisfy (holds of a slice).
    """

    cheap_jacobian = True
    normal_equations = True

    def __init__(self, mech: Mechanism, held_v: np.ndarray | None = None,
                 extra: Equations | None = None) -> None:
        self.mech = mech
        self.extra = extra
        free = np.ones(mech.nv, dtype=bool)
        if held_v is not None and len(held_v):
            free[np.asarray(held_v)] = False
        self.free = free
        self.n = int(free.sum())
        self._vs = mech.v_scale

    def evaluate(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        r, H, _ = scaled_single(self.mech, z)
        if self.extra is not None:  # on the Jacobians scaled_single left in the workspace
            rh, Jh = self.extra.evaluate(z, self.mech.workspace())
            r, H = np.concatenate([r, rh]), np.vstack([H, Jh])
        return r, H[:, self.free]

    def residual(self, z: np.ndarray) -> np.ndarray:
        r = scaled_residual(self.mech, z)
        if self.extra is None:
            return r
        return np.concatenate([r, self.extra.residual(z, self.mech.workspace())])

    def retract(self, z: np.ndarray, dz: np.ndarray) -> np.ndarray:
        v = np.zeros(self.mech.nv)
        v[self.free] = dz / self._vs[self.free]
        return self.mech.integrate(z, v)

    def diff(self, z0: np.ndarray, z1: np.ndarray) -> np.ndarray:
        return (self.mech.wrapped_difference(z0, z1) * self._vs)[self.free]

    def q_part(self, dz: np.ndarray) -> np.ndarray:
        return dz

    def config(self, z: np.ndarray) -> np.ndarray:
        return z

    def distances(self, q: np.ndarray, Q: np.ndarray) -> np.ndarray:
        """Nondimensional joint-space distances from q to the rows of Q (vectorised)."""
        return self.mech.distances(q, Q)

    def full_tangent(self, dz: np.ndarray) -> np.ndarray:
        """Embed a free-coordinate tangent into the full (nondimensional) tangent space."""
        v = np.zeros(self.mech.nv)
        v[self.free] = dz
        return v
