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

import copy
import itertools
import math
import os
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
import pinocchio as pin

from . import linalg, lockstep
from .arrays import PAIR_BLOCK
from .constraints import kinematics_batch, kinematics_rows, residual_batch, residual_rows
from .exceptions import ClosedChainError, TooLarge
from .loops.base import FrameBatch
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
    #: The turning rate over the last step [rad per unit length] (0 before the second
    #: sample): the angle between the last two tangents' joint parts over the step's length.
    turning: float = field(default=0.0, repr=False)
    #: The samples' configurations as rows of one growing array (for :func:`_rejoined`,
    #: which compares each new sample with all earlier ones: built once, not every step).
    _configs: np.ndarray | None = field(default=None, repr=False)
    _n_configs: int = field(default=0, repr=False)

    def configs(self, system: BatchSystem, n: int) -> np.ndarray:
        """The first ``n`` samples' configurations, shape ``(n, nq)``."""
        buf, k = self._configs, self._n_configs
        if buf is None or len(buf) < n:
            q0 = system.config_batch(self.points[0][None])[0]
            grown = np.empty((max(64, 2 * n), len(q0)))
            if buf is not None:
                grown[:k] = buf[:k]
            self._configs = buf = grown
        if n > k:
            buf[k:n] = system.config_batch(np.array(self.points[k:n]))
        self._n_configs = max(k, n)
        return buf[:n]


class BatchSystem(Protocol):
    """The batched form of :class:`System`: every method on rows (leading axis K)."""

    n: int
    cheap_jacobian: bool
    normal_equations: bool

    def evaluate_batch(self, Z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Residuals ``(K, m)`` and Jacobians ``(K, m, n)``."""
        ...

    def residual_batch(self, Z: np.ndarray) -> np.ndarray:
        """Residuals ``(K, m)``."""
        ...

    def retract_batch(self, Z: np.ndarray, dZ: np.ndarray) -> np.ndarray:
        """Rows z ⊕ dz."""
        ...

    def diff_batch(self, Z0: np.ndarray, Z1: np.ndarray) -> np.ndarray:
        """Rows dz with z0 ⊕ dz = z1."""
        ...

    def q_part_batch(self, dZ: np.ndarray) -> np.ndarray:
        """Rows of :meth:`System.q_part`."""
        ...

    def config_batch(self, Z: np.ndarray) -> np.ndarray:
        """Rows of :meth:`System.config`."""
        ...


class _Rows:
    """A :class:`System` seen as a :class:`BatchSystem` (row by row)."""

    def __init__(self, system: System) -> None:
        self.system = system
        self.n = system.n
        self.cheap_jacobian = system.cheap_jacobian
        self.normal_equations = system.normal_equations
        self.distances = getattr(system, "distances", None)
        self.distance_bounds = getattr(system, "distance_bounds", None)

    def evaluate_batch(self, Z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        out = [self.system.evaluate(z) for z in Z]
        return np.array([f for f, _ in out]), np.array([j for _, j in out])

    def residual_batch(self, Z: np.ndarray) -> np.ndarray:
        return np.array([self.system.residual(z) for z in Z])

    def retract_batch(self, Z: np.ndarray, dZ: np.ndarray) -> np.ndarray:
        return np.array([self.system.retract(z, d) for z, d in zip(Z, dZ, strict=True)])

    def diff_batch(self, Z0: np.ndarray, Z1: np.ndarray) -> np.ndarray:
        return np.array([self.system.diff(a, b) for a, b in zip(Z0, Z1, strict=True)])

    def q_part_batch(self, dZ: np.ndarray) -> np.ndarray:
        return np.array([self.system.q_part(d) for d in dZ])

    def config_batch(self, Z: np.ndarray) -> np.ndarray:
        return np.array([self.system.config(z) for z in Z])


def as_batch(system: System | BatchSystem) -> BatchSystem:
    """``system`` itself if it has the batched methods, else a row-by-row view of it."""
    if hasattr(system, "evaluate_batch"):
        return system  # type: ignore[return-value]
    return _Rows(system)


def _norms(F: np.ndarray) -> np.ndarray:
    return np.sqrt(np.einsum("ij,ij->i", F, F))


def _solvers(A: np.ndarray, normal: bool) -> np.ndarray:
    """The Gauss–Newton step operators of a stack of A: with ``normal`` (a bordered system --
    the curve's equations and one row across it, full column rank at a regular point of the
    curve -- of a well-conditioned system) :func:`closedchain.linalg.lsq_operator`;
    otherwise the pseudo-inverse (:func:`closedchain.linalg.full_rank_pinv`: QR or LU, the
    SVD where the rank falls short): for a projection onto the solution set (rank-deficient
    by the curve's dimension) its minimum-norm step does not drift along the set, and for
    the extended systems (finite-difference Jacobians, conditioning squared by the normal
    equations) it keeps the feet of perpendiculars to 1e-6."""
    if normal and A.shape[-2] >= A.shape[-1]:
        return linalg.lsq_operator(A)
    return linalg.full_rank_pinv(A)


#: :func:`newton_batch` with ``stall``: a row whose residual norm changes by at most this
#: fraction over :data:`STALL_WINDOW` consecutive iterates, all above :data:`STALL_FLOOR`,
#: is given up -- to round-off a fixed point of the iteration. Measured on the refinements
#: of 18 scans and slices, 12,000 rows (the Delta's default stack's slices at z = -0.5691,
#: -0.3905, -0.3309 m, Solo-12's lowest and middle ones, the 3-RPR at four yaws, the
#: Gough-Stewart, 3-RRR, spherical and planar 6R slices, the five-bars, the parallelogram
#: arm, kite and rhombus; 2026-12-25): the rows that failed after all 40 iterations had
#: mostly levelled off to 1e-14; the flattest four iterates of any row that converged
#: changed by 4.5e-4 (Solo-12's lowest slice, where rows creep along a shallow valley at
#: |F| ≈ 0.027 for up to 15 iterates and then converge), so 1e-3 would give up rows that
#: converge. At 1e-8: none, and 30 % of all the refinements' iterations saved (the Delta's
#: dearest slice: 583 of its 3,040 rows ran all 40 iterations on a plateau).
STALL_RTOL = 1e-8
STALL_WINDOW = 4
STALL_FLOOR = 1e-6


def newton_batch(system: BatchSystem, Z: np.ndarray, *,
                 extra: tuple[np.ndarray, np.ndarray] | None = None, tol: float = 1e-12,
                 max_iter: int = 12, J0: np.ndarray | None = None,
                 reach: float | None = None, stall: bool = False
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Gauss–Newton on F(z) = 0 for each row of ``Z`` at once, optionally with one extra row
    tᵀ(z ⊖ z_ref) = 0 per row (``extra = (T, Z_ref)``).

    Each row starts from the Jacobian at its start (or the given ``J0``, ``(K, m, n)``) and
    keeps it while the residual falls at least fourfold per step (chord method), refreshing
    it where convergence is slower. With ``reach``, a row whose configuration part moves
    farther than that from its start (nondimensional) stops there, not converged: for
    callers that would refuse where it lands anyway. With ``stall``, a row whose residual
    has levelled off far from zero (:data:`STALL_WINDOW` iterates within
    :data:`STALL_RTOL` of each other, above :data:`STALL_FLOOR`) stops there, not
    converged: Gauss–Newton has settled on a local minimum of |F| that is not a zero -- the
    floor of a valley where F is small but nowhere 0 (a near-singular stretch of a cover
    curve, refined onto a singular set it does not reach) -- and its steps -J⁺F vanish
    there, so it would stay until ``max_iter``.

    Inside a lock-step run (:mod:`closedchain.lockstep`) a plain call (no ``extra``, no
    ``J0``) on a system with a merge key runs with the other jobs' calls of that key as one
    batch (:func:`_merged_newton_batch`): each row's iterates are its own either way.

    Returns:
        (Z, residual norms ``(K,)``, converged ``(K,)`` bool)
    """
    if extra is None and J0 is None and len(Z) and lockstep.current() is not None:
        key = _merge_key(system, None)
        if key is not None:
            out: tuple[np.ndarray, np.ndarray, np.ndarray] = lockstep.submit(
                _merged_newton_batch, ("newton_batch", key, tol, max_iter, reach, stall),
                (system, Z, tol, max_iter, reach, stall))
            return out
    Z, nrm, ok, _ = _newton_batch(system, Z, extra=extra, tol=tol, max_iter=max_iter, J0=J0,
                                  reach=reach, stall=stall)
    return Z, nrm, ok


def _merged_newton_batch(calls: list[tuple[Any, ...]]
                         ) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """:func:`newton_batch` of several calls of one merge key as one: their rows tagged
    (:class:`TaggedSystem`); each call's rows back, untagged."""
    _, _, tol, max_iter, reach, stall = calls[0]
    Zs = [np.asarray(c[1], dtype=float) for c in calls]
    Z, nrm, ok, _ = _newton_batch(TaggedSystem([c[0] for c in calls]), TaggedSystem.tagged(Zs),
                                  tol=tol, max_iter=max_iter, reach=reach, stall=stall)
    b = np.cumsum([0, *(len(z) for z in Zs)])
    return [(Z[i:j, :-1], nrm[i:j], ok[i:j]) for i, j in itertools.pairwise(b.tolist())]


def _newton_batch(system: BatchSystem, Z: np.ndarray, *,
                  extra: tuple[np.ndarray, np.ndarray] | None = None, tol: float = 1e-12,
                  max_iter: int = 12, J0: np.ndarray | None = None,
                  reach: float | None = None, stall: bool = False
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
    """:func:`newton_batch`, and each row's last Jacobian of F (evaluated at the start or at
    a later iterate; ``None`` if it was ``J0`` throughout)."""
    Z = np.array(Z, dtype=float)
    Zstart = Z.copy() if reach is not None else None
    K = len(Z)
    bordered = extra is not None
    normal = bordered and system.normal_equations

    # z ⊖ z_ref of each row: with an additive system (diff undoes retract exactly) the sum
    # of the steps so far, else diff_batch at every iterate
    additive = bordered and getattr(system, "additive", False)
    S = system.diff_batch(extra[1], Z) if additive and extra is not None else None

    def border(F: np.ndarray, Zs: np.ndarray, idx: np.ndarray,
               Ss: np.ndarray | None = None) -> np.ndarray:
        assert extra is not None
        d = Ss if Ss is not None else system.diff_batch(extra[1][idx], Zs)
        b = np.einsum("ij,ij->i", extra[0][idx], d)
        return np.concatenate([F, b[:, None]], axis=1)

    last: list[np.ndarray | None] = [None]

    def full(Zs: np.ndarray, idx: np.ndarray, Ss: np.ndarray | None = None
             ) -> tuple[np.ndarray, np.ndarray]:
        F, J = system.evaluate_batch(Zs)
        buf = last[0]
        if buf is None:
            buf = last[0] = np.empty((K, *J.shape[1:]))
        buf[idx] = J
        if extra is not None:
            F = border(F, Zs, idx, Ss)
            J = np.concatenate([J, extra[0][idx][:, None, :]], axis=1)
        return F, J

    def res(Zs: np.ndarray, idx: np.ndarray, Ss: np.ndarray | None = None) -> np.ndarray:
        F = system.residual_batch(Zs)
        return border(F, Zs, idx, Ss) if extra is not None else F

    rows = np.arange(K)
    if J0 is not None:
        A = J0 if extra is None else np.concatenate([J0, extra[0][:, None, :]], axis=1)
        op = _solvers(A, normal)
        F = res(Z, rows, S)
    else:
        F, A = full(Z, rows, S)
        op = _solvers(A, normal)
    nrm = _norms(F)
    failed = np.zeros(K, dtype=bool)
    # with stall: each row's last STALL_WINDOW residual norms, a ring (inf: not yet seen)
    recent = np.full((K, STALL_WINDOW), np.inf) if stall else None
    if recent is not None:
        recent[:, 0] = nrm
    for it in range(max_iter):
        act = np.flatnonzero((nrm > tol) & ~failed)
        if not len(act):
            break
        dz = -np.einsum("kij,kj->ki", op[act], F[act])
        bad = ~np.isfinite(np.einsum("ij,ij->i", dz, dz))
        if bad.any():
            failed[act[bad]] = True
            act, dz = act[~bad], dz[~bad]
            if not len(act):
                break
        Zn = system.retract_batch(Z[act], dz)
        Sn = None if S is None else S[act] + dz
        Fn = res(Zn, act, Sn)
        nn = _norms(Fn)
        slow = (nn > 0.25 * nrm[act]) & (nn > tol)
        if slow.any():  # slow: refresh the Jacobian
            s_idx = act[slow]
            F2, A2 = full(Zn[slow], s_idx, None if Sn is None else Sn[slow])
            op[s_idx] = _solvers(A2, normal)
            Fn[slow], nn[slow] = F2, _norms(F2)
        Z[act], F[act], nrm[act] = Zn, Fn, nn
        if S is not None and Sn is not None:
            S[act] = Sn
        if Zstart is not None:  # gone past where the caller accepts a result
            assert reach is not None
            far = _norms(system.q_part_batch(system.diff_batch(Zstart[act], Zn))) > reach
            failed[act[far & (nn > tol)]] = True
        if recent is not None:  # levelled off above the floor: a minimum of |F|, not a zero
            recent[act, (it + 1) % STALL_WINDOW] = nn
            lo, hi = recent[act].min(axis=1), recent[act].max(axis=1)
            failed[act[(lo > STALL_FLOOR) & (hi - lo <= STALL_RTOL * lo)]] = True
    return Z, nrm, (nrm <= tol) & ~failed, last[0]


def newton(system: System | BatchSystem, z: np.ndarray, *,
           extra: tuple[np.ndarray, np.ndarray] | None = None, tol: float = 1e-12,
           max_iter: int = 12, J0: np.ndarray | None = None
           ) -> tuple[np.ndarray, float, bool]:
    """:func:`newton_batch` for one start ``z``.

    Returns:
        (z, residual norm, converged)
    """
    bs = as_batch(system)
    Z, nrm, ok = newton_batch(bs, z[None], extra=None if extra is None
                              else (extra[0][None], extra[1][None]),
                              tol=tol, max_iter=max_iter, J0=None if J0 is None else J0[None])
    return Z[0], float(nrm[0]), bool(ok[0])


def tangent_batch(system: BatchSystem, Z: np.ndarray, T_prev: np.ndarray | None = None,
                  J: np.ndarray | None = None) -> np.ndarray:
    """Unit tangents ``(K, n)`` of the solution curves at the rows of ``Z`` (oriented along
    the rows of ``T_prev`` when given)."""
    if J is None:
        J = system.evaluate_batch(Z)[1]
    if T_prev is None:
        T = np.linalg.svd(J, full_matrices=True)[2][:, -1]
    else:
        # least squares of [J; t_prevᵀ] t = [0; 1]: the last column of the step operator
        A = np.concatenate([J, T_prev[:, None, :]], axis=1)
        T = _solvers(A, system.normal_equations)[:, :, -1]
    return T / _norms(T)[:, None]


def tangent(system: System | BatchSystem, z: np.ndarray, t_prev: np.ndarray | None = None,
            J: np.ndarray | None = None) -> np.ndarray:
    """Unit tangent of the solution curve at z (oriented along ``t_prev`` when given)."""
    return tangent_batch(as_batch(system), z[None], None if t_prev is None else t_prev[None],
                         None if J is None else J[None])[0]


def trace(system: System | BatchSystem, z0: np.ndarray, t0: np.ndarray, *, h: float,
          max_points: int = 20000, in_limits: Callable[[np.ndarray], bool] | None = None,
          tol: float = 1e-12) -> Curve:
    """Trace the solution curve through z0 along t0 (:func:`trace_many` for one curve).

    Args:
        system: The equations.
        z0: A solution.
        t0: Initial direction (tangent coordinates).
        h: Step length (nondimensional joint space).
        max_points: Sample limit.
        in_limits: Optional predicate on configurations; the curve ends where it fails.
        tol: Corrector tolerance on the residual norm.
    """
    return trace_many(system, z0[None], t0[None], h=h, max_points=max_points,
                      in_limits=on_rows(in_limits), tol=tol)[0]


class RowLimits:
    """A predicate on rows of configurations ``(k, nq) -> (k,)`` bool, and, if known, where
    a straight move between two rows first leaves it (``fraction``, see
    :meth:`closedchain.mechanism.Mechanism.limit_fraction`; ``None`` otherwise)."""

    def __init__(self, rows: Callable[[np.ndarray], np.ndarray],
                 fraction: Callable[[np.ndarray, np.ndarray], np.ndarray | None] | None = None,
                 key: Hashable | None = None) -> None:
        self.rows = rows
        self.fraction = fraction
        #: Equal for predicates that agree on every row (lock-step calls with equal keys
        #: merge, :mod:`closedchain.lockstep`); ``None``: unknown.
        self.key = key

    def __call__(self, Q: np.ndarray) -> np.ndarray:
        return self.rows(Q)


def on_rows(predicate: Callable[[np.ndarray], bool] | None) -> RowLimits | None:
    """A predicate on one configuration as one on rows ``(k, nq) -> (k,)`` bool: its own
    ``batch`` method where it has one (:class:`closedchain.scan.cover.JointLimits`, whose
    ``fraction`` comes along), else called row by row."""
    if predicate is None:
        return None
    batch = getattr(predicate, "batch", None)
    if batch is not None:
        return RowLimits(batch, getattr(predicate, "fraction", None),
                         getattr(predicate, "key", None))
    return RowLimits(lambda Q: np.array([predicate(q) for q in Q], dtype=bool))


#: See :func:`trace_many`'s ``hook``.
Hook = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, list[Curve]],
                list[tuple[np.ndarray, str]]]


#: Resident memory [GiB] of the process past which :func:`trace_many` stops with
#: :class:`~closedchain.exceptions.TooLarge` (environment variable ``CLOSEDCHAIN_TRACE_GB``)
#: instead of driving the machine into swap: the Delta's default stack of five slices at
#: resolution 24, before its ball joint's lock was moved out of the workspace, passed 3.6
#: GB within five minutes and kept growing; now it peaks at 1.6 GB, the 3-RPR's 21-slice
#: stack at 0.4 GB.
TRACE_GB = 3.0


def trace_budget() -> float:
    """The budget [GiB] of :data:`TRACE_GB`, or the environment's ``CLOSEDCHAIN_TRACE_GB``."""
    text = os.environ.get("CLOSEDCHAIN_TRACE_GB")
    if text is None:
        return TRACE_GB
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not value > 0 or not math.isfinite(value):
        raise ClosedChainError(f"environment variable CLOSEDCHAIN_TRACE_GB={text!r}: not a "
                               "positive number of GiB")
    return value


def check_budget(samples: int, extra_bytes: float = 0.0) -> None:
    """Raise :class:`~closedchain.exceptions.TooLarge` when this process's resident memory,
    plus ``extra_bytes`` about to be allocated, passes :func:`trace_budget` (``samples``:
    what the scan has traced, for the message)."""
    rss = resident_gib()
    if rss is None:
        return
    need = rss + extra_bytes / 2**30
    budget = trace_budget()
    if need > budget:
        raise TooLarge(samples, need, budget)


def rows_bytes(mech: Mechanism, n: int) -> float:
    """Estimated bytes of the per-configuration matrices a batch of ``n`` rows allocates
    (H, its SVD factors and the tangent frames: a few nv² numbers a row), for
    :func:`check_budget` before a cover round's frames or a detection."""
    return 8.0 * n * (3 * mech.nr * mech.nv + 3 * mech.nv ** 2)


def resident_gib() -> float | None:
    """This process's resident memory [GiB] (Linux's ``/proc/self/statm``; ``None``
    where it cannot be read)."""
    try:
        with open("/proc/self/statm", "rb") as f:
            pages = int(f.read().split()[1])
    except (OSError, ValueError, IndexError):
        return None
    return pages * os.sysconf("SC_PAGE_SIZE") / 2**30


#: Samples a page of :class:`_History` holds.
_PAGE = 32


class _History:
    """Every curve's samples, for :func:`_rejoined` (vectorised over curves): the
    configurations' joint values and the tangents' joint parts, in pages of :data:`_PAGE`
    samples a curve.

    Memory follows the samples traced: a curve takes a page when it fills its last, from a
    pool that doubles when full (one dense row per curve, as long as the longest curve,
    would take gigabytes for the Delta's 11,000 short curves beside a few 20,000-sample ones).
    """

    def __init__(self, K: int, coords: int, nt: int) -> None:
        self.C = np.zeros((K, _PAGE, coords))  # the pool of pages; page k first of curve k
        self.T = np.zeros((K, _PAGE, nt))
        self.pages = np.arange(K)[:, None]  # (K, columns): curve k's j-th page, -1 none yet
        self.used = K  # pages of the pool taken
        self.n = np.zeros(K, dtype=int)

    def append(self, idx: np.ndarray, C: np.ndarray, T: np.ndarray) -> None:
        col, row = np.divmod(self.n[idx], _PAGE)
        fresh = np.flatnonzero((row == 0) & (col > 0))
        if len(fresh):
            need = self.used + len(fresh)
            if need > len(self.C):
                cap = max(need, 2 * len(self.C))
                for name in ("C", "T"):
                    old = getattr(self, name)
                    new = np.zeros((cap, *old.shape[1:]))
                    new[:self.used] = old[:self.used]
                    setattr(self, name, new)
            top = int(col[fresh].max()) + 1
            if top > self.pages.shape[1]:
                wider = np.full((len(self.pages), max(top, 2 * self.pages.shape[1])), -1)
                wider[:, :self.pages.shape[1]] = self.pages
                self.pages = wider
            self.pages[idx[fresh], col[fresh]] = np.arange(self.used, need)
            self.used = need
        page = self.pages[idx, col]
        self.C[page, row], self.T[page, row] = C, T
        self.n[idx] += 1

    def configs(self, idx: np.ndarray, m: int) -> np.ndarray:
        """The first ``m`` samples' joint values of curves ``idx``, ``(len(idx), m, coords)``
        (rows past a curve's own samples hold any values)."""
        pages = self.pages[idx, :-(-m // _PAGE)]
        return self.C[pages].reshape(len(idx), -1, self.C.shape[2])[:, :m]

    def tangent(self, idx: np.ndarray, j: np.ndarray) -> np.ndarray:
        """The tangents' joint parts of curves ``idx`` at their samples ``j``."""
        col, row = np.divmod(j, _PAGE)
        return self.T[self.pages[idx, col], row]


def trace_many(system: System | BatchSystem, Z0: np.ndarray, T0: np.ndarray, *, h: float,
               max_points: int = 20000,
               in_limits: Callable[[np.ndarray], np.ndarray] | None = None,
               tol: float = 1e-12, hook: Hook | None = None,
               sample_tangents: bool = True) -> list[Curve]:
    """Trace the solution curves through the rows of ``Z0`` along ``T0``, all in lock-step.

    Per step and curve: a predictor along the tangent, bent by the tangent's turn over the
    last step (second order: O(h³) off the curve instead of O(h²), about one corrector
    evaluation a step less; a turn above 0.2 -- a bifurcation passed -- is not used), a
    corrector (:func:`newton_batch`, bordered by the tangent: pseudo-arclength), the next
    tangent from the bordered system; the curves still running advance together, so each
    Pinocchio pass and each stacked solve serves them all. A curve's step halves where its
    corrector fails, jumps (a step landing farther than 2.5 steps away: another branch),
    or leaves the limits -- there, when ``in_limits`` says where a straight move leaves
    them (:class:`RowLimits` ``fraction``), it becomes the step that reaches them instead
    -- and doubles back to ``h`` after each accepted step; it ends ``"failed"`` or
    ``"limit"`` when the step would drop below h/64 (see :class:`Curve` for every end).

    Args:
        system: The equations (rows; a :class:`System` is evaluated row by row).
        Z0: Solutions, shape ``(K, nz)``.
        T0: Initial directions, shape ``(K, n)``.
        h: Step length (nondimensional joint space).
        max_points: Sample limit per curve.
        in_limits: Optional predicate on rows of configurations ``(k, nq) -> (k,)`` bool
            (a :class:`RowLimits` may also say where a move leaves it); a curve ends where
            it fails.
        tol: Corrector tolerance on the residual norm.
        hook: Called after every lock-step with the curves just advanced (indices), every
            curve's current sample and tangent ``(K, nz)``, ``(K, n)``, the lengths
            travelled ``(K,)``, which curves are still running ``(K,)`` and the curves; it
            returns ``(indices, end)`` pairs of running curves to end (e.g. two tracers of
            one curve that met).
        sample_tangents: Each sample's tangent from the Jacobian at the sample itself
            (``False``: from the corrector's last one, a point within the predictor's
            error of it -- enough to steer by, one evaluation a step less, for callers
            that take the tangents they keep from elsewhere; systems whose Jacobian is
            cheap only).
    """
    bs = as_batch(system)
    fraction = getattr(in_limits, "fraction", None)
    Z0 = np.array(Z0, dtype=float)
    K = len(Z0)
    curves = [Curve() for _ in range(K)]
    if not K:
        return curves
    J = bs.evaluate_batch(Z0)[1]
    Z = Z0.copy()
    T = tangent_batch(bs, Z0, np.asarray(T0, dtype=float), J)
    T0 = T.copy()
    Tq0 = bs.q_part_batch(T0)
    metric = getattr(bs, "metric", None)
    coords = None if metric is None else metric[0]
    hist = None
    if coords is not None:
        hist = _History(K, coords(bs.config_batch(Z0[:1])).shape[1], Tq0.shape[1])
        hist.append(np.arange(K), coords(bs.config_batch(Z0)), Tq0)
    for i, c in enumerate(curves):
        c.points.append(Z0[i].copy())
        c.tangents.append(T[i].copy())  # T is updated in place
    step = np.full(K, float(h))
    counts = np.ones(K, dtype=int)  # samples a curve has
    bend = np.zeros_like(T)  # dt/ds: the last step's change of tangent per unit length
    travelled = np.zeros(K)
    active = np.ones(K, dtype=bool)
    if max_points <= 1:
        for c in curves:
            c.end = "length"
        return curves
    trace_budget()  # a malformed budget is refused before any work

    def end(idx: np.ndarray, why: str) -> None:
        for i in idx.tolist():
            curves[i].end = why
            curves[i].closed = why == "closed"
        active[idx] = False

    while active.any():
        A = np.flatnonzero(active)
        tq = _norms(bs.q_part_batch(T[A]))
        still = tq < 1e-9
        if still.any():
            end(A[still], "stationary")
            A, tq = A[~still], tq[~still]
            if not len(A):
                break
        # second-order predictor: along the tangent, bent by the tangent's last turn per
        # unit length (the corrector's hyperplane is the same: the bend is across t)
        sig = step[A] / tq
        Zp = bs.retract_batch(Z[A], sig[:, None] * T[A] + (0.5 * sig**2)[:, None] * bend[A])
        Zn, _, ok, Jc = _newton_batch(bs, Zp, extra=(T[A], Zp), tol=tol,
                                      J0=None if bs.cheap_jacobian else J[A])
        d = _norms(bs.q_part_batch(bs.diff_batch(Z[A], Zn)))
        ok &= d < 2.5 * step[A]  # no jump to another branch
        inside = np.ones(len(A), dtype=bool)
        if ok.any() and in_limits is not None:
            inside[ok] = in_limits(bs.config_batch(Zn[ok]))
        for bad, why in ((~ok, "failed"), (ok & ~inside, "limit")):
            if bad.any():  # halve the step and retry; at h/64 the curve ends here
                idx = A[bad]
                small = step[idx] <= h / 64
                f = None if why == "failed" or fraction is None else \
                    fraction(bs.config_batch(Z[idx]), bs.config_batch(Zn[bad]))
                if f is not None:
                    # a limit: the step that reaches it (joint values nearly straight over
                    # a step), just short of it -- not bisection, a lock-step each
                    new = step[idx] * 0.98 * f
                    small = new < h / 64
                    step[idx[~small]] = new[~small]
                else:
                    step[idx[~small]] /= 2
                end(idx[small], why)
        acc = ok & inside
        if not acc.any():
            continue
        if not sample_tangents and bs.cheap_jacobian and Jc is not None:
            # the next tangent from the corrector's last Jacobian (a point within the
            # predictor's error of the sample): it steers the tracer only -- the cover's
            # frames come from H at the samples themselves
            Jn = Jc[acc]
        else:
            Jn = bs.evaluate_batch(Zn[acc])[1]
        A, Zn, d = A[acc], Zn[acc], d[acc]
        Tn = tangent_batch(bs, Zn, T[A], Jn)
        travelled[A] += d
        rate = _turning(bs.q_part_batch(T[A]), bs.q_part_batch(Tn), d)
        turn = Tn - T[A]
        # a sharp turn (a bifurcation passed, a tangent flipped) predicts nothing
        turn[_norms(turn) > 0.2] = 0.0
        bend[A] = turn / sig[acc][:, None]
        Z[A], T[A] = Zn, Tn
        if not bs.cheap_jacobian:
            J[A] = Jn
        stop = np.zeros(len(A), dtype=bool)
        far = travelled[A] > 3 * h
        if far.any():
            # closed: back near the start, moving the same way
            fi = np.flatnonzero(far)
            Tq = bs.q_part_batch(Tn[fi])
            back = _norms(bs.q_part_batch(bs.diff_batch(Z0[A[fi]], Zn[fi])))
            closed = (back < 0.75 * h) & (np.einsum("ij,ij->i", Tq, Tq0[A[fi]]) > 0)
            if closed.any():  # not a parallel lap of a curve that winds on
                ci = np.flatnonzero(closed)
                closed[ci] = _chord_cosines(bs, Z0[A[fi[ci]]], T0[A[fi[ci]]], Zn[fi[ci]],
                                            Tn[fi[ci]])[3] < _OFFSET * h
            if closed.any():
                end(A[fi[closed]], "closed")
                stop[fi[closed]] = True
            rest = fi[~closed]
            if len(rest):
                j = _rejoined(bs, hist, curves, A[rest], Zn[rest], Tq[~closed], h)
                for r, jj in zip(rest.tolist(), j.tolist(), strict=True):
                    if jj >= 0:  # on a cycle already traced: from sample jj on it repeats
                        end(A[r:r + 1], "closed" if jj <= 2 else "joined")
                        stop[r] = True
        go = ~stop
        A, Zn, Tn = A[go], Zn[go], Tn[go]
        for i, z, t, w in zip(A.tolist(), Zn, Tn, rate[go].tolist(), strict=True):
            c = curves[i]
            c.points.append(z)
            c.tangents.append(t)
            c.turning = w
        if hist is not None and len(A):
            assert coords is not None
            hist.append(A, coords(bs.config_batch(Zn)), bs.q_part_batch(Tn))
        step[A] = np.minimum(h, 2 * step[A])
        counts[A] += 1
        check_budget(int(counts.sum()))
        full = counts[A] >= max_points
        if full.any():
            end(A[full], "length")
        if hook is not None:
            for idx, why in hook(A, Z, T, travelled, active, curves):
                idx = np.asarray(idx, dtype=int)
                end(idx[active[idx]], why)
    return curves


@dataclass
class Linked:
    """One curve stitched by :func:`trace_linked` from the pieces its seeds traced.

    Attributes:
        curve: The samples in order (``end`` ``"closed"`` or ``"<backward>/<forward>"``, the
            ends of the first and last pieces; see :class:`Curve`).
        seeds: The seeds on it (indices into ``Z0``), in curve order.
    """

    curve: Curve
    seeds: list[int]


def _pair_distances(bs: BatchSystem, Za: np.ndarray, Zb: np.ndarray,
                    Ca: np.ndarray | None = None, Cb: np.ndarray | None = None) -> np.ndarray:
    """Nondimensional joint-space distances between the rows of ``Za`` and ``Zb`` (pairwise),
    from the system's joint-value metric and the rows' values ``Ca``, ``Cb`` when it has
    one."""
    if not len(Za):
        return np.zeros(0)
    metric = getattr(bs, "metric", None)
    if metric is not None and Ca is not None and Cb is not None:
        return np.asarray(metric[1](Ca, Cb))
    return _norms(bs.q_part_batch(bs.diff_batch(Za, Zb)))


def joint_bound(mech: Mechanism) -> tuple[Callable[[np.ndarray], np.ndarray],
                                        Callable[[np.ndarray, np.ndarray, int], np.ndarray]
                                        ] | None:
    """Joint values of configurations and one joint's share of the distance between two
    (:meth:`Mechanism.coordinates`, :meth:`Mechanism.coordinate_gap`): a lower bound of a
    system's pair distances where its configuration part moves as the mechanism's (scaled
    joint differences), for mechanisms whose joints all have one degree of freedom."""
    return (mech.coordinates, mech.coordinate_gap) if mech.scalar_joints else None


def _bound_values(bs: BatchSystem, C: np.ndarray | None, configs: np.ndarray
                  ) -> np.ndarray | None:
    """The joint values ``bs.bound`` reads at ``configs`` (``None`` without a bound): the
    metric's own values ``C`` where the bound reads the same coordinates (the loop
    systems'), not computed again."""
    bound = getattr(bs, "bound", None)
    if bound is None:
        return None
    metric = getattr(bs, "metric", None)
    if C is not None and metric is not None and metric[0] == bound[0]:
        return C
    return np.asarray(bound[0](configs))


def _maybe_within(gap: Callable[[np.ndarray, np.ndarray, int], np.ndarray], Ca: np.ndarray,
                  ia: np.ndarray, Cb: np.ndarray, ib: np.ndarray, r: float) -> np.ndarray:
    """Which pairs (``Ca[ia[k]]``, ``Cb[ib[k]]``) of joint-value rows may lie within ``r``:
    those no single joint's share of the metric (``gap``, a lower bound of the distance)
    puts at ``r`` or beyond, joint by joint on the pairs left (a superset of the pairs
    within ``r``, kept with a margin of 1e-9 r for the distance's own rounding)."""
    keep = np.arange(len(ia))
    for col in range(Ca.shape[1]):
        if len(keep) < 32:
            break
        g = gap(Ca[:, col].take(ia[keep]), Cb[:, col].take(ib[keep]), col)
        keep = keep[g < r * (1 + 1e-9)]
    out = np.zeros(len(ia), dtype=bool)
    out[keep] = True
    return out


def _chord_cosines(bs: BatchSystem, Za: np.ndarray, Ta: np.ndarray, Zb: np.ndarray,
                   Tb: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """For pairs of points with tangents on curves: the chord's length from a to b (joint
    part, nondimensional), its cosines with each tangent, and its offset: the length of
    its part normal to the two tangents' mean.

    Two points of one smooth curve lie along their chord (each tangent within half the
    turn between them of it) even where the tangents differ by tens of degrees, as on a
    tightly curved singular curve; a crossing branch's point does not. The chord of two
    points of one circle is parallel to the mean of their tangents (offset 0, however
    tight the circle; a smooth curve's offset is third order in the chord), while two
    parallel curves δ apart give offset δ: :func:`_along` tells them apart by it. The
    offset is 0 where the tangents are more than 25° off one line.
    """
    if not len(Za):
        return np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0)
    dq = bs.q_part_batch(bs.diff_batch(Za, Zb))
    dn = np.maximum(_norms(dq), 1e-300)
    ta, tb = bs.q_part_batch(Ta), bs.q_part_batch(Tb)
    na, nb = np.maximum(_norms(ta), 1e-300), np.maximum(_norms(tb), 1e-300)
    ca = np.einsum("ij,ij->i", dq, ta) / (dn * na)
    cb = np.einsum("ij,ij->i", dq, tb) / (dn * nb)
    ua, ub = ta / na[:, None], tb / nb[:, None]
    cab = np.einsum("ij,ij->i", ua, ub)
    m = ua + np.where(cab < 0, -1.0, 1.0)[:, None] * ub
    m /= np.maximum(_norms(m), 1e-300)[:, None]
    off = _norms(dq - np.einsum("ij,ij->i", dq, m)[:, None] * m)
    # measured between tangents within 25° of one line only: where the curve turns further
    # in a step (the Delta's singular curves turn by up to a radian) a step resolves no
    # parallel curve, and the offset of one curve's points is no longer small
    return dn, ca, cb, np.where(np.abs(cab) >= math.cos(_LINE), off, 0.0)


#: Two tangents within this angle [rad] lie on one line (25°).
_LINE = math.acos(0.9)


#: Two points of curves whose chord's offset (:func:`_chord_cosines`) exceeds this [steps]
#: are on different curves. On one smooth curve the offset is third order in the chord
#: (zero on a circle); the tracer's own corrector cannot keep curves much closer apart.
_OFFSET = 0.15


#: A tracer's last step turned sharply above this [rad a step] (:func:`_along`).
_SHARP = 0.5


def _along(dn: np.ndarray, ca: np.ndarray, cb: np.ndarray, ct: np.ndarray, h: float,
           bend: np.ndarray, off: np.ndarray) -> np.ndarray:
    """Pairs on one curve.

    Tangents within 25° of one line, and both within 25° of the chord's line (unless closer
    than h/4: a chord too short to say). Or, where the curve bends
    (``bend``: the larger turning rate [rad per unit length] of the two tracers' last
    steps), tangents further apart as long as the chord explains them: on an arc the
    tangents turn by the bend times the distance, at a crossing of two curves they differ
    by the crossing angle over any distance. Not where the chord's offset ``off``
    (:func:`_chord_cosines`) is 0.15 h or more: a parallel curve -- unless a tracer turned
    by more than half a radian in its last step (:data:`_SHARP`).
    """
    def angle(c: np.ndarray) -> np.ndarray:  # between lines [rad]
        return np.arccos(np.clip(np.abs(c), 0.0, 1.0))

    wide = bend * dn  # an arc's turn over the chord
    turn_ok = angle(ct) <= np.maximum(_LINE, 1.5 * wide + 0.05)
    # on an arc, each tangent is half the turn off the chord
    chord_ok = np.maximum(angle(ca), angle(cb)) <= np.maximum(_LINE, 0.75 * wide + 0.05)
    ok = turn_ok & (chord_ok | (dn < 0.25 * h))
    # where a head turned sharply in its last step (a bifurcation passed, a tangent
    # flipped: bends of radians a step on the Delta's singular curves) its tangent says too
    # little of the curve's course to tell a parallel curve by a fraction of a step
    sharp = bend * h > _SHARP
    return ok & ((off < _OFFSET * h) | sharp)


def _turning(T0: np.ndarray, T1: np.ndarray, step: np.ndarray) -> np.ndarray:
    """The turning rate [rad per unit length] of steps of length ``step`` ``(K,)`` from
    tangents ``T0`` to ``T1`` (joint parts, rows): the angle between them over the step."""
    c = np.einsum("ij,ij->i", T0, T1) / np.maximum(_norms(T0) * _norms(T1), 1e-300)
    return np.arccos(np.clip(c, -1.0, 1.0)) / np.maximum(step, 1e-300)


def _bends(curves: list[Curve], idx: np.ndarray) -> np.ndarray:
    """Each tracer's turning rate over its last step [rad per unit length] (0 before its
    second sample), as :func:`trace_many` keeps it."""
    return np.array([curves[k].turning for k in idx.tolist()], dtype=float)


def _group_pairs(rows: np.ndarray, groups_rows: np.ndarray, cols: np.ndarray,
                 groups_cols: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every pair (row, col) of ``rows`` and ``cols`` in the same group, as two index arrays
    (vectorised: no Python loop over rows)."""
    order = np.argsort(groups_cols, kind="stable")
    gs = groups_cols[order]
    lo = np.searchsorted(gs, groups_rows, side="left")
    cnt = np.searchsorted(gs, groups_rows, side="right") - lo
    total = int(cnt.sum())
    if not total:
        return np.zeros(0, dtype=int), np.zeros(0, dtype=int)
    r = np.repeat(np.arange(len(rows)), cnt)
    offset = np.arange(total) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    return rows[r], cols[order[np.repeat(lo, cnt) + offset]]


def trace_linked(system: System | BatchSystem, Z0: np.ndarray,
                 groups: np.ndarray | None = None, *, h: float, max_points: int = 20000,
                 in_limits: Callable[[np.ndarray], np.ndarray] | None = None,
                 tol: float = 1e-12, sample_tangents: bool = True) -> list[Linked]:
    """Trace the curves through the seeds ``Z0`` (rows), each seed both ways and all in
    lock-step, and stitch the pieces into whole curves.

    Seeds of one group (one slice) on the same curve share it out: each tracer (*head*)
    stops where it meets a head of its group coming the other way on the same curve
    (within 1.25 h, or crossed in the last step), or arrives within 0.6 h of a seed whose
    own head that way has stopped; the heads' overlap is trimmed and the pieces are
    joined, seed to seed, into one ordered curve. A curve with k seeds is thus traced in
    about 1/k of the lock-steps one seed would take. Two heads are on the same curve when
    their tangents lie along the chord between them, within 25° -- or, where the heads'
    own paths bend, within the turn that bend explains over the chord (:func:`_along`), so
    a sharply turning curve links and a crossing one does not -- and when the chord's part
    normal to the tangents' mean is under 0.15 h (:data:`_OFFSET`; measured where the
    tangents are within 25° of one line): a parallel curve further off is another one (two
    circles 0.2 h apart were one curve of half of each, and are two now). The
    same offset keeps a curve that comes back near its start on a parallel strand (one
    that winds on) from being called closed there. The two heads of one seed
    meet only after more than 4 h together (having gone round a closed curve); so do heads
    of two seeds less than 2.5 h apart that start off away from each other.

    Seeds of a group within 1.5 h of an earlier one are passed over (denser seeds would
    leave a head more than one neighbour to meet in a step); one that no traced sample then
    comes within 0.75 h of, on the same curve (offset under 0.15 h), is traced in a further
    round. Curves closer than about 0.15 h are below what a step of h resolves (the
    corrector may land on either). A seed at a singular point of the
    curves (a bifurcation: no tangent of its own) is left to the seeds around it first.

    Args:
        system: The equations.
        Z0: Solutions, shape ``(S, nz)``.
        groups: Each seed's group ``(S,)`` int (heads of different groups never meet);
            default: all one group.
        h: Step length (nondimensional joint space).
        max_points: Sample limit per head.
        in_limits: Optional predicate on rows of configurations.
        tol: Corrector tolerance.
        sample_tangents: See :func:`trace_many`.

    Returns:
        The stitched curves, in the order of their first seed.
    """
    here = lockstep.current()
    key = None if here is None or not len(Z0) else _merge_key(system, in_limits)
    if key is not None:  # inside a lock-step run: traced with the other jobs' curves
        return lockstep.submit(_merged_trace_linked,
                               ("trace_linked", key, h, max_points, tol, sample_tangents),
                               (system, Z0, groups, in_limits, h, max_points, tol,
                                sample_tangents))
    bs = as_batch(system)
    Z0 = np.array(Z0, dtype=float)
    if not len(Z0):
        return []
    G = np.zeros(len(Z0), dtype=int) if groups is None else np.asarray(groups, dtype=int)
    metric = getattr(bs, "metric", None)
    coords = None if metric is None else metric[0]
    out: list[Linked] = []
    _, sv, vt = np.linalg.svd(bs.evaluate_batch(Z0)[1], full_matrices=True)
    T0 = vt[:, -1]
    # a seed at a singular point of the curves (a bifurcation) has no tangent of its own:
    # it is left to the seeds around it, and traced only if none of them reaches it
    k = min(bs.n - 1, sv.shape[1])
    singular = sv[:, k - 1] < 1e-6 * sv[:, 0] if k > 0 else np.zeros(len(Z0), dtype=bool)
    todo = np.arange(len(Z0))
    for rnd in range(_ROUNDS):
        rep = _duplicates(bs, Z0[todo], G[todo], 1.5 * h)
        if rnd == 0:
            rep[singular[todo]] = -1
        kept = todo[rep == np.arange(len(todo))]
        new = _trace_linked(bs, Z0[kept], T0[kept], G[kept], h, max_points, in_limits, tol,
                            sample_tangents)
        for lk in new:
            lk.seeds = [int(kept[i]) for i in lk.seeds]
        out += new
        # a seed passed over for a neighbour may lie on another curve (a crossing one):
        # those no traced sample of their group comes near are traced in another round
        skipped = todo[rep != np.arange(len(todo))]
        if not len(skipped):
            break
        P = [np.array(lk.curve.points) for lk in out]
        PG = np.concatenate([np.full(len(p), G[lk.seeds[0]]) for p, lk in
                             zip(P, out, strict=True)])
        PI = np.concatenate([np.full(len(p), c) for c, p in enumerate(P)])
        Pz = np.concatenate(P)
        si, pj = _group_pairs(skipped, G[skipped], np.arange(len(Pz)), PG)
        d = _pair_distances(bs, Z0[si], Pz[pj],
                            None if coords is None else coords(bs.config_batch(Z0[si])),
                            None if coords is None else coords(bs.config_batch(Pz[pj])))
        near = d < 0.75 * h
        if near.any():  # and on the same curve: a parallel one 0.15 h off is another
            Tz = np.concatenate([np.array(lk.curve.tangents) for lk in out])
            off = _chord_cosines(bs, Z0[si[near]], T0[si[near]], Pz[pj[near]],
                                 Tz[pj[near]])[3]
            near[near] = (off < _OFFSET * h) | singular[si[near]]
        on = dict(zip(si[near].tolist(), PI[pj[near]].tolist(), strict=True))
        for k in skipped.tolist():
            if k in on:
                out[on[k]].seeds.append(k)
        todo = np.array([k for k in skipped.tolist() if k not in on], dtype=int)
        if not len(todo):
            break
    return out


def _merge_key(system: System | BatchSystem, in_limits: object) -> Hashable | None:
    """What a lock-step kernel call on ``system`` merges by (``None``: it cannot)."""
    key = getattr(system, "merge_key", None)
    skey = key() if key is not None else None
    lkey = None if in_limits is None else getattr(in_limits, "key", None)
    if skey is None or (in_limits is not None and lkey is None):
        return None
    return (skey, lkey)


def _merged_trace_linked(calls: list[tuple[Any, ...]]) -> list[list[Linked]]:
    """:func:`trace_linked` of several calls of one merge key, as one: their seeds tagged
    (:class:`TaggedSystem`) and their groups kept apart; each call's curves back, untagged,
    in the order it would have had alone."""
    systems = [c[0] for c in calls]
    _, _, _, in_limits, h, max_points, tol, sample_tangents = calls[0]
    Zs = [np.asarray(c[1], dtype=float) for c in calls]
    Gs: list[np.ndarray] = []
    offset = 0
    for c, Z in zip(calls, Zs, strict=True):
        G = np.zeros(len(Z), dtype=int) if c[2] is None else np.asarray(c[2], dtype=int)
        Gs.append(G - (G.min() if len(G) else 0) + offset)
        offset = int(Gs[-1].max()) + 1 if len(G) else offset
    starts = np.cumsum([0, *(len(Z) for Z in Zs)])
    merged = trace_linked(TaggedSystem(systems), TaggedSystem.tagged(Zs), np.concatenate(Gs),
                          h=h, max_points=max_points, in_limits=in_limits, tol=tol,
                          sample_tangents=sample_tangents)
    out: list[list[Linked]] = [[] for _ in calls]
    for lk in merged:
        k = int(np.searchsorted(starts, lk.seeds[0], side="right")) - 1
        lk.seeds = [s - int(starts[k]) for s in lk.seeds]
        lk.curve.points = [p[:-1] for p in lk.curve.points]
        out[k].append(lk)
    return out


#: Rounds of :func:`trace_linked` for seeds passed over for a neighbour but not reached.
_ROUNDS = 4


def _seed_pairs(bs: BatchSystem, Z0: np.ndarray, G: np.ndarray, C: np.ndarray | None,
                radius: float, B: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The pairs ``i < j`` of seeds of one group less than ``radius`` apart (``C``: their
    joint values, where the system has that metric; ``B``: those of its bound, if known)."""
    si, sj = _group_pairs(np.arange(len(Z0)), G, np.arange(len(Z0)), G)
    keep = si < sj
    bound = getattr(bs, "bound", None)
    if bound is not None and keep.any():
        B = _bound_values(bs, C, bs.config_batch(Z0)) if B is None else B
        assert B is not None
        keep[keep] = _maybe_within(bound[1], B, si[keep], B, sj[keep], radius)
    si, sj = si[keep], sj[keep]
    d = _pair_distances(bs, Z0[si], Z0[sj], None if C is None else C[si],
                        None if C is None else C[sj])
    return si[d < radius], sj[d < radius]


def _duplicates(bs: BatchSystem, Z0: np.ndarray, G: np.ndarray, radius: float
                ) -> np.ndarray:
    """Per seed, the earlier seed of its group within ``radius`` it is passed over for (one
    seed a spot: denser seeds would leave heads more than one neighbour to meet in a
    step), or itself."""
    rep = np.arange(len(Z0))
    metric = getattr(bs, "metric", None)
    C = None if metric is None else metric[0](bs.config_batch(Z0))
    si, sj = _seed_pairs(bs, Z0, G, C, radius)
    for i, j in sorted(zip(si.tolist(), sj.tolist(), strict=True), key=lambda p: (p[1], p[0])):
        if rep[i] == i and rep[j] == j:
            rep[j] = i
    return rep


class _HeadValues:
    """What the linking hook reads of every head -- the tangents' joint parts and their
    norms, the joint values of the metric and of the bound -- kept from one lock-step to
    the next and computed again only for the heads that moved (a few of thousands, late in
    a trace: the Delta's held slice spent 9 % of its time on the others)."""

    def __init__(self, bs: BatchSystem, coords: Callable[[np.ndarray], np.ndarray] | None
                 ) -> None:
        self.bs, self.coords = bs, coords
        self.Z: np.ndarray | None = None  # the heads' samples and tangents at the last call
        self.T = np.zeros(0)
        self.values: list[np.ndarray | None] = []

    def _compute(self, Z: np.ndarray, T: np.ndarray) -> list[np.ndarray | None]:
        bs = self.bs
        Tq = bs.q_part_batch(T)
        Q = bs.config_batch(Z)
        C = None if self.coords is None else self.coords(Q)
        return [Tq, np.maximum(_norms(Tq), 1e-300), C, _bound_values(bs, C, Q)]

    def at(self, Z: np.ndarray, T: np.ndarray) -> list[Any]:
        """(Tq, |Tq|, C, B) of every head at samples ``Z`` and tangents ``T``."""
        if self.Z is None:
            self.values = self._compute(Z, T)
            self.values = [None if v is None else np.array(v) for v in self.values]
        else:
            moved = np.flatnonzero(np.any(Z != self.Z, axis=1) | np.any(T != self.T, axis=1))
            if len(moved):
                for old, new in zip(self.values, self._compute(Z[moved], T[moved]),
                                    strict=True):
                    if old is not None and new is not None:
                        old[moved] = new
        self.Z, self.T = Z.copy(), T.copy()
        return self.values


def _trace_linked(bs: BatchSystem, Z0: np.ndarray, T0: np.ndarray, G: np.ndarray, h: float,
                  max_points: int, in_limits: Callable[[np.ndarray], np.ndarray] | None,
                  tol: float, sample_tangents: bool) -> list[Linked]:
    """:func:`trace_linked` of seeds no two of which duplicate each other."""
    S = len(Z0)
    Zs = np.repeat(Z0, 2, axis=0)
    Ts = np.empty((2 * S, T0.shape[1]))
    Ts[0::2], Ts[1::2] = T0, -T0
    HG = np.repeat(G, 2)  # each head's group
    Tq0 = bs.q_part_batch(T0)
    Tq0 = Tq0 / np.maximum(_norms(Tq0), 1e-300)[:, None]
    metric = getattr(bs, "metric", None)
    coords = None if metric is None else metric[0]
    C0 = None if coords is None else coords(bs.config_batch(Z0))
    bound = getattr(bs, "bound", None)  # a lower bound of the pair distances
    B0 = _bound_values(bs, C0, bs.config_batch(Z0))
    # seeds of a group closer than 2.5 h: their heads meet only if they set off towards
    # each other (or after going round)
    si, sj = _seed_pairs(bs, Z0, G, C0, 2.5 * h, B0)
    close: dict[tuple[int, int], bool] = {}
    if len(si):
        dq = bs.q_part_batch(bs.diff_batch(Z0[si], Z0[sj]))  # from seed i to seed j
        ahead_i = np.einsum("ij,ij->i", dq, Tq0[si]) > 0  # j lies ahead of i's + head
        ahead_j = np.einsum("ij,ij->i", -dq, Tq0[sj]) > 0
        for a, b, ai, aj in zip(si.tolist(), sj.tolist(), ahead_i.tolist(), ahead_j.tolist(),
                                strict=True):
            for da in (0, 1):
                for db in (0, 1):
                    # head (a, da) faces (b, db) if each points towards the other seed
                    close[(2 * a + da, 2 * b + db)] = close[(2 * b + db, 2 * a + da)] = \
                        (ai == (da == 0)) and (aj == (db == 0))
    link = np.full(2 * S, -1)
    spent = np.zeros(2 * S, dtype=bool)  # closed alone, rejoined itself: never linked
    still = np.zeros(2 * S, dtype=bool)  # stationary at the seed: passed over, not a port
    running = np.ones(2 * S, dtype=bool)  # as at the hook's last call
    heads = _HeadValues(bs, coords)

    def hook(A: np.ndarray, Z: np.ndarray, T: np.ndarray, travelled: np.ndarray,
             active: np.ndarray, curves: list[Curve]) -> list[tuple[np.ndarray, str]]:
        ends: list[int] = []
        joined: list[int] = []
        for k in np.flatnonzero(running & ~active).tolist():  # ended since the last call
            c = curves[k]
            if c.end == "stationary" and travelled[k] == 0:
                still[k] = spent[k] = True  # could not move from its seed: no port
            elif c.closed or c.end == "joined":
                spent[k] = True
                if c.closed:  # alone: the seed's other head would repeat it
                    spent[k ^ 1] = True
                    if active[k ^ 1]:
                        ends.append(k ^ 1)
        running[:] = active
        free = np.flatnonzero((link < 0) & ~spent)
        a = A[(link[A] < 0) & ~spent[A]]
        if not len(a) or len(free) < 2:
            return [(np.array(ends, dtype=int), "linked")] if ends else []
        Tq, nT, C, B = heads.at(Z, T)
        # heads meeting head to head
        pa, pc = _group_pairs(a, HG[a], free, HG[free])
        sel = pa != pc
        pa, pc = pa[sel], pc[sel]
        if bound is not None and B is not None:  # most pairs are far apart: passed over
            sel = _maybe_within(bound[1], B, pa, B, pc, 2.5 * h)
            pa, pc = pa[sel], pc[sel]
        cos = np.einsum("ij,ij->i", Tq[pa], Tq[pc]) / (nT[pa] * nT[pc])
        sel = cos < 0  # moving opposite ways
        pa, pc, cos = pa[sel], pc[sel], cos[sel]
        if len(pa):
            d = _pair_distances(bs, Z[pa], Z[pc], None if C is None else C[pa],
                                None if C is None else C[pc])
            sel = d < 2.5 * h
            pa, pc, cos = pa[sel], pc[sel], cos[sel]
            # on one curve, and approaching within 1.25 h or crossed (each behind the
            # other) in the last step
            d, ca, cc, off = _chord_cosines(bs, Z[pa], T[pa], Z[pc], T[pc])
            bend = np.maximum(_bends(curves, pa), _bends(curves, pc))
            sel = _along(d, ca, cc, cos, h, bend, off) & (
                (d < 0.25 * h) | ((ca > 0) & (cc < 0) & (d < 1.25 * h))
                | ((ca < 0) & (cc > 0)))
            pa, pc, d = pa[sel], pc[sel], d[sel]
            for i, j in zip(pa[np.argsort(d)].tolist(), pc[np.argsort(d)].tolist(),
                            strict=True):
                if link[i] >= 0 or link[j] >= 0:
                    continue
                pair = (i, j) if i < j else (j, i)
                if (i >> 1 == j >> 1 or not close.get(pair, True)) and \
                        travelled[i] + travelled[j] <= 4 * h:
                    continue  # set off away from each other: not met yet
                link[i], link[j] = j, i
                ends += [i, j]
        # a head arriving at a seed whose own head that way has stopped
        a = a[link[a] < 0]
        if len(a):
            pa, ps = _group_pairs(a, HG[a], np.arange(S), G)
            sel = (pa >> 1) != ps
            if bound is not None and B is not None and B0 is not None:
                sel[sel] = _maybe_within(bound[1], B, pa[sel], B0, ps[sel], 0.6 * h)
            pa, ps = pa[sel], ps[sel]
            d = _pair_distances(bs, Z[pa], Z0[ps], None if C is None else C[pa],
                                None if C0 is None else C0[ps])
            sel = d < 0.6 * h
            pa, ps = pa[sel], ps[sel]
            if len(pa):
                cos = np.einsum("ij,ij->i", Tq[pa], Tq0[ps]) / nT[pa]
                d, ca, cs, off = _chord_cosines(bs, Z[pa], T[pa], Z0[ps], T0[ps])
                sel = _along(d, ca, cs, cos, h, _bends(curves, pa), off)
                for i, s_, c in zip(pa[sel].tolist(), ps[sel].tolist(), cos[sel].tolist(),
                                    strict=True):
                    port = 2 * s_ + (1 if c > 0 else 0)  # moving along +t: from s's back
                    if link[i] >= 0 or active[port] or still[port]:
                        continue
                    if link[port] >= 0 or spent[port]:  # traced on from there already
                        spent[i] = True
                        joined.append(i)
                        continue
                    link[i], link[port] = port, i
                    ends.append(i)
        out = [(np.array(ends, dtype=int), "linked")] if ends else []
        return [*out, (np.array(joined, dtype=int), "joined")] if joined else out

    curves = trace_many(bs, Zs, Ts, h=h, max_points=max_points, in_limits=in_limits, tol=tol,
                        hook=hook, sample_tangents=sample_tangents)
    return _stitch(bs, curves, link, S)


def _stitch(bs: BatchSystem, curves: list[Curve], link: np.ndarray, S: int) -> list[Linked]:
    """Join the heads of :func:`trace_linked` (head 2s forward and 2s + 1 backward from seed
    s; ``link[k]`` the head that head k met, or -1) into ordered curves."""

    trim = _overlaps(bs, curves, link)

    def joined(k: int, j: int) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Head k's samples then head j's reversed (k met j): the overlap trimmed."""
        a, b = trim[(k, j)]
        fp, ft = curves[k].points[:len(curves[k].points) - a], \
            curves[k].tangents[:len(curves[k].tangents) - a]
        bp, bt = curves[j].points[:len(curves[j].points) - b], \
            curves[j].tangents[:len(curves[j].tangents) - b]
        return fp + bp[::-1], ft + [-t for t in bt[::-1]]

    out: list[Linked] = []
    seen = np.zeros(S, dtype=bool)
    for s0 in range(S):
        if seen[s0]:
            continue
        f, b = curves[2 * s0], curves[2 * s0 + 1]
        if (f.closed or b.closed) and link[2 * s0] < 0 and link[2 * s0 + 1] < 0:
            seen[s0] = True
            c = Curve(closed=True, end="closed")
            if f.closed:
                c.points, c.tangents = f.points, f.tangents
            else:
                c.points, c.tangents = b.points[::-1], [-t for t in b.tangents[::-1]]
            out.append(Linked(c, [s0]))
            continue
        # back along the chain to its first seed (or round a cycle to s0)
        o, cycle = 2 * s0 + 1, False
        while link[o] >= 0:
            j = int(link[o])
            o = j ^ 1
            if j >> 1 == s0:
                cycle = True
                break
        start = 2 * s0 if cycle else o ^ 1  # the head leaving the first seed forwards
        pts: list[np.ndarray] = []
        tgs: list[np.ndarray] = []
        if not cycle:  # the first seed's backward head, reversed
            tail = curves[start ^ 1]
            pts, tgs = tail.points[:0:-1], [-t for t in tail.tangents[:0:-1]]
        seeds: list[int] = []
        k, end_fwd = start, ""
        while True:
            seeds.append(k >> 1)
            seen[k >> 1] = True
            j = int(link[k])
            if j < 0:
                pts += curves[k].points
                tgs += curves[k].tangents
                end_fwd = curves[k].end
                break
            p, t = joined(k, j)
            nxt = j ^ 1
            if cycle and j >> 1 == s0:  # back at the first seed: drop its repeat
                pts += p[:-1]
                tgs += t[:-1]
                break
            pts += p[:-1]  # the next seed starts the next piece
            tgs += t[:-1]
            k = nxt
        c = Curve(points=pts, tangents=tgs, closed=cycle)
        c.end = "closed" if cycle else f"{curves[start ^ 1].end}/{end_fwd}"
        out.append(Linked(c, seeds))
    return out


def _overlaps(bs: BatchSystem, curves: list[Curve], link: np.ndarray
              ) -> dict[tuple[int, int], tuple[int, int]]:
    """For each pair of heads that met (k, j = ``link[k]``, both ways round): how many
    trailing samples to drop from head k, then from head j, so that neither end lies
    ahead of the other (k's last sample not ahead of j's along k's tangent, then j's not
    ahead of k's new last one along j's): the overlap of two tracers that passed each
    other in their last step. All pairs' tests in one batch a trimmed sample."""
    ks = np.flatnonzero(link >= 0)
    js = link[ks]
    if not len(ks):
        return {}

    def ahead(z0: np.ndarray, z1: np.ndarray, t1: np.ndarray) -> np.ndarray:
        d = bs.q_part_batch(bs.diff_batch(z0, z1))
        return np.einsum("ij,ij->i", d, bs.q_part_batch(t1)) > 0

    def count(own: np.ndarray, fixed: list[np.ndarray]) -> np.ndarray:
        """Samples dropped off the heads ``own`` while the point ``fixed`` of each lies
        ahead of their last sample along its tangent (at least one sample kept)."""
        n = np.zeros(len(own), dtype=int)
        live = np.array([len(curves[k].points) > 1 for k in own.tolist()], dtype=bool)
        while live.any():
            idx = np.flatnonzero(live)
            at = [len(curves[int(own[i])].points) - 1 - int(n[i]) for i in idx.tolist()]
            z1 = np.array([curves[int(own[i])].points[a] for i, a in zip(idx.tolist(), at,
                                                                         strict=True)])
            t1 = np.array([curves[int(own[i])].tangents[a] for i, a in zip(idx.tolist(), at,
                                                                           strict=True)])
            go = ahead(np.array([fixed[i] for i in idx.tolist()]), z1, t1)
            n[idx[go]] += 1
            live[idx[~go]] = False
            live[idx[go]] = np.array(at, dtype=int)[go] - 1 > 0
        return n

    out_a = count(ks, [curves[int(j)].points[-1] for j in js.tolist()])
    out_b = count(js, [curves[int(k)].points[len(curves[int(k)].points) - 1 - int(a)]
                       for k, a in zip(ks.tolist(), out_a.tolist(), strict=True)])
    return {(int(k), int(j)): (int(a), int(b)) for k, j, a, b in
            zip(ks.tolist(), js.tolist(), out_a.tolist(), out_b.tolist(), strict=True)}


#: Samples just behind the tracer that :func:`_rejoined` ignores.
_RECENT = 8


def _rejoined(system: BatchSystem, hist: _History | None, curves: list[Curve],
              idx: np.ndarray, Zn: np.ndarray, Tq: np.ndarray, h: float) -> np.ndarray:
    """For each curve ``idx`` at its new sample, the earlier sample it has come back to,
    moving the same way (-1 if none).

    A curve that reaches a cycle not through its start (after crossing, within the jump
    guard, onto another branch near a singular point) would otherwise go round it until
    the sample limit: at the Delta's held slices, 20000 samples a cover curve and 5000 a
    singular curve (the extended systems need the metric or ``distances`` too). Checked
    against the samples more than :data:`_RECENT` steps back, within h/2 and with tangents
    within 25° (so a crossing branch is not taken for the same one).
    """
    out = np.full(len(idx), -1)
    metric = getattr(system, "metric", None)
    if metric is not None and hist is not None:
        coords, distance = metric[0], metric[1]
        n = hist.n[idx] - _RECENT
        C = coords(system.config_batch(Zn))
        # shortest histories first, in blocks of bounded size: the distances of all of them
        # at once, as long as the longest, could take gigabytes
        order = np.argsort(n, kind="stable")
        order = order[n[order] > 0]
        a = 0
        while a < len(order):  # (ascending: a block's longest history is its last row's)
            rows = order[a:a + max(1, PAIR_BLOCK // (int(n[order[a]]) * C.shape[1]))]
            rows = rows[:max(1, PAIR_BLOCK // (int(n[rows[-1]]) * C.shape[1]))]
            a += len(rows)
            m = int(n[rows[-1]])
            dist = distance(C[rows, None, :], hist.configs(idx[rows], m))
            dist[np.arange(m)[None, :] >= n[rows, None]] = np.inf
            j = np.argmin(dist, axis=1)
            near = dist[np.arange(len(rows)), j] < 0.5 * h
            b = hist.tangent(idx[rows], j)
            t = Tq[rows]
            same = np.einsum("ij,ij->i", t, b) > 0.9 * _norms(t) * _norms(b)
            out[rows[near & same]] = j[near & same]
        return out
    dist_fn = getattr(system, "distances", None)
    if dist_fn is None:
        return out
    # (a lower bound of the distances, where the system has one -- ``distance_bounds``, as
    # Mechanism.joint_part_distances: the full distances, a free flyer's SE(3) logarithms,
    # only where it is below h/2; the nearest sample within h/2 is among those)
    lower_fn = getattr(system, "distance_bounds", None)
    for r, i in enumerate(idx.tolist()):
        c = curves[i]
        n1 = len(c.points) - _RECENT
        if n1 <= 0:
            continue
        q, Q1 = system.config_batch(Zn[r:r + 1])[0], c.configs(system, n1)
        lower = None if lower_fn is None else lower_fn(q[None], Q1)
        cand = np.arange(n1) if lower is None else \
            np.flatnonzero(lower[0] < 0.5 * h * (1 + 1e-9))
        if not len(cand):
            continue
        d = dist_fn(q, Q1[cand])
        k = int(np.argmin(d))
        j1 = int(cand[k])
        if d[k] >= 0.5 * h:
            continue
        a, b1 = Tq[r], system.q_part_batch(c.tangents[j1][None])[0]
        if float(a @ b1) > 0.9 * float(np.linalg.norm(a) * np.linalg.norm(b1)):
            out[r] = j1
    return out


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

    Scalar (:class:`System`) and batched (:class:`BatchSystem`) at once.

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
        #: diff_batch undoes retract_batch exactly (every joint one coordinate, vectorised):
        #: the bordered corrector sums its steps instead of differencing each iterate
        self.additive = mech.flat_groups
        free = np.ones(mech.nv, dtype=bool)
        if held_v is not None and len(held_v):
            free[np.asarray(held_v)] = False
        self.free = free
        self.n = int(free.sum())
        self._vs = mech.v_scale
        #: For :func:`_rejoined`: joint values and the distance between them (the metric
        #: of :meth:`Mechanism.distances`), where every joint has one degree of freedom.
        self.metric = (mech.coordinates, mech.coordinate_distances) \
            if mech.scalar_joints else None
        #: Without the metric: lower bounds of the distances (a free flyer's joints' part,
        #: no SE(3) logarithm), so that _rejoined takes the full ones only where they are
        #: in doubt.
        self.distance_bounds = mech.joint_part_distances
        #: For the linking hook: joint values of configurations and one joint's share of
        #: the distance between them (:func:`_maybe_within`)
        self.bound = joint_bound(mech)

    def merge_key(self) -> Hashable | None:
        """Equal for systems that differ at most in the values they hold: lock-step calls
        on them merge (:class:`TaggedSystem`); ``None`` where the extra equations are not
        holds (:class:`closedchain.holds.HoldEquations`)."""
        return system_key(self.mech, self.extra, "loops", self.free.tobytes())

    @property
    def held(self) -> Equations | None:
        """The equations whose values a :class:`TaggedSystem` sets per row."""
        return self.extra

    def with_held(self, extra: Equations | None) -> LoopSystem:
        """This system with other extra equations."""
        out = copy.copy(self)
        out.extra = extra
        return out

    # batched
    def evaluate_batch(self, Z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        k = kinematics_batch(self.mech, Z, scaled=True)
        r, H = k.residual, k.H
        if self.extra is not None:
            rh, Jh = extra_evaluate(self.extra, Z, k.end_effector)
            r, H = np.concatenate([r, rh], axis=1), np.concatenate([H, Jh], axis=1)
        return r, H[:, :, self.free]

    def residual_batch(self, Z: np.ndarray) -> np.ndarray:
        r, ee = residual_batch(self.mech, Z)
        if self.extra is None:
            return r
        return np.concatenate([r, extra_residual(self.extra, Z, ee)], axis=1)

    @staticmethod
    def evaluate_rows(systems: Sequence[LoopSystem], tags: np.ndarray, Z: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray] | None:
        """:meth:`evaluate_batch` of row i on ``systems[tags[i]]`` -- systems of one merge
        key on mechanisms of one spec (a sweep's designs) -- in one kinematics pass
        (:func:`closedchain.constraints.kinematics_rows`); ``None`` where that does not
        apply (extra equations, passes that cannot be shared)."""
        if any(s.extra is not None for s in systems):
            return None
        k = kinematics_rows([s.mech for s in systems], tags, Z)
        return None if k is None else (k.residual, k.H[:, :, systems[0].free])

    @staticmethod
    def residual_rows(systems: Sequence[LoopSystem], tags: np.ndarray, Z: np.ndarray
                      ) -> np.ndarray | None:
        """:meth:`residual_batch` of row i on ``systems[tags[i]]`` (as
        :meth:`evaluate_rows`)."""
        if any(s.extra is not None for s in systems):
            return None
        out = residual_rows([s.mech for s in systems], tags, Z)
        return None if out is None else out[0]

    def retract_batch(self, Z: np.ndarray, dZ: np.ndarray) -> np.ndarray:
        V = np.zeros((len(Z), self.mech.nv))
        V[:, self.free] = dZ / self._vs[self.free]
        return self.mech.integrate_batch(Z, V)

    def diff_batch(self, Z0: np.ndarray, Z1: np.ndarray) -> np.ndarray:
        return (self.mech.wrapped_difference_batch(Z0, Z1) * self._vs)[:, self.free]

    def q_part_batch(self, dZ: np.ndarray) -> np.ndarray:
        return dZ

    def config_batch(self, Z: np.ndarray) -> np.ndarray:
        return Z

    # one at a time
    def evaluate(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        r, H = self.evaluate_batch(z[None])
        return r[0], H[0]

    def residual(self, z: np.ndarray) -> np.ndarray:
        return self.residual_batch(z[None])[0]

    def retract(self, z: np.ndarray, dz: np.ndarray) -> np.ndarray:
        return self.retract_batch(z[None], dz[None])[0]

    def diff(self, z0: np.ndarray, z1: np.ndarray) -> np.ndarray:
        return self.diff_batch(z0[None], z1[None])[0]

    def q_part(self, dz: np.ndarray) -> np.ndarray:
        return dz

    def config(self, z: np.ndarray) -> np.ndarray:
        return z

    def distances(self, q: np.ndarray, Q: np.ndarray) -> np.ndarray:
        """Nondimensional joint-space distances from q to the rows of Q (vectorised)."""
        return self.mech.distances(q, Q)

    def full_tangent(self, dz: np.ndarray) -> np.ndarray:
        """Embed free-coordinate tangents (rows, or one) into the full (nondimensional)
        tangent space."""
        dz = np.asarray(dz)
        v = np.zeros((*dz.shape[:-1], self.mech.nv))
        v[..., self.free] = dz
        return v


def system_key(mech: Mechanism, held: Equations | None, *parts: Hashable) -> Hashable | None:
    """A system's :meth:`LoopSystem.merge_key`: what every row of a merged call shares --
    the spec (so the joint structure and the rows' layout), the tangent scaling (step
    lengths and distances are measured with it), what is held (not the values) -- and
    ``parts``. Mechanisms of one spec at other parameters (a sweep's designs) share it:
    a :class:`TaggedSystem` evaluates each row on its own system. ``None`` if ``held``
    is not a set of holds whose values can change (``with_values``)."""
    if held is not None and not hasattr(held, "with_values"):
        return None
    what = None if held is None else getattr(held, "signature", None)
    return (mech.spec.source, str(mech.spec.urdf_path), mech.nq, mech.nv, mech.nr,
            mech.v_scale.tobytes(), what, *parts)


class TaggedSystem:
    """The rows of several systems of one ``merge_key`` (:meth:`LoopSystem.merge_key`) as
    one batched system: each row z ends with its system's index, a tag column nothing
    moves (:mod:`closedchain.lockstep`).

    Systems of one mechanism (the slices of a stack) are evaluated as one, each row with
    its system's held values; systems of several mechanisms of one spec (a sweep's
    designs) in one kinematics pass where their type can share it (``evaluate_rows`` /
    ``residual_rows``: :meth:`LoopSystem.evaluate_rows`), else each on its own rows.
    Retraction, differences and the metric are the first
    system's: the key makes them every system's.

    Args:
        systems: Systems with ``mech``, ``held`` and ``with_held``
            (:class:`LoopSystem`, :class:`closedchain.singular.ExtendedSystem`); row tag k
            means ``systems[k]``.
    """

    def __init__(self, systems: Sequence[Any]) -> None:
        base = systems[0]
        self._base = base
        self._systems = list(systems)
        #: one mechanism (a stack's slices): one evaluation, the held values per row
        self._one = all(s.mech is base.mech for s in systems)
        held = base.held
        self._targets = None if held is None or not self._one else \
            np.array([np.asarray(s.held.targets) for s in systems])
        self.n = base.n
        self.cheap_jacobian = base.cheap_jacobian
        self.normal_equations = base.normal_equations
        self.additive = getattr(base, "additive", False)
        self.metric = getattr(base, "metric", None)
        self.bound = getattr(base, "bound", None)
        if hasattr(base, "distances"):
            self.distances = base.distances
        if hasattr(base, "distance_bounds"):
            self.distance_bounds = base.distance_bounds

    @staticmethod
    def tagged(Zs: Sequence[np.ndarray]) -> np.ndarray:
        """The rows of ``Zs[k]`` with tag k appended, one array."""
        return np.concatenate([np.column_stack([np.asarray(Z, dtype=float),
                                                np.full(len(Z), float(k))])
                               for k, Z in enumerate(Zs)])

    def _at(self, Z: np.ndarray) -> tuple[Any, np.ndarray]:
        if self._targets is None:
            return self._base, Z[:, :-1]
        tags = Z[:, -1].astype(np.intp)
        return self._base.with_held(self._base.held.with_values(self._targets[tags])), \
            Z[:, :-1]

    def _each(self, Z: np.ndarray, method: str) -> list[np.ndarray]:
        """``method`` of each row's own system, the results ``(K, ...)`` in row order."""
        tags = Z[:, -1].astype(np.intp)
        order = np.argsort(tags, kind="stable")
        bounds = np.searchsorted(tags[order], np.arange(len(self._systems) + 1))
        out: list[np.ndarray] = []
        for k in range(len(self._systems)):
            idx = order[bounds[k]:bounds[k + 1]]
            if not len(idx):
                continue
            res = getattr(self._systems[k], method)(Z[idx, :-1])
            parts = res if isinstance(res, tuple) else (res,)
            if not out:
                out = [np.empty((len(Z), *r.shape[1:])) for r in parts]
            for o, r in zip(out, parts, strict=True):
                o[idx] = r
        return out

    def _rows(self, Z: np.ndarray, method: str) -> Any:
        """The systems' shared pass of ``method`` (``evaluate_rows``, ``residual_rows``)
        over every row, or ``None`` where their type has none or it does not apply."""
        fn = getattr(type(self._base), method, None)
        if fn is None or any(type(s) is not type(self._base) for s in self._systems):
            return None
        return fn(self._systems, Z[:, -1].astype(np.intp), np.ascontiguousarray(Z[:, :-1]))

    def evaluate_batch(self, Z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if not self._one:
            out = self._rows(Z, "evaluate_rows")
            if out is not None:
                F0, J0 = out
                return F0, J0
            F, J = self._each(Z, "evaluate_batch")
            return F, J
        s, Zu = self._at(Z)
        return s.evaluate_batch(Zu)

    def residual_batch(self, Z: np.ndarray) -> np.ndarray:
        if not self._one:
            out = self._rows(Z, "residual_rows")
            if out is not None:
                r: np.ndarray = out
                return r
            return self._each(Z, "residual_batch")[0]
        s, Zu = self._at(Z)
        return s.residual_batch(Zu)

    def retract_batch(self, Z: np.ndarray, dZ: np.ndarray) -> np.ndarray:
        out = np.empty_like(Z)
        out[:, :-1] = self._base.retract_batch(Z[:, :-1], dZ)
        out[:, -1] = Z[:, -1]
        return out

    def diff_batch(self, Z0: np.ndarray, Z1: np.ndarray) -> np.ndarray:
        return self._base.diff_batch(Z0[:, :-1], Z1[:, :-1])

    def q_part_batch(self, dZ: np.ndarray) -> np.ndarray:
        return self._base.q_part_batch(dZ)

    def config_batch(self, Z: np.ndarray) -> np.ndarray:
        return self._base.config_batch(Z[:, :-1])


def extra_evaluate(extra: Equations, Z: np.ndarray, ee: FrameBatch | None
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Extra equations' residuals and Jacobians at the rows of ``Z`` (batched where the
    equations are, e.g. :class:`closedchain.holds.HoldEquations`)."""
    fn = getattr(extra, "evaluate_batch", None)
    if fn is not None:
        return fn(Z, ee)
    out = [extra.evaluate(z) for z in Z]
    return np.array([r for r, _ in out]), np.array([J for _, J in out])


def extra_residual(extra: Equations, Z: np.ndarray, ee: FrameBatch | None) -> np.ndarray:
    """Extra equations' residuals at the rows of ``Z`` (batched where they are)."""
    fn = getattr(extra, "residual_batch", None)
    if fn is not None:
        return fn(Z, ee)
    return np.array([extra.residual(z) for z in Z])
