"""The joint-limit boundaries of a mobility-2 cover, and the singular sets they cross.

A mobility-2 cover (:func:`closedchain.scan.cover.cover_slices`) holds one joint on a grid.
A singular arc that lies between two consecutive held values and ends at joint limits at
both ends is crossed by no cover curve (the Delta at z = -0.3 m with its arms folded
inwards: end-effector arcs over which a1 moves by 0.015 or 0.002 rad against the grid's
0.13 rad). Such an arc ends on the boundary curves where a limited joint sits at its
limit: the C-space with that joint held at its bound, a curve in the surface. Every cover
curve that ends at a limit ends on one, so they are traced from those ends (each joint's
two bounds one system), and the singular sets are detected along them as along the cover
(:func:`boundary_detections`); each detection is refined with the joint still at its bound,
so that it lands on the arc's end inside the limits.

A boundary no cover curve ends on can still meet one that is traced, at a *corner*, where a
second joint reaches its bound. Boundaries are therefore traced from the corners of those
traced before too, for :data:`CORNER_ROUNDS` rounds (the Delta at z = -0.39045 m: an
actuator arc over which a2 turns by 0.8 rad with a1 = a3 still, both its ends on s1x's lower
bound: without the corners its crossing at a2 = 1.98653 lay 11.3 h from every actuator
branch at the default resolution, 2.73 h at 16).

The boundaries also complete the cover (:func:`complete_cover`): where one crosses a held
value of the slice joint, a curve of that slice ends at the bound, and a piece of a slice
cut off by the limits that no seed met shows there as a crossing no cover curve reaches.
Those pieces are traced before the detection (the Delta at z = -0.3 m, resolution 16: 9 of
219 random assemblies at held values lay 2.8-7.0 h from the cover without them).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from ..angles import wrap_difference
from ..classify import GenericRanks
from ..continuation import Equations, LoopSystem
from ..holds import Hold, HoldEquations
from ..mechanism import Mechanism
from .cover import (
    CoverBuilder,
    Limits,
    add_curves,
    assemble_guesses,
    cover_rounds,
    set_joint,
    slice_grid,
    trace_seeds,
)
from .detect import ON_CURVE, candidates, polyline_distances, refine_all, sigmas_and_jacobians
from .results import SingularBranch

#: A cover curve's end lies on a bound when the joint is within this many steps h of it.
AT_BOUND = 0.05
#: How far past its bound [rad, m] a joint may be on a boundary: round-off. Where two
#: joints reach their bounds together (a Delta parallelogram's two rods, parallel in the
#: level platform's modes) the one not held lands a hair past its bound, and with no
#: margin that boundary ended where it began.
BOUND_MARGIN = 1e-9
#: Rounds of boundaries traced from the corners of the boundaries traced before them.
CORNER_ROUNDS = 4
#: Rounds of the cover completed from its boundaries' crossings of the held values, and
#: boundaries traced from the new curves' ends.
COVER_ROUNDS = 4


def limit_ends(mech: Mechanism, cov: CoverBuilder, h: float, start: int = 0
               ) -> dict[tuple[str, int], np.ndarray]:
    """The open cover curves' end samples that lie on a joint's bound, by (joint, bound:
    0 lower, 1 upper): rows ``(k, nq)``; of the curves from sample ``start`` on (a curve
    starts there)."""
    if len(cov.q) <= start:
        return {}
    curve = np.array(cov.curve[start:])
    Q = np.array(cov.q[start:])
    last = np.flatnonzero(np.diff(curve, append=-1) != 0)
    first = np.flatnonzero(np.diff(curve, prepend=-1) != 0)
    ends = np.unique(np.concatenate([first, last]))
    ends = ends[[not cov.closed.get(int(c), False) for c in curve[ends]]]
    E = Q[ends]
    out: dict[tuple[str, int], np.ndarray] = {}
    for j in mech.joints:
        if j.nv != 1 or not j.limited:
            continue
        x = E[:, j.idx_q]
        scale = mech.v_scale[j.idx_v]  # nondimensional, as the step h
        for b, bound in enumerate((j.lower, j.upper)):
            on = np.abs(x - bound) * scale < AT_BOUND * h
            if on.any():
                out[(j.name, b)] = E[on]
    return out


#: Seeds of one joint's boundary: (its bound: 0 lower, 1 upper; configurations ``(k, nq)``
#: near it; other joints held with it while they assemble -- a corner's other joint).
_Seeds = list[tuple[int, np.ndarray, dict[str, float]]]


def trace_boundaries(mech: Mechanism, generic: GenericRanks, cov: CoverBuilder, h: float,
                     limits: Limits, fixed: Mapping[str, float], equations: Equations | None,
                     *, start: int = 0, out: dict[str, CoverBuilder] | None = None
                     ) -> dict[str, CoverBuilder]:
    """The limit boundaries that the cover's curves end on, and those their corners reach,
    traced: by joint, its curves (group 0 at its lower bound, 1 at its upper) with their
    tangent frames, as the cover's (:func:`closedchain.scan.cover.add_curves`).

    Args:
        mech: The mechanism.
        generic: Its generic ranks.
        cov: The cover (mobility 2 or a slice of mobility 2).
        h: Continuation step (nondimensional).
        limits: The joint limits.
        fixed: The slice's joint holds ``{name: value}`` [rad, m].
        equations: The slice's hold equations (``None``: none).
        start: Only the ends of the cover's curves from this sample on.
        out: Boundaries traced already, extended here (their curves' seeds skipped).
    """
    todo: dict[str, _Seeds] = {}
    for (name, b), E in limit_ends(mech, cov, h, start).items():
        todo.setdefault(name, []).append((b, E, {}))
    out = {} if out is None else out
    for _ in range(1 + CORNER_ROUNDS):
        corners: dict[str, _Seeds] = {}
        for name, parts in todo.items():
            bcov = out.get(name) or CoverBuilder(mech)
            before = len(bcov.q)
            _trace_boundary(mech, generic, bcov, name, parts, h, limits, fixed, equations)
            if not bcov.q:
                continue
            out[name] = bcov
            j = mech.joint(name)
            for (other, b), E in limit_ends(mech, bcov, h, before).items():
                if other == name:
                    continue
                at_upper = np.abs(E[:, j.idx_q] - j.upper) < np.abs(E[:, j.idx_q] - j.lower)
                for up in (False, True):
                    if (at_upper == up).any():
                        corners.setdefault(other, []).append(
                            (b, E[at_upper == up], {name: j.upper if up else j.lower}))
        if not corners:
            break
        todo = corners
    return out


def _trace_boundary(mech: Mechanism, generic: GenericRanks, bcov: CoverBuilder, name: str,
                    parts: _Seeds, h: float, limits: Limits, fixed: Mapping[str, float],
                    equations: Equations | None) -> None:
    """Trace joint ``name``'s boundary from the seeds ``parts`` into ``bcov`` (its curves so
    far: seeds within ``ON_CURVE`` · h of one are on it already)."""
    j = mech.joint(name)
    bounds = (j.lower, j.upper)
    seeds, groups = [], []
    for b, E, also in parts:
        Q, ok = assemble_guesses(mech, E, {**fixed, **also, name: bounds[b]}, [], limits,
                                 equations)
        Q = Q[ok]
        if bcov.q and len(Q):
            C, curve = np.array(bcov.q), np.array(bcov.curve)
            d = polyline_distances(mech, Q, [(C[curve == c], bcov.closed.get(int(c), False))
                                             for c in np.unique(curve)], ON_CURVE * h)
            Q = Q[d > ON_CURVE * h]
        seeds += list(Q)
        groups += [b] * len(Q)
    if not seeds:
        return
    held_v = np.array([j.idx_v])
    sysm = LoopSystem(mech, held_v, equations)
    new = [(int(groups[lk.seeds[0]]), lk.curve)
           for lk in trace_seeds(sysm, np.array(seeds), np.array(groups), h, limits)]
    add_curves(bcov, mech, sysm, new, held_v, generic)


def complete_cover(mech: Mechanism, generic: GenericRanks, cov: CoverBuilder,
                   slice_joint: str, n_slices: int, h: float, limits: Limits,
                   fixed: Mapping[str, float], equations: Equations | None
                   ) -> dict[str, CoverBuilder]:
    """The limit boundaries of a mobility-2 cover (:func:`trace_boundaries`), and the cover
    completed from them: where a boundary crosses a held value of the slice joint, a curve
    of that slice ends at the bound; one no cover curve reaches (a piece of the slice cut
    off by limits, which no seed met and no neighbouring slice carried into) is traced
    from there, and the boundaries its ends lead to are traced in turn, for at most
    :data:`COVER_ROUNDS` rounds.

    Args:
        mech: The mechanism.
        generic: Its generic ranks.
        cov: The cover of :func:`closedchain.scan.cover.cover_slices`, extended here.
        slice_joint: Its slice joint.
        n_slices: Its number of held values (:func:`closedchain.scan.cover.slice_grid`).
        h: Continuation step (nondimensional).
        limits: The joint limits, a bound's round-off allowed (:data:`BOUND_MARGIN`).
        fixed: The slice's joint holds ``{name: value}`` [rad, m].
        equations: The slice's hold equations (``None``: none).

    Returns:
        The boundaries, by joint, as :func:`trace_boundaries` gives them.
    """
    j = mech.joint(slice_joint)
    grid = slice_grid(j, n_slices)
    held_v = np.array([j.idx_v])
    sysm = LoopSystem(mech, held_v, equations)
    bounds: dict[str, CoverBuilder] = {}
    start = 0
    for _ in range(COVER_ROUNDS):
        since = {name: len(b.q) for name, b in bounds.items()}
        trace_boundaries(mech, generic, cov, h, limits, fixed, equations, start=start,
                         out=bounds)
        seeds = held_crossings(mech, bounds, since, slice_joint, grid, limits, fixed,
                               equations)
        start = len(cov.q)
        cover_rounds(cov, mech, sysm, generic, seeds, h, limits, held_v)
        if len(cov.q) == start:
            break
    return bounds


def held_crossings(mech: Mechanism, bounds: Mapping[str, CoverBuilder],
                   since: Mapping[str, int], slice_joint: str, grid: np.ndarray,
                   limits: Limits, fixed: Mapping[str, float], equations: Equations | None
                   ) -> list[tuple[int, np.ndarray]]:
    """Where the boundaries' curves (from sample ``since[joint]`` on) cross a held value
    ``grid[k]`` of the slice joint: ``(k, configuration)``, closed with the slice joint
    there and the boundary's joint at its bound (the sample nearer the value the guess)."""
    col = mech.joint_names.index(slice_joint)
    turns = not mech.joint(slice_joint).limited  # a full turn: held values modulo 2π
    out: list[tuple[int, np.ndarray]] = []
    for name, bcov in bounds.items():
        first = since.get(name, 0)
        if len(bcov.q) - first < 2:
            continue
        Q = np.array(bcov.q[first:])
        a = mech.coordinates(Q)[:, col]
        curve, group = np.array(bcov.curve[first:]), bcov.groups()[first:]
        pair = np.flatnonzero(curve[:-1] == curve[1:])
        step = a[pair + 1] - a[pair]
        off = grid - a[pair, None]  # from each pair's first sample to each held value
        if turns:
            step, off = wrap_difference(step), wrap_difference(off)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = off / step[:, None]  # where along the pair: a crossing in (0, 1)
        i, k = np.nonzero((t > 0) & (t < 1))
        if not len(i):
            continue
        p = pair[i]
        near = np.where(t[i, k] <= 0.5, p, p + 1)
        G = set_joint(mech, Q[near], slice_joint, grid[k])
        j = mech.joint(name)
        for b, bound in enumerate((j.lower, j.upper)):
            on = group[near] == b
            if on.any():
                X, ok = assemble_guesses(mech, G[on], {**fixed, name: bound}, [slice_joint],
                                         limits, equations)
                out += [(int(kk), x) for kk, x in zip(k[on][ok], X[ok], strict=True)]
    return out


def boundary_detections(mech: Mechanism, generic: GenericRanks,
                        boundaries: Mapping[str, CoverBuilder], h: float, P: np.ndarray,
                        hold: Sequence[Hold]) -> list[tuple[str, np.ndarray]]:
    """The singular sets' crossings of the limit ``boundaries``
    (:func:`complete_cover`), refined: ``(type, configuration)`` as
    :func:`closedchain.scan.detect.refine_all` gives them, each with its joint exactly at
    its bound. ``h``: the continuation step; ``P``: the generic row-space basis of H;
    ``hold``: the slice's holds, to which each boundary's joint hold is added for the
    refinement.
    """
    out: list[tuple[str, np.ndarray]] = []
    for name, bcov in boundaries.items():
        j = mech.joint(name)
        bounds = (j.lower, j.upper)
        Q = np.array(bcov.q)
        curve, group = np.array(bcov.curve), bcov.groups()
        sig, _ = sigmas_and_jacobians(mech, generic, Q, np.array(bcov.frames),
                                      bcov.kinematics(), bcov.sigma_h())
        cands = candidates(sig, curve, bcov.closed)
        for b in (0, 1):
            mine = [c for c in cands if group[c[1]] == b]
            if not mine:
                continue
            at = HoldEquations(mech, (*hold, Hold(name, float(bounds[b]), "joint")))
            for kind, q in refine_all(mech, generic, mine, Q, sig, P, 2 * h, at,
                                      (curve, group)):
                q = q.copy()
                q[j.idx_q] = bounds[b]  # on the bound to round-off: exactly on it
                out.append((kind, q))
    return out


def new_arcs(mech: Mechanism, branches: Sequence[SingularBranch], first: int, h: float
             ) -> list[SingularBranch]:
    """``branches`` without the repeats between those before index ``first`` (the cover's)
    and those from it on (the boundaries'): a boundary branch that adds fewer than two
    samples farther than ``ON_CURVE`` · h from every branch of its type kept before it,
    then a cover branch that adds fewer than two beyond the boundary branches kept. A
    branch whose tracing stopped short of a bound (where its step fell below h/64) is met
    again from the bound and traced again: the same arc but for its last stretch to the
    bound (the boundary's repeat goes), or the whole arc (the cover's part goes)."""
    def repeats(b: SingularBranch, others: Sequence[SingularBranch]) -> bool:
        d = polyline_distances(mech, b.q, [(k.q, k.closed) for k in others
                                           if k.traced == b.traced], ON_CURVE * h)
        return int((d > ON_CURVE * h).sum()) < 2

    kept = list(branches[:first])
    for b in branches[first:]:
        if not repeats(b, kept):
            kept.append(b)
    added = kept[first:]
    return [b for b in kept[:first] if not repeats(b, added)] + added
