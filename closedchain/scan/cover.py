"""The cover: every branch of the configuration space, traced by continuation.

* mobility 1 -- the C-space is a set of curves. Each is traced from assembled random seeds
  until it closes or ends (:func:`cover_curves`); at every refined bifurcation point the
  tangent cone gives the other branches, traced too (:func:`add_bifurcation_branches`).
* mobility 2 -- the C-space is a surface, cut into slices by holding one joint (the first
  actuated one) on a grid; each slice is a curve traced on all its branches, seeded from
  random guesses and from the neighbouring slices (:func:`cover_slices`). Folds of the
  actuator projection are ordinary turning points of the slices, so every sheet a seed
  reaches is covered; where another sheet crosses a covered one (the loops' and holds'
  Jacobian loses rank), seeds around the crossing switch onto it
  (:func:`cover_sheets_at`).
* mobility ≥ 3 -- sampling: random guesses projected onto the loops (:func:`cover_samples`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from .. import linalg
from ..angles import wrap_difference
from ..assembly import CLOSURE_TOL, assemble_batch, assemble_nominal
from ..classify import DEFAULT_TOL, GenericRanks
from ..constraints import Kinematics, kinematics_batch
from ..continuation import (
    Curve,
    Equations,
    Linked,
    LoopSystem,
    check_budget,
    newton_batch,
    on_rows,
    rows_bytes,
    trace_linked,
)
from ..mechanism import JointInfo, Mechanism
from ..progress import progress_bar
from ..singular import tangent_cone
from ..subchains import seed_products

Limits = Callable[[np.ndarray], bool]


class JointLimits:
    """The mechanism's joint limits as a predicate on one configuration (``limits(q)``) and
    on rows (``limits.batch(Q)``), with a ``margin`` [rad, m] beyond them allowed."""

    def __init__(self, mech: Mechanism, margin: float = 0.0) -> None:
        self.mech = mech
        self.margin = margin

    def __call__(self, q: np.ndarray) -> bool:
        return self.mech.in_limits(q, self.margin)

    def batch(self, Q: np.ndarray) -> np.ndarray:
        return self.mech.in_limits_batch(Q, self.margin)

    def fraction(self, Q0: np.ndarray, Q1: np.ndarray) -> np.ndarray | None:
        """:meth:`closedchain.mechanism.Mechanism.limit_fraction`."""
        return self.mech.limit_fraction(Q0, Q1, self.margin)

    @property
    def key(self) -> tuple[str, tuple[bytes, ...], float]:
        """Equal for equal joint limits and margins (see
        :attr:`closedchain.continuation.RowLimits.key`): those of one spec's designs."""
        return ("joint limits", self.mech.limits_key(), self.margin)


def tangent_frames(mech: Mechanism, sysm: LoopSystem, tangents: np.ndarray,
                   held_v: np.ndarray | None, H: np.ndarray, rank_h: int, *,
                   vt: np.ndarray | None = None) -> np.ndarray:
    """Continuously oriented tangent frames T (nv × m) of the C-space at curve samples.

    A sample's tangent is the tracer's there (``tangents``, one row a sample, of any
    number of curves one after the other) projected onto the null space of H there (and
    of the held coordinates): exact at the sample, oriented as the tracer went (whose own
    tangent came from a nearby corrector iterate). ``vt``: the right singular vectors of
    ``H`` if computed already."""
    n = len(tangents)
    t = sysm.full_tangent(np.asarray(tangents))
    held = np.zeros(0, dtype=int) if held_v is None else np.asarray(held_v, dtype=int)
    if vt is None:
        vt = np.linalg.svd(H, full_matrices=True)[2]
    if not len(held):
        R = vt[:, :rank_h]  # the rows' (generic) span
        t = t - np.einsum("nkv,nk->nv", R, np.einsum("nkv,nv->nk", R, t))
        t /= np.linalg.norm(t, axis=1, keepdims=True)
        return t[:, :, None]
    N = linalg.null_space(vt, rank_h)  # (n, nv, m) null space bases
    # t onto null(H) ∩ {the held coordinates fixed}: in null(H)'s coordinates c, the part
    # A⁺A c that moves them (A: their rows of N) removed
    c = np.einsum("nvk,nv->nk", N, t)
    A = N[:, held, :]
    if len(held) == 1:
        a = A[:, 0, :]
        c = c - a * (np.einsum("nk,nk->n", a, c) / np.maximum(
            np.einsum("nk,nk->n", a, a), 1e-300))[:, None]
    else:
        c = c - np.einsum("nkh,nh->nk", np.linalg.pinv(A), np.einsum("nhk,nk->nh", A, c))
    c /= np.linalg.norm(c, axis=1, keepdims=True)  # N's columns are orthonormal: |N c| = |c|
    t = np.einsum("nvk,nk->nv", N, c)
    # the other frame vector: the component of null(H) orthogonal to the slice tangent,
    # oriented so that the held coordinate increases along it
    rest = N - np.einsum("nv,nk->nvk", np.einsum("nvk,nk->nv", N, c), c)  # null(H) ⊥ t
    col = np.argmax(np.linalg.norm(rest, axis=1), axis=1)
    u = rest[np.arange(n), :, col]
    u = u - t * np.einsum("nv,nv->n", t, u)[:, None]
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    u[u[:, held[0]] < 0] *= -1
    return np.stack([t, u], axis=2)


class CoverBuilder:
    """Accumulates traced curves: samples, their tangent frames, curve ids."""

    def __init__(self, mech: Mechanism) -> None:
        self.mech = mech
        self.q: list[np.ndarray] = []
        self.frames: list[np.ndarray] = []
        self.curve: list[int] = []
        self.closed: dict[int, bool] = {}
        self.ends: dict[int, str] = {}
        self.n_curves = 0
        self._group: list[int] = []  # per sample: the slice (group) of its curve
        self._H: list[np.ndarray] = []  # per curve: nondimensional H, J_e at its samples
        self._Je: list[np.ndarray] = []
        self._sH: list[np.ndarray] = []  # and the singular values of H
        self._P: list[np.ndarray] = []  # and the end-effector frame's origins [m]
        self._Q: list[np.ndarray] = []  # per curve: its samples (n, nq), for configs()
        self._configs: np.ndarray | None = None  # their concatenation (add() drops it)

    def configs(self) -> np.ndarray:
        """Every sample as one read-only array ``(n, nq)``, in order (``np.array(q)``, kept
        between curves: the nearness tests read it every round, and rebuilding it from the list
        of rows took 1.4 of a Solo-12 slice's 75 s)."""
        if self._configs is None:
            self._configs = np.concatenate(self._Q) if self._Q \
                else np.zeros((0, self.mech.nq))
            self._configs.flags.writeable = False  # (shared by every reader)
        return self._configs

    def add(self, Q: np.ndarray, T: np.ndarray, closed: bool, end: str = "", group: int = 0,
            kin: Kinematics | None = None, sigma_h: np.ndarray | None = None,
            ee_origins: np.ndarray | None = None) -> None:
        """Add one curve: samples ``(n, nq)``, tangent frames ``(n, nv, m)``, why its
        tracing ended (:attr:`closedchain.continuation.Curve.end`, ``"bwd/fwd"`` for a
        curve traced both ways), its group (the slice it lies in) and, if computed, the
        nondimensional kinematics at its samples (with the singular values of H and the
        end-effector frame's origins [m] ``(n, 3)``)."""
        cid = self.n_curves
        self.n_curves += 1
        self.q += list(Q)
        self._Q.append(np.array(Q, dtype=float).reshape(-1, self.mech.nq))
        self._configs = None
        self.frames += list(T)
        self.curve += [cid] * len(Q)
        self._group += [group] * len(Q)
        if kin is not None:
            self._H.append(kin.H)
            self._Je.append(kin.J_e)
            if sigma_h is not None:
                self._sH.append(sigma_h)
            if ee_origins is not None:
                self._P.append(ee_origins)
        self.closed[cid] = closed
        self.ends[cid] = end

    def groups(self) -> np.ndarray:
        """Per sample, the group (slice) of its curve ``(n,)`` int."""
        return np.array(self._group, dtype=int)

    def kinematics(self) -> Kinematics | None:
        """The nondimensional H and J_e at every sample, in order, if every curve came with
        them (``residual`` is not kept: zeros)."""
        if not self._H or sum(len(h) for h in self._H) != len(self.q):
            return None
        H = np.concatenate(self._H)
        return Kinematics(np.zeros(H.shape[:2]), H, np.concatenate(self._Je))

    def sigma_h(self) -> np.ndarray | None:
        """The singular values of H at every sample ``(n, min(nr, nv))``, in order, if every
        curve came with them (from the SVD its tangent frames were built on)."""
        if not self._sH or sum(len(x) for x in self._sH) != len(self.q):
            return None
        return np.concatenate(self._sH)

    def ee_origins(self) -> np.ndarray | None:
        """The end-effector frame's origin [m] at every sample ``(n, 3)``, in order, if every
        curve came with them."""
        if not self._P or sum(len(p) for p in self._P) != len(self.q):
            return None
        return np.concatenate(self._P)

    def near(self, q: np.ndarray, radius: float, group: int | None = None) -> bool:
        """Whether a sample (of ``group`` only, if given) lies within ``radius`` of ``q``."""
        return bool(self.near_many(q[None], radius, None if group is None
                                   else np.array([group]))[0])

    def near_many(self, Q: np.ndarray, radius: float, groups: np.ndarray | None = None
                  ) -> np.ndarray:
        """:meth:`near` for each row of ``Q`` (with its group), shape ``(N,)`` bool."""
        out = np.zeros(len(Q), dtype=bool)
        if not self.q or not len(Q):
            return out
        S, G = self.configs(), self.groups()
        # every seed of a group against that group's samples at once
        gq = np.zeros(len(Q), dtype=int) if groups is None else np.asarray(groups)
        gs = np.zeros(len(S), dtype=int) if groups is None else G
        for g in np.unique(gq).tolist():
            qi, si = np.flatnonzero(gq == g), np.flatnonzero(gs == g)
            if len(si):
                out[qi] = self.mech.within(Q[qi], S[si], radius).any(axis=1)
        return out


def trace_seeds(sysm: LoopSystem, Q: np.ndarray, groups: np.ndarray, h: float,
                limits: Limits | None) -> list[Linked]:
    """Trace the curves through the seeds ``Q`` (rows) both ways, all in lock-step: seeds
    of one group (slice) on one curve share it out, each tracing up to where it meets
    its neighbours' tracers (:func:`closedchain.continuation.trace_linked`).

    Returns:
        The curves, each ordered from one end to the other, with its seeds.
    """
    if not len(Q):
        return []
    return trace_linked(sysm, Q, np.asarray(groups), h=h, in_limits=on_rows(limits),
                        sample_tangents=False)  # the frames come from H: add_curves


def add_curves(cov: CoverBuilder, mech: Mechanism, sysm: LoopSystem,
               curves: Sequence[tuple[int, Curve]], held_v: np.ndarray | None,
               generic: GenericRanks) -> None:
    """Add traced curves ``(group, curve)`` to the cover with their continuously oriented
    tangent frames (of the C-space: on a held slice, bases of null(H) aligned from sample
    to sample), one kinematics pass for all of them."""
    if not curves:
        return
    n = sum(len(c.points) for _, c in curves)
    check_budget(n, rows_bytes(mech, n))  # the batch's H, SVD factors and frames
    parts = [np.array(c.points) for _, c in curves]
    bounds = np.cumsum([0, *(len(p) for p in parts)])
    k = kinematics_batch(mech, np.concatenate(parts), scaled=True)
    # one decomposition: frames and σ(H)
    sH, vt = linalg.right_singular(k.H, generic.constraint, DEFAULT_TOL)
    if sysm.extra is not None:
        frames = aligned_null_spaces(k.H, generic.constraint, bounds[:-1], vt=vt)
    else:  # every curve's samples at once
        frames = tangent_frames(mech, sysm, np.concatenate([c.tangents for _, c in curves]),
                                held_v, k.H, generic.constraint, vt=vt)
    for n, ((group, curve), Q) in enumerate(zip(curves, parts, strict=True)):
        a, b = int(bounds[n]), int(bounds[n + 1])
        kin = Kinematics(k.residual[a:b], k.H[a:b], k.J_e[a:b])
        cov.add(Q, frames[a:b], curve.closed, curve.end, group, kin=kin, sigma_h=sH[a:b],
                ee_origins=None if k.end_effector is None else k.end_effector.p[a:b])


def cover_rounds(cov: CoverBuilder, mech: Mechanism, sysm: LoopSystem, generic: GenericRanks,
                 seeds_: list[tuple[int, np.ndarray]], h: float, limits: Limits | None,
                 held_v: np.ndarray | None,
                 carry: Callable[[list[tuple[int, Curve]]], list[tuple[int, np.ndarray]]]
                 | None = None, radius: float = 1.5) -> None:
    """Trace every curve through the seeds ``(group, q)`` not already covered, in rounds
    of lock-step tracing (:func:`trace_seeds`): the seeds ``carry`` makes from a round's
    new curves (the next slice's) are the next round's. A seed
    within ``radius`` · h of a sample of its group is covered already."""
    pending = seeds_
    while pending:
        G = np.array([g for g, _ in pending])
        Q = np.array([q for _, q in pending])
        sel = np.flatnonzero(~cov.near_many(Q, radius * h, G))  # (one seed a spot: the
        if not len(sel):  # tracer's own rule)
            return
        Gs = G[sel]
        new = [(int(Gs[lk.seeds[0]]), lk.curve) for lk in trace_seeds(sysm, Q[sel], Gs, h,
                                                                      limits)]
        add_curves(cov, mech, sysm, new, held_v, generic)
        pending = carry(new) if carry is not None else []


def aligned_null_spaces(H: np.ndarray, rank: int, starts: Sequence[int] | np.ndarray = (0,),
                        *, vt: np.ndarray | None = None) -> np.ndarray:
    """Bases of null(H) along a curve (shape ``(n, nv, nv - rank)``), each rotated onto the
    previous one (orthogonal Procrustes), so determinants built on them change sign only
    where the matrix really loses rank; ``starts``: where each of several curves, one
    after the other in ``H``, begins (its first basis is not rotated).

    With raw bases N_i and aligned ones T_i = N_i U_i, the Procrustes rotation onto T_{i-1}
    is polar(N_iᵀ N_{i-1} U_{i-1}) = polar(N_iᵀ N_{i-1}) U_{i-1} (the polar factor of A U is
    polar(A) U for orthogonal U): one stacked polar decomposition
    (:func:`closedchain.linalg.orthogonal_factor`), then a running product of small
    matrices (:func:`running_products`). ``vt``: the right singular vectors of ``H`` if
    computed already.
    """
    if vt is None:
        vt = np.linalg.svd(H, full_matrices=True)[2]
    N = linalg.null_space(vt, rank)
    if len(N) < 2:
        return N.copy()
    first = np.zeros(len(N), dtype=bool)
    first[np.asarray(starts, dtype=int)] = True
    first[0] = True
    M = np.empty((len(N), N.shape[2], N.shape[2]))
    M[first] = np.eye(N.shape[2])
    i = np.flatnonzero(~first)  # polar(N_iᵀ N_{i-1}) within each curve
    M[i] = linalg.orthogonal_factor(np.swapaxes(N[i], 1, 2) @ N[i - 1])
    return N @ running_products(M, first)


def running_products(M: np.ndarray, first: np.ndarray) -> np.ndarray:
    """U_i = M_i M_(i-1) ⋯ M_s for each row i of a stack of square matrices ``M``
    ``(n, k, k)``, s the last row at or before i where ``first`` is set (``first[0]``
    must be): a segmented prefix product in ⌈log₂ n⌉ stacked products (Hillis–Steele),
    each row's window doubling until it reaches its segment's first row."""
    U, done = M.copy(), first.copy()
    d = 1
    while d < len(U):
        i = np.flatnonzero(~done[d:]) + d  # rows whose window does not reach s yet
        if not len(i):
            break
        U[i], done[i] = U[i] @ U[i - d], done[i - d]
        d *= 2
    return U


def seeds(mech: Mechanism, rng: np.random.Generator, n: int,
          hold: Mapping[str, float] | None, extra: Sequence[np.ndarray] = (),
          limits: Limits | None = None, equations: Equations | None = None
          ) -> list[np.ndarray]:
    """Assembled configurations from random guesses (the joints in ``hold``, by name, set and
    held; ``equations`` -- a slice's holds -- solved with the loops), inside the joint
    limits when ``limits`` is given."""
    guesses = [*extra, *mech.random_configurations(rng, n)]
    return assemble_seeds(mech, guesses, dict(hold or {}), limits, equations)


def assemble_seeds(mech: Mechanism, guesses: Sequence[np.ndarray], hold: Mapping[str, float],
                   limits: Limits | None, equations: Equations | None = None,
                   held: Sequence[str] = (), held_rows: np.ndarray | None = None
                   ) -> list[np.ndarray]:
    """The guesses (with ``hold``'s joints set, and they and ``held`` kept, and in each row
    the tangent coordinates ``held_rows`` marks) assembled together, those that close
    (inside the limits when given)."""
    Q, ok = assemble_guesses(mech, guesses, hold, held, limits, equations, held_rows)
    return list(Q[ok])


def assemble_guesses(mech: Mechanism, guesses: Sequence[np.ndarray] | np.ndarray,
                     hold: Mapping[str, float], held: Sequence[str], limits: Limits | None,
                     equations: Equations | None, held_rows: np.ndarray | None = None
                     ) -> tuple[np.ndarray, np.ndarray]:
    """The guesses (with ``hold``'s joints set, and they and ``held`` kept, and in each row
    the tangent coordinates ``held_rows`` marks) assembled together ``(N, nq)``, and which
    of them close (inside the limits when given) ``(N,)``."""
    if not len(guesses):
        return np.zeros((0, mech.nq)), np.zeros(0, dtype=bool)
    G = np.array(guesses, dtype=float)
    if hold:
        G = mech.set_values_batch(G, list(hold), np.tile(list(hold.values()), (len(G), 1)),
                                  where="scan")
    Q, res = assemble_batch(mech, G, hold=[*hold, *held],
                            max_iter=60 if equations is None else 100, extra=equations,
                            held_rows=held_rows)
    Q = mech.wrap(Q)  # an angle some turns out lands in the turn its limits allow
    ok = res <= CLOSURE_TOL
    lim = on_rows(limits)
    if lim is not None and ok.any():
        ok[ok] = lim(Q[ok])
    return Q, ok


def set_joint(mech: Mechanism, Q: np.ndarray, name: str, values: np.ndarray | float
              ) -> np.ndarray:
    """The rows of ``Q`` ``(N, nq)`` with joint ``name`` set to ``values`` [rad or m]
    (one a row, or one for all)."""
    Q = np.atleast_2d(Q)
    return mech.set_values_batch(Q, [name], np.broadcast_to(
        np.asarray(values, dtype=float).reshape(-1, 1), (len(Q), 1)), where="scan")


#: Values per joint of the held-joint seeds (multiples of π/12: the collinear links at multiples
#: of π/6 included; twice as many as collinearity needs, so that the seeds of one branch lie
#: closer together and its tracers meet in fewer lock-steps).
HELD_GRID = 24


def seed_joints(mech: Mechanism) -> list[str]:
    """The 1-DoF joints worth holding for seeds: the actuated ones and those on the end
    effector's chain to the base (a branch on which one of them is constant -- an actuator
    locked while the mechanism moves, an output locked while the crank turns -- has no
    sign change or minimum along other branches, and random guesses rarely land on it)."""
    names = [j.name for j in mech.joints if j.actuated and j.nv == 1]
    if mech.ee_frame_id is not None:
        chain = set(mech.model.supports[mech.model.frames[mech.ee_frame_id].parentJoint])
        names += [j.name for j in mech.joints if j.id in chain and j.nv == 1
                  and j.name not in names]
    return names


def held_joint_guesses(mech: Mechanism, rng: np.random.Generator, n: int = HELD_GRID
                       ) -> tuple[np.ndarray, np.ndarray]:
    """Guesses with each of :func:`seed_joints` set to ``n`` grid values, and per guess the
    tangent coordinates to keep while it is assembled (its joint's): shapes ``(N, nq)``,
    ``(N, nv)`` bool."""
    G, held = [np.zeros((0, mech.nq))], [np.zeros((0, mech.nv), dtype=bool)]
    for name in seed_joints(mech):
        j = mech.joint(name)
        if j.limited:
            grid = np.linspace(j.lower, j.upper, n)
        elif j.is_angle:
            grid = np.linspace(-math.pi, math.pi, n, endpoint=False)
        else:
            grid = np.linspace(-2 * mech.length_scale, 2 * mech.length_scale, n)
        G.append(set_joint(mech, mech.random_configurations(rng, n), name, grid))
        mask = np.zeros((n, mech.nv), dtype=bool)
        mask[:, j.idx_v:j.idx_v + j.nv] = True
        held.append(mask)
    return np.concatenate(G), np.concatenate(held)


#: Seeds multiplied into the products of their legs' assembly modes
#: (:func:`closedchain.subchains.mode_products`): a mobility-2 cover's first seed of as many
#: slices, evenly spaced; a mobility-1 cover's first seeds.
PRODUCT_SLICES = 8


def cover_curves(mech: Mechanism, generic: GenericRanks, rng: np.random.Generator, h: float,
                 limits: Limits | None, n_seeds: int, *, fixed: Mapping[str, float] | None = None,
                 equations: Equations | None = None, products: bool = True) -> CoverBuilder:
    """Mobility 1 (or a slice of mobility 1: ``fixed`` joint values and ``equations``
    held): trace every branch of the curve, from random seeds and then, without holds, from
    :func:`held_joint_guesses` (drawn from their own stream, so that a branch they add is
    the only change they make; assembled with the random ones, as one batch); with
    ``products``, then from the products of the legs' assembly modes at the first
    :data:`PRODUCT_SLICES` seeds where the cover has not passed yet."""
    cov = CoverBuilder(mech)
    sysm = LoopSystem(mech, extra=equations)
    guesses = [assemble_nominal(mech).q, *mech.random_configurations(rng, n_seeds)]
    hold_rng = np.random.default_rng(rng.integers(2**63))
    held_rows = None
    if equations is None:
        Gh, Fh = held_joint_guesses(mech, hold_rng)
        held_rows = np.concatenate([np.zeros((len(guesses), mech.nv), dtype=bool), Fh])
        guesses += list(Gh)
    pending = assemble_seeds(mech, guesses, dict(fixed or {}), limits, equations,
                             held_rows=held_rows)
    cover_rounds(cov, mech, sysm, generic, [(0, q) for q in pending], h, limits, None)
    more = _products(mech, rng, equations, dict(fixed or {}), [], limits,
                     [(0, q) for q in pending[:PRODUCT_SLICES]]) if products else []
    if more:
        cover_rounds(cov, mech, sysm, generic, more, h, limits, None)
    return cov


def _products(mech: Mechanism, rng: np.random.Generator, equations: Equations | None,
              fixed: Mapping[str, float], held: Sequence[str], limits: Limits | None,
              seeds_: Sequence[tuple[int, np.ndarray]]) -> list[tuple[int, np.ndarray]]:
    """The other products of the legs' assembly modes at each seed ``(group, q)``
    (:func:`closedchain.subchains.seed_products`), with the seed's group; none where fewer
    than two loops close on joints of their own."""
    products = seed_products(mech, [q for _, q in seeds_], rng, equations=equations,
                             fixed=fixed, held=held, limits=limits)
    return [(k, q) for (k, _), rows in zip(seeds_, products, strict=True) for q in rows[1:]]


def cover_slices(mech: Mechanism, generic: GenericRanks, rng: np.random.Generator, h: float,
                 limits: Limits | None, n_slices: int, n_seeds: int, quiet: bool, *,
                 fixed: Mapping[str, float] | None = None, equations: Equations | None = None
                 ) -> tuple[CoverBuilder, str]:
    """Mobility 2 (or a slice of mobility 2: ``fixed`` joint values and ``equations``
    held): slices at a grid of one more joint, each traced on all its branches.

    Every slice is seeded from the nominal pose and ``n_seeds`` random guesses, and all
    slices are traced together; then each slice's new curves seed both neighbouring slices
    (six samples a curve, the slice joint moved on or back; round the turn for a joint
    without limits), until no slice gains a curve. Carried one way only, a sheet that the
    random seeds first met at slice k was missed at the slices before k (the Delta's
    slices lost whole working modes). Then the first seed of :data:`PRODUCT_SLICES` slices
    is multiplied into the products of its legs' assembly modes
    (:func:`closedchain.subchains.mode_products`), and those the cover has not passed yet
    are traced and carried the same way: random seeds reach few of the 4⁴ = 256 of
    Solo-12 on its feet.
    """
    fixed = dict(fixed or {})
    free = [j for j in mech.joints if j.nv == 1 and j.name not in fixed]
    slice_joint = next((j for j in free if j.actuated), free[0])
    grid = slice_grid(slice_joint, n_slices)
    held_v = np.array([slice_joint.idx_v])
    sysm = LoopSystem(mech, held_v, equations)
    cov = CoverBuilder(mech)
    nominal = assemble_nominal(mech).q
    name = slice_joint.name
    # per slice the nominal pose, then n_seeds random guesses (drawn slice after slice)
    R = mech.random_configurations(rng, n_slices * n_seeds).reshape(n_slices, n_seeds, -1)
    G = np.concatenate([np.broadcast_to(nominal, (n_slices, 1, mech.nq)), R], axis=1)
    guesses = set_joint(mech, G.reshape(-1, mech.nq), name, np.repeat(grid, n_seeds + 1))
    groups = np.repeat(np.arange(n_slices), n_seeds + 1).tolist()
    start = _assembled(mech, list(guesses), groups, fixed, name, limits, equations)
    bar = progress_bar(n_slices, "scan: slices", "slice", quiet=quiet)
    done = np.zeros(n_slices, dtype=bool)

    def carry(new: list[tuple[int, Curve]]) -> list[tuple[int, np.ndarray]]:
        for k, _ in new:
            if bar is not None and not done[k]:
                done[k] = True
                bar.update(1)
        return carried(mech, new, slice_joint, grid, fixed, limits, equations)

    cover_rounds(cov, mech, sysm, generic, start, h, limits, held_v, carry)
    # the products of the legs' assembly modes at the first seed of a few slices (sheets
    # no random seed met), traced where the cover has not passed yet and carried on
    firsts = dict(reversed(start))  # per slice, its first seed
    ks = sorted(firsts)
    more = _products(mech, rng, equations, fixed, [name],
                     limits, [(k, firsts[k]) for k in ks[::max(1, -(-len(ks) // PRODUCT_SLICES))]])
    if more:
        cover_rounds(cov, mech, sysm, generic, more, h, limits, held_v, carry)
    if bar is not None:
        bar.update(int((~done).sum()))
        bar.close()
    return cov, name


def carried(mech: Mechanism, new: Sequence[tuple[int, Curve]], slice_joint: JointInfo,
            grid: np.ndarray, fixed: Mapping[str, float], limits: Limits | None,
            equations: Equations | None, along: bool = False
            ) -> list[tuple[int, np.ndarray]]:
    """The seeds :func:`cover_slices` carries from a round's new curves ``(group, curve)``
    to the neighbouring held values ``grid[k ± 1]``: six samples a curve, the slice joint
    moved on or back (round the turn for a joint without limits), closed there.

    With ``along``, each sample first moves to the neighbouring value along its own sheet
    (the least move in the null space of the loops' and the holds' Jacobian that changes
    the slice joint by the step), so that the seed closes on that sheet where another
    crosses it nearby (:func:`cover_sheets_at`'s sheets; the joint moved alone, the
    nearest solution may lie on the other)."""
    n, name = len(grid), slice_joint.name
    gs, qs = [], []
    loops = LoopSystem(mech, None, equations) if along else None
    for k, c in new:
        Q = np.array(c.points[:: max(1, len(c.points) // 6)])
        N = _null_bases(loops, Q) if loops is not None else None
        # both ways: a sheet that a random seed first meets at slice k may reach back
        for k2 in (k - 1, k + 1):
            if not slice_joint.limited:  # the grid of a full turn: slice 0 follows the last
                k2 %= n
            if not 0 <= k2 < n or k2 == k:
                continue
            P = Q
            if loops is not None and N is not None:
                step = float(grid[k2] - grid[k])
                if not slice_joint.limited:
                    step = float(wrap_difference(np.array(step)))
                P = np.array([_along(loops, q, B, slice_joint.idx_v, step)
                              for q, B in zip(Q, N, strict=True)])
            qs += list(set_joint(mech, P, name, grid[k2]))
            gs += [k2] * len(P)
    return _assembled(mech, qs, gs, fixed, name, limits, equations)


def _sheets_near(loops: LoopSystem, Q: np.ndarray, most: int) -> int:
    """How many distinct tangent planes (null spaces of ``loops``' Jacobian, none within a
    principal angle of about 25° of another) the samples ``Q`` lie on, counted up to
    ``most``."""
    planes: list[np.ndarray] = []
    for B in _null_bases(loops, Q):
        if not any(P.shape == B.shape and np.linalg.svd(P.T @ B, compute_uv=False).min()
                   >= 0.9 for P in planes):
            planes.append(B)
            if len(planes) >= most:
                break
    return len(planes)


def _spaced(mech: Mechanism, Q: np.ndarray, radius: float) -> np.ndarray:
    """Indices of the rows of ``Q`` kept when each, in order, is kept unless it lies within
    ``radius`` of one kept before it (one distance pass a kept row)."""
    left = np.ones(len(Q), dtype=bool)
    kept: list[int] = []
    while left.any():
        i = int(np.argmax(left))
        kept.append(i)
        left &= mech.distances(Q[i], Q) > radius
    return np.array(kept, dtype=int)


def _lines_near(loops: LoopSystem, C: np.ndarray, curve: np.ndarray, near: np.ndarray,
                N: np.ndarray) -> int:
    """How many distinct lines (none within about 25° of another) the cover's curves run
    along at its samples ``C[near]`` (each sample's chord to its neighbour on its curve,
    ``curve`` the samples' curve ids, in ``loops``' tangent coordinates) within about 25°
    of span(``N``), counted up to its dimension."""
    if not len(near) or not N.shape[1]:
        return 0
    last = len(C) - 1
    nb = np.where((near < last) & (curve[np.minimum(near + 1, last)] == curve[near]),
                  near + 1, near - 1)
    ok = (nb >= 0) & (curve[np.maximum(nb, 0)] == curve[near])
    if not ok.any():
        return 0
    D = loops.diff_batch(C[near[ok]], C[nb[ok]])
    D /= np.maximum(np.linalg.norm(D, axis=1, keepdims=True), 1e-300)
    lines: list[np.ndarray] = []
    for b in D[np.linalg.norm(D @ N, axis=1) >= 0.9]:
        if not any(abs(float(a @ b)) >= 0.9 for a in lines):
            lines.append(b)
            if len(lines) >= N.shape[1]:
                break
    return len(lines)


def _null_bases(loops: LoopSystem, Q: np.ndarray, tol: float = DEFAULT_TOL
                ) -> list[np.ndarray]:
    """Per row of ``Q``, a basis ``(nv, k)`` of the null space of ``loops``' Jacobian
    (nondimensional tangent coordinates)."""
    _, J = loops.evaluate_batch(Q)
    _, s, vt = np.linalg.svd(J, full_matrices=True)
    return [V[r:].T for r, V in zip(linalg.rank(s, tol).tolist(), vt, strict=True)]


def _along(loops: LoopSystem, q: np.ndarray, N: np.ndarray, iv: int, step: float
           ) -> np.ndarray:
    """``q`` moved by the least step in span(``N``) that changes tangent coordinate ``iv``
    by ``step`` [rad or m] (q itself where the span cannot: a fold of the sheet)."""
    vs = loops.mech.v_scale[iv]
    row = N[iv]
    if float(row @ row) < 1e-12:
        return q
    return loops.retract_batch(q[None], (step * vs * (N @ row) / (row @ row))[None])[0]


#: Seeds a dimension of null(H) on the small sphere around a singular point.
SPHERE_PER_DIMENSION = 8
#: :func:`cover_sheets_at`: how far from a crossing of sheets its seeds start, and how far
#: apart the crossings it seeds at lie at least [h].
SHEET_SEED_RADIUS = 3.0
SHEET_SPACING = 6.0
#: :func:`cover_sheets_at`: a point whose slice joint lies this close to a held value
#: [rad or m] lies on that slice (refined points reach 1e-13).
ON_HELD_VALUE = 1e-9
#: ... and how many seeds a dimension of the slice's tangents it spreads there (two for a
#: line: both ways along it).
HELD_PER_DIMENSION = 4


def cover_sheets_at(cov: CoverBuilder, mech: Mechanism, generic: GenericRanks,
                    points: Sequence[np.ndarray], slice_joint: str, n_slices: int, h: float,
                    limits: Limits | None, fixed: Mapping[str, float],
                    equations: Equations | None, tol: float) -> int:
    """Mobility 2: seed the cover where sheets of the C-space (of the slice: the holds'
    equations with the loops') cross at ``points`` -- mobility 1's branch switching, for
    surfaces. A cover holds only the sheets its seeds met; where another crosses one it
    holds, the Jacobian of the loops and the holds loses rank. At each such point (at
    least :data:`SHEET_SPACING` · h apart): directions spread over that null space
    (:func:`sphere_spread`), :data:`SHEET_SEED_RADIUS` · h out, each closed at the two
    held values of the slice joint nearest the point, traced where not covered and carried
    to the neighbouring held values along its own sheet (:func:`carried`): a seed closes
    on the sheet nearest it, most of them on the one covered already, a few on the other.
    A point of ``points`` at a held value also seeds that slice, there and
    :data:`SHEET_SEED_RADIUS` · h out along the slice's tangents: a curve of the slice
    along which the slice joint stays constant is carried in from no other held value.

    Returns:
        How many curves were added.
    """
    j = mech.joint(slice_joint)
    grid = slice_grid(j, n_slices)
    col = mech.joint_names.index(slice_joint)
    Q = np.array(points).reshape(-1, mech.nq)
    # from each point's slice joint to each held value [rad or m]
    off = grid[None, :] - mech.coordinates(Q)[:, col, None]
    if not j.limited:
        off = wrap_difference(off)
    loops = LoopSystem(mech, None, equations)
    guesses: list[np.ndarray] = []
    groups: list[int] = []
    # where the null space of the loops' and holds' Jacobian exceeds the slice's 2
    # dimensions, sheets cross
    bases = _null_bases(loops, Q, tol)
    crossing = [i for i, N in enumerate(bases) if N.shape[1] > 2]
    # sheets cross along curves, a refined detection at every held value on one: a few
    # points of each suffice, the cover carries what they reach to the other held values
    C = cov.configs()
    if crossing:
        crossing = [crossing[i] for i in _spaced(mech, Q[crossing], SHEET_SPACING * h)]
    for i in crossing:
        q, N = Q[i], bases[i]
        # sheets of dimension 2 whose tangent planes span a null space of dimension k
        # (two crossing: 3): the cover passes there on k - 1 already
        most = N.shape[1] - 1
        if _sheets_near(loops, C[mech.within(q, C, 2 * h)[0]], most) >= most:
            continue
        dirs = sphere_spread(N.shape[1]) @ N.T
        G = loops.retract_batch(np.tile(q, (len(dirs), 1)), SHEET_SEED_RADIUS * h * dirs)
        for k in np.argsort(np.abs(off[i]), kind="stable")[:2].tolist():
            guesses += list(set_joint(mech, G, slice_joint, grid[k]))
            groups += [k] * len(G)
    held_v = np.array([j.idx_v])
    sysm = LoopSystem(mech, held_v, equations)
    # a point at a held value lies on that slice, where the slice may have a curve the
    # cover misses: one along which the slice joint stays constant, which no neighbouring
    # held value carries into and few random seeds reach (the equal-link planar 6R's
    # folded circle at j1 = 0). Its seeds: the point, and 3h out along the slice's own
    # tangents there (a detection's refinement lands where that curve crosses a covered
    # one, within the covered one's reach); cover_rounds skips those covered
    rows, ks = np.nonzero(np.abs(off) < ON_HELD_VALUE)
    # (points along one curve at a held value -- a flat parallelogram's, where the loops'
    # first order alone has a second tangent -- are candidates all along it: a few of each
    # held value suffice)
    held: list[tuple[int, int]] = []
    for k in np.unique(ks).tolist():
        at = rows[ks == k]
        held += [(int(at[i]), k) for i in _spaced(mech, Q[at], SHEET_SPACING * h).tolist()]
    G_of, curve_of = cov.groups(), np.array(cov.curve, dtype=int)
    slice_bases = _null_bases(sysm, Q[[i for i, _ in held]], tol) if held else []
    for (i, k), Ns in zip(held, slice_bases, strict=True):  # Ns: the slice's tangents there
        # (most such points are a detection refined along a covered curve, or a crossing
        # of covered curves: the cover passes there on every tangent line the slice has)
        in_k = np.flatnonzero(G_of == k)
        near = in_k[mech.within(Q[i], C[in_k], 2 * h)[0]] if len(in_k) else in_k
        if _lines_near(sysm, C, curve_of, near, Ns) >= Ns.shape[1]:
            continue
        guesses.append(Q[i])
        groups.append(k)
        if Ns.shape[1]:
            spread = np.array([[1.0], [-1.0]]) if Ns.shape[1] == 1 \
                else sphere_spread(Ns.shape[1], HELD_PER_DIMENSION)
            G = sysm.retract_batch(np.tile(Q[i], (len(spread), 1)),
                                   SHEET_SEED_RADIUS * h * spread @ Ns.T)
            guesses += list(G)
            groups += [k] * len(G)
    if not guesses:
        return 0
    before = cov.n_curves
    cover_rounds(cov, mech, sysm, generic,
                 _assembled(mech, guesses, groups, fixed, slice_joint, limits, equations),
                 h, limits, held_v,
                 lambda new: carried(mech, new, j, grid, fixed, limits, equations, along=True))
    return cov.n_curves - before


def slice_grid(joint: JointInfo, n_slices: int) -> np.ndarray:
    """The values [rad or m] at which :func:`cover_slices` holds its slice joint: from bound
    to bound, or a full turn (without its end) for a joint without limits; the cover's
    group k is value k."""
    if joint.limited:
        return np.linspace(joint.lower, joint.upper, n_slices)
    return np.linspace(-math.pi, math.pi, n_slices, endpoint=False)


def _assembled(mech: Mechanism, guesses: list[np.ndarray], groups: list[int],
               fixed: Mapping[str, float], slice_joint: str, limits: Limits | None,
               equations: Equations | None) -> list[tuple[int, np.ndarray]]:
    """The guesses assembled with ``fixed`` and the slice joint held, with their groups."""
    Q, ok = assemble_guesses(mech, guesses, fixed, [slice_joint], limits, equations)
    return [(groups[i], Q[i]) for i in np.flatnonzero(ok).tolist()]


def cover_samples(mech: Mechanism, rng: np.random.Generator, n: int, limits: Limits | None,
                  mobility: int) -> CoverBuilder:
    """Mobility ≥ 3: ``n`` random guesses (and the nominal pose) projected onto the loops."""
    cov = CoverBuilder(mech)
    for q in seeds(mech, rng, n, None, [mech.nominal()], limits):
        cov.add(np.array([q]), np.zeros((1, mech.nv, mobility)), False)
    return cov


def add_bifurcation_branches(cov: CoverBuilder, mech: Mechanism, generic: GenericRanks,
                             points: Sequence[np.ndarray], h: float, limits: Limits | None,
                             tol: float, P: np.ndarray) -> int:
    """Mobility 1: trace the other branches through refined C-space singular points.

    Each branch leaves along a ray of the tangent cone (the second-order condition,
    :func:`closedchain.singular.tangent_cone`). Where null(H) is a plane and the cone two
    distinct lines, two branches cross there and those four rays are all of them (a third
    branch would be a third zero line of the binary quadratic form, which then vanishes:
    a degenerate cone). Elsewhere -- a degenerate cone (a higher-order point), a larger
    null space, a cone that misses a branch -- seeds on a small sphere around the point in
    null(H), projected onto the loops, find them. A seed whose point is already covered is
    on a branch known already.

    Returns:
        How many curves were added.
    """
    sysm = LoopSystem(mech)
    before = cov.n_curves
    starts, origin = [], []
    for qs in points:
        cone = tangent_cone(mech, qs, generic, P, tol=tol)
        sphere = sphere_directions(mech, qs, generic, tol)
        s0 = [mech.integrate(qs, 2 * h * v / mech.v_scale) for v in cone]
        # (2 * SPHERE_PER_DIMENSION directions: null(H) is a plane; 4 rays: two lines)
        if not (len(sphere) == 2 * SPHERE_PER_DIMENSION and len(cone) == 4):
            s0 += [mech.integrate(qs, 3 * h * v / mech.v_scale) for v in sphere]
        starts += s0
        origin += [qs] * len(s0)
    if not starts:
        return 0
    Qn, _, ok = newton_batch(sysm, np.array(starts))
    ok &= mech.row_distances(np.array(origin), Qn) >= 0.5 * h  # not back at the point itself
    lim = on_rows(limits)
    if lim is not None and ok.any():
        ok[ok] = lim(Qn[ok])
    cover_rounds(cov, mech, sysm, generic, [(0, q) for q in Qn[ok]], h, limits, None,
                 radius=1.0)
    return cov.n_curves - before


def sphere_directions(mech: Mechanism, q: np.ndarray, generic: GenericRanks, tol: float,
                      per_dimension: int = SPHERE_PER_DIMENSION) -> list[np.ndarray]:
    """Unit directions (nondimensional) spread over the unit sphere of null(H(q)) at a
    singular point: ``per_dimension`` per dimension of null(H), deterministic."""
    H = kinematics_batch(mech, q[None], scaled=True).H[0]
    _, s, vt = np.linalg.svd(H, full_matrices=True)
    rank = int(linalg.rank(s[None], tol)[0])
    N = vt[rank:].T
    k = N.shape[1]
    if k <= generic.mobility:
        return []
    return [N @ x for x in sphere_spread(k, per_dimension)]


def sphere_spread(k: int, per_dimension: int = SPHERE_PER_DIMENSION) -> np.ndarray:
    """``per_dimension`` · k unit vectors spread over the unit sphere of R^k, deterministic:
    evenly round the circle for k = 2, else normal draws from a fixed seed, normalised
    (coefficients on a null space's basis: :func:`sphere_directions`,
    :func:`cover_sheets_at`)."""
    n = per_dimension * k
    if k == 2:
        a = np.linspace(0, 2 * math.pi, n, endpoint=False)
        return np.column_stack([np.cos(a), np.sin(a)])
    A = np.random.default_rng(0).normal(size=(n, k))
    A /= np.linalg.norm(A, axis=1, keepdims=True)
    return A


def branches_through(cov: CoverBuilder, mech: Mechanism, q: np.ndarray, radius: float
                     ) -> int:
    """How many traced branches pass within ``radius`` of ``q``: the distinct tangent lines
    (directions up to sign) of the cover samples there (mobility 1)."""
    if not cov.q:
        return 0
    near = np.nonzero(mech.within(q, cov.configs(), radius)[0])[0]
    lines: list[np.ndarray] = []
    for i in near.tolist():
        t = cov.frames[i][:, 0]
        if not any(abs(float(t @ u)) > 0.9 for u in lines):
            lines.append(t)
    return len(lines)
