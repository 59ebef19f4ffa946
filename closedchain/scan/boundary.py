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
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from ..classify import GenericRanks
from ..continuation import Equations, LoopSystem
from ..holds import Hold, HoldEquations
from ..mechanism import Mechanism
from .cover import CoverBuilder, Limits, add_curves, assemble_guesses, trace_seeds
from .detect import ON_CURVE, candidates, curve_distances, refine_all, sigmas_and_jacobians
from .results import SingularBranch

#: A cover curve's end lies on a bound when the joint is within this many steps h of it.
AT_BOUND = 0.05
#: How far past its bound [rad, m] a joint may be on a boundary: round-off. Where two
#: joints reach their bounds together (a Delta parallelogram's two rods, parallel in the
#: level platform's modes) the one not held lands a hair past its bound, and with no
#: margin that boundary ended where it began.
BOUND_MARGIN = 1e-9


def limit_ends(mech: Mechanism, cov: CoverBuilder, h: float
               ) -> dict[tuple[str, int], np.ndarray]:
    """The open cover curves' end samples that lie on a joint's bound, by (joint, bound:
    0 lower, 1 upper): rows ``(k, nq)``."""
    if not cov.q:
        return {}
    curve = np.array(cov.curve)
    Q = np.array(cov.q)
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


def trace_boundaries(mech: Mechanism, generic: GenericRanks, cov: CoverBuilder, h: float,
                     limits: Limits, fixed: Mapping[str, float], equations: Equations | None
                     ) -> dict[str, CoverBuilder]:
    """The limit boundaries that the cover's curves end on, traced: by joint, its curves
    (group 0 at its lower bound, 1 at its upper) with their tangent frames, as the
    cover's (:func:`closedchain.scan.cover.add_curves`).

    Args:
        mech: The mechanism.
        generic: Its generic ranks.
        cov: The cover (mobility 2 or a slice of mobility 2).
        h: Continuation step (nondimensional).
        limits: The joint limits.
        fixed: The slice's joint holds ``{name: value}`` [rad, m].
        equations: The slice's hold equations (``None``: none).
    """
    by_joint: dict[str, list[tuple[int, np.ndarray]]] = {}
    for (name, b), E in limit_ends(mech, cov, h).items():
        by_joint.setdefault(name, []).append((b, E))
    out: dict[str, CoverBuilder] = {}
    for name, parts in by_joint.items():
        j = mech.joint(name)
        bounds = (j.lower, j.upper)
        seeds, groups = [], []
        for b, E in parts:
            Q, ok = assemble_guesses(mech, E, {**fixed, name: bounds[b]}, [], limits,
                                     equations)
            seeds += list(Q[ok])
            groups += [b] * int(ok.sum())
        if not seeds:
            continue
        held_v = np.array([j.idx_v])
        sysm = LoopSystem(mech, held_v, equations)
        bcov = CoverBuilder(mech)
        new = [(int(groups[lk.seeds[0]]), lk.curve)
               for lk in trace_seeds(sysm, np.array(seeds), np.array(groups), h, limits)]
        add_curves(bcov, mech, sysm, new, held_v, generic)
        if bcov.q:
            out[name] = bcov
    return out


def boundary_detections(mech: Mechanism, generic: GenericRanks, cov: CoverBuilder,
                        h: float, limits: Limits, P: np.ndarray,
                        fixed: Mapping[str, float], hold: Sequence[Hold],
                        equations: Equations | None
                        ) -> list[tuple[str, np.ndarray]]:
    """The singular sets' crossings of the limit boundaries (:func:`trace_boundaries`),
    refined: ``(type, configuration)`` as :func:`closedchain.scan.detect.refine_all` gives
    them, each with its joint exactly at its bound. The arguments are
    :func:`trace_boundaries`', with ``P`` (the generic row-space basis of H) and ``hold``
    (the slice's holds, to which each boundary's joint hold is added for the refinement).
    """
    out: list[tuple[str, np.ndarray]] = []
    for name, bcov in trace_boundaries(mech, generic, cov, h, limits, fixed,
                                       equations).items():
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
    """``branches`` without those from index ``first`` on (the boundaries' branches) that
    add fewer than two samples farther than ``ON_CURVE`` · h from every branch of their
    type kept before them: a branch whose tracing stopped short of a bound (where its step
    fell below h/64) is met again from the bound and traced again, the same arc but for
    its last stretch to the bound."""
    kept = list(branches[:first])
    for b in branches[first:]:
        d = np.full(len(b.q), np.inf)
        for k in kept:
            if k.traced == b.traced:
                d = np.minimum(d, curve_distances(mech, b.q, k.q, k.closed))
        if int((d > ON_CURVE * h).sum()) >= 2:
            kept.append(b)
    return kept
