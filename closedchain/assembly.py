"""Projection of a guess onto the configuration space (assembly).

Levenberg–Marquardt on the nondimensional loop residual, stepping with Pinocchio's
``integrate`` so that joints whose configuration space is not a vector space (continuous
joints, free flyers) stay on their manifolds. Joints can be *held*: their velocity columns
are removed from the step, so they keep the value the user gave.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from . import lockstep
from .constraints import kinematics
from .exceptions import NotAssembled, OutsideLimits
from .mechanism import Mechanism

if TYPE_CHECKING:  # (the tracer's module: not imported by `closedchain info`)
    from .continuation import Equations

#: Default closure tolerance: norm of the nondimensional residual (lengths / L).
CLOSURE_TOL = 1e-9
#: Accepted steps in a row, each lowering the cost by less than 0.1 %, after which
#: :func:`assemble_batch` gives a start up (a local minimum of the residual that is not 0).
STALLED = 4
#: Random starts within the joint limits tried when a requested assembly closes outside
#: them (:func:`assemble_request`).
LIMIT_STARTS = 32


@dataclass(frozen=True)
class AssemblyResult:
    """Outcome of :func:`assemble`.

    Attributes:
        q: The configuration reached, shape ``(nq,)``.
        residual: Norm of the physical loop residual there [m, rad].
        scaled_residual: Norm of the nondimensional residual (lengths divided by ``L``).
        iterations: Iterations used.
        held: Joints kept at their given values.
        note: How the result was chosen, when not simply from the start (e.g. another
            start, because the first one closed outside the joint limits).
    """

    q: np.ndarray
    residual: float
    scaled_residual: float
    iterations: int
    held: tuple[str, ...] = ()
    note: str = ""

    def is_closed(self, tol: float = CLOSURE_TOL) -> bool:
        """Whether the loops close to ``tol`` (nondimensional residual norm)."""
        return self.scaled_residual <= tol


def closure_residual(mech: Mechanism, q: np.ndarray) -> tuple[float, float]:
    """``(physical, nondimensional)`` norms of the loop residual at ``q``."""
    r = kinematics(mech, q).residual
    return float(np.linalg.norm(r)), float(np.linalg.norm(r * mech.r_scale))


def assemble(mech: Mechanism, q0: np.ndarray, *, hold: Iterable[str] = (),
             tol: float = 1e-13, max_iter: int = 200, extra: Equations | None = None,
             loops: bool = True) -> AssemblyResult:
    """Close the loops starting from ``q0`` with the joints in ``hold`` fixed.

    Args:
        mech: The mechanism.
        q0: Starting guess, shape ``(nq,)``.
        hold: Joint names kept at their values in ``q0``.
        tol: Stop when the nondimensional residual norm is below this.
        max_iter: Iteration limit.
        extra: Further equations solved with the loops (the holds of a slice); the
            residual reported is then that of loops and equations together.
        loops: Solve the loop equations (``False``: ``extra`` alone, e.g. one loop of the
            mechanism, :mod:`closedchain.diagnose`; the residuals reported are then
            ``extra``'s, nondimensional).

    Returns:
        The result; check :meth:`AssemblyResult.is_closed`.
    """
    held = tuple(hold)
    free = np.ones(mech.nv, dtype=bool)
    for name in held:
        j = mech.joint(name)
        free[j.idx_v:j.idx_v + j.nv] = False
    rs, vs = mech.r_scale, mech.v_scale
    q = mech.normalize(q0)

    def evaluate(qq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if not loops:
            assert extra is not None
            r, H = extra.evaluate(qq)
            return r, H[:, free]
        k = kinematics(mech, qq)
        r, H = k.residual * rs, k.H * rs[:, None] / vs[None, :]
        if extra is not None:
            rh, Jh = extra.evaluate(qq)
            r, H = np.concatenate([r, rh]), np.vstack([H, Jh])
        return r, H[:, free]

    r, J = evaluate(q)
    cost = float(r @ r)
    lam = 1e-3
    it = 0
    for it in range(1, max_iter + 1):  # noqa: B007
        if np.sqrt(cost) <= tol or not free.any():
            break
        g = J.T @ r
        A = J.T @ J
        improved = False
        for _ in range(30):
            step = -np.linalg.solve(A + lam * (np.diag(np.diag(A)) + 1e-9 * np.eye(len(g))), g)
            dv = np.zeros(mech.nv)
            dv[free] = step / vs[free]
            q_new = mech.integrate(q, dv)
            r_new, J_new = evaluate(q_new)
            c_new = float(r_new @ r_new)
            if c_new < cost:
                q, r, J, cost = q_new, r_new, J_new, c_new
                lam = max(lam / 10.0, 1e-12)
                improved = True
                break
            lam *= 10.0
        if not improved:
            break
    phys = float(np.linalg.norm(r[:len(rs)] / rs)) if loops else float(np.sqrt(cost))
    return AssemblyResult(q=q, residual=phys, scaled_residual=float(np.sqrt(cost)),
                          iterations=it, held=held)


def assemble_batch(mech: Mechanism, Q0: np.ndarray, *, hold: Iterable[str] = (),
                   tol: float = 1e-13, max_iter: int = 200, extra: Equations | None = None,
                   held_rows: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """:func:`assemble` for many starts at once (the joints ``hold`` held in each, and
    ``held_rows``'s in its row).

    Levenberg–Marquardt per row, every row advanced together: a rejected trial raises that
    row's damping tenfold and is retried in the next pass; a row stops when it closes to
    ``tol``, after ``max_iter`` accepted steps, after 30 rejections in a row, or after
    :data:`STALLED` accepted steps in a row that each lower its cost by less than 0.1 %.

    Args:
        mech: The mechanism.
        Q0: Starting guesses, shape ``(N, nq)``.
        hold: Joint names kept at their values in each guess.
        tol: Stop when the nondimensional residual norm is below this.
        max_iter: Accepted steps per row at most.
        extra: Further equations solved with the loops (the holds of a slice).
        held_rows: Per row, the tangent coordinates also kept ``(N, nv)`` bool (starts
            holding different joints, solved as one batch: their columns of the Jacobian
            are zero in their rows, so the damped step leaves them where they are).

    Returns:
        (configurations ``(N, nq)``, nondimensional residual norms ``(N,)`` of the loops and
        ``extra`` together)
    """
    from .continuation import LoopSystem  # the tracer's system: loops, holds, free columns

    held_v = [v for name in hold for j in [mech.joint(name)] for v in range(j.idx_v,
                                                                            j.idx_v + j.nv)]
    sysm = LoopSystem(mech, np.array(held_v, dtype=int), extra)
    Q = mech.normalize_batch(Q0)
    if not len(Q) or not sysm.n:
        r = sysm.residual_batch(Q) if len(Q) else np.zeros((0, 1))
        return Q, np.sqrt(np.einsum("ij,ij->i", r, r))
    keep = None if held_rows is None else \
        (~np.asarray(held_rows, dtype=bool)[:, sysm.free]).astype(float)
    key = sysm.merge_key() if lockstep.current() is not None else None
    if key is not None:  # inside a lock-step run: with the other jobs' rows
        out: tuple[np.ndarray, np.ndarray] = lockstep.submit(
            _merged_levenberg_marquardt, ("assemble", key, tol, max_iter),
            (sysm, Q, tol, max_iter, keep))
        return out
    return _levenberg_marquardt(sysm, Q, tol, max_iter, keep)


def _merged_levenberg_marquardt(
        calls: list[tuple[Any, np.ndarray, float, int, np.ndarray | None]]
        ) -> list[tuple[np.ndarray, np.ndarray]]:
    """:func:`_levenberg_marquardt` of several lock-step calls as one (rows tagged:
    :class:`closedchain.continuation.TaggedSystem`)."""
    from .continuation import TaggedSystem

    _, _, tol, max_iter, _ = calls[0]
    n = calls[0][0].n
    keep = None if all(c[4] is None for c in calls) else np.concatenate(
        [np.ones((len(c[1]), n)) if c[4] is None else c[4] for c in calls])
    Q, res = _levenberg_marquardt(TaggedSystem([c[0] for c in calls]),
                                  TaggedSystem.tagged([c[1] for c in calls]), tol, max_iter,
                                  keep)
    starts = np.cumsum([0, *(len(c[1]) for c in calls)])
    return [(Q[a:b, :-1], res[a:b]) for a, b in itertools.pairwise(starts.tolist())]


def _levenberg_marquardt(sysm: Any, Q: np.ndarray, tol: float, max_iter: int,
                         keep: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The rows of :func:`assemble_batch`, on ``sysm`` (a
    :class:`closedchain.continuation.LoopSystem` or a tagged stack of them); ``keep``: per
    row, 1 for the columns that move and 0 for those held ``(N, sysm.n)``."""
    Q = Q.copy()
    r, J = sysm.evaluate_batch(Q)
    if keep is not None:
        J = J * keep[:, None, :]
    cost = np.einsum("ij,ij->i", r, r)
    lam = np.full(len(Q), 1e-3)
    steps = np.zeros(len(Q), dtype=int)
    rejected = np.zeros(len(Q), dtype=int)
    stalled = np.zeros(len(Q), dtype=int)
    eye = np.eye(sysm.n)
    while True:
        A = np.flatnonzero((cost > tol * tol) & (steps < max_iter) & (rejected < 30)
                           & (stalled < STALLED))
        if not len(A):
            break
        Jt = np.swapaxes(J[A], 1, 2)
        g = np.einsum("kij,kj->ki", Jt, r[A])
        M = Jt @ J[A]
        D = M + lam[A, None, None] * (np.einsum("kii->ki", M)[:, :, None] * eye + 1e-9 * eye)
        dz = -np.linalg.solve(D, g[:, :, None])[:, :, 0]
        Qn = sysm.retract_batch(Q[A], dz)
        rn, Jn = sysm.evaluate_batch(Qn)
        if keep is not None:
            Jn = Jn * keep[A, None, :]
        cn = np.einsum("ij,ij->i", rn, rn)
        better = cn < cost[A]
        b, w = A[better], A[~better]
        # an accepted step that barely lowers the cost: at a local minimum that does not
        # close (a held value out of reach), not on the way to one that does
        stalled[b] = np.where(cn[better] > (1 - 1e-3) * cost[b], stalled[b] + 1, 0)
        Q[b], r[b], J[b], cost[b] = Qn[better], rn[better], Jn[better], cn[better]
        lam[b] = np.maximum(lam[b] / 10.0, 1e-12)
        steps[b] += 1
        rejected[b] = 0
        lam[w] *= 10.0
        rejected[w] += 1
    return Q, np.sqrt(cost)


def assemble_nominal(mech: Mechanism) -> AssemblyResult:
    """The nominal pose assembled with the actuated joints held at their nominal values:
    the spec's assembly mode (check :meth:`AssemblyResult.is_closed`)."""
    return assemble(mech, mech.nominal(), hold=mech.actuated)


def assemble_request(mech: Mechanism, values: Mapping[str, Any], where: str, *,
                     guess: Mapping[str, Any] | None = None, guess_where: str | None = None,
                     tol: float = CLOSURE_TOL, limits: bool = True,
                     starts: int = LIMIT_STARTS) -> AssemblyResult:
    """Assemble a user request.

    A request naming only some joints (e.g. the actuated ones) holds them at the values
    given and solves for the others, starting from ``guess`` (else the spec's nominal pose):
    that is how an assembly mode is picked. A request naming every joint is projected onto
    the loops from there with no joint held (nearest closed configuration).

    With ``limits``, the result is within the URDF joint limits: where the assembly from
    the guess closes outside them, ``starts`` random starts within the limits (the given
    joints held) are assembled too, and the closed one within the limits nearest the first
    is returned, with a :attr:`AssemblyResult.note` saying so. The angles of the result are
    wrapped (:meth:`~closedchain.mechanism.Mechanism.wrap`).

    Args:
        mech: The mechanism.
        values: Joint values by name.
        where: What the values came from, for error messages (e.g. ``"--q"``).
        guess: Starting values of the other joints.
        guess_where: What the guess came from (default: ``where`` + " (guess)").
        tol: Closure tolerance (nondimensional).
        limits: Return only a configuration within the URDF joint limits.
        starts: Further starts tried when the first closes outside the limits.

    Raises:
        ConfigurationError: Bad joint names or values.
        NotAssembled: The loops cannot close at the request (with the residual reached).
        OutsideLimits: They close only outside the joint limits (naming the joints).
    """
    base = mech.nominal()
    if guess:
        base = mech.q_from_values(guess, guess_where or f"{where} (guess)", require_all=False,
                                 base=base)
    q0 = mech.q_from_values(values, where, require_all=False, base=base)
    full = all(name in values for name in mech.joint_names)
    hold = () if full else list(values)
    res = assemble(mech, q0, hold=hold)
    if not res.is_closed(tol):
        held = ", ".join(f"{k}={v}" for k, v in values.items())
        hint = ("the loops cannot close near this configuration" if full else
                f"the loops cannot close with {held} held (try other values, or a --guess "
                "for the other joints)")
        raise NotAssembled(res.residual, tol * mech.length_scale, hint)
    if limits and not mech.in_limits(res.q):
        first = res
        rng = np.random.default_rng(0)
        best = None
        for _ in range(starts):
            g = mech.q_from_values(values, where, require_all=False,
                                   base=mech.random_configuration(rng))
            r = assemble(mech, g, hold=hold)
            if r.is_closed(tol) and mech.in_limits(r.q):
                d = mech.distance(first.q, r.q)
                if best is None or d < best[0]:
                    best = (d, r)
        if best is None:
            broken = [(j.name, x, j.lower, j.upper) for j, x in mech.outside_limits(first.q)]
            raise OutsideLimits(where, broken, "no assembly within the limits found from "
                                f"{starts + 1} starts (another --guess, or --ignore-limits "
                                "to lift the limits)")
        names = ", ".join(j.name for j, _ in mech.outside_limits(first.q))
        res = replace(best[1], note=f"the assembly nearest the start breaks the limits of "
                                    f"{names}; this is the nearest one within the limits")
    return replace(res, q=mech.wrap(res.q))
