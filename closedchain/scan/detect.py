"""Detection and refinement: every singular set met by the cover.

Along every traced curve: sign changes of det(S_a T) and det(J_e T) (the tangent frame T is
oriented continuously along the curve) and local minima of every σ_min
(:func:`candidates`). Each detection is refined onto the singular set with an extended
system (:mod:`closedchain.singular`, :func:`refine_all`) and kept only if the core
classifier confirms it. For mobility 2 the singular curves are then traced themselves
(continuation of the extended system, all of a type's at once), so every branch sample lies
on the singular set to round-off; degenerate actuator singularities are traced as the
self-motion curves they are.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import numpy as np

from .. import linalg
from ..angles import wrap_angle
from ..arrays import PAIR_BLOCK
from ..classify import (
    GOSSELIN_ANGELES,
    TYPES,
    Classification,
    GenericRanks,
    classify_arrays,
    classify_batch,
)
from ..constraints import Kinematics, kinematics_batch
from ..continuation import (
    Curve,
    Equations,
    newton,
    newton_batch,
    on_rows,
    tangent,
    trace_linked,
    trace_many,
)
from ..curves import curve_order
from ..holds import HoldEquations
from ..mechanism import Mechanism
from ..singular import ExtendedSystem
from .cover import Limits
from .results import ScanResult, SingularBranch, SingularPoint

#: σ below this (relative) at a local minimum along a curve is worth refining.
MINIMUM_THRESHOLD = 0.08
#: A refinement is kept within this joint distance (nondimensional) of its detection, and
#: given up once its Newton iterates wander farther than REFINE_REACH.
REFINE_RADIUS = 0.5
REFINE_REACH = 3.0
#: A cover curve on which a σ_min stays below the rank tolerance for this many consecutive
#: samples holds a singular *branch* of that type, not isolated points.
MIN_RUN = 3


def sigmas(mech: Mechanism, generic: GenericRanks, Q: np.ndarray, T: np.ndarray | None
            ) -> dict[str, np.ndarray]:
    """σ_min (relative) of H, S_a T and J_e T, and signed determinants where square."""
    return sigmas_and_jacobians(mech, generic, Q, T)[0]


def sigmas_and_jacobians(mech: Mechanism, generic: GenericRanks, Q: np.ndarray,
                         T: np.ndarray | None, kin: Kinematics | None = None,
                         sigma_h: np.ndarray | None = None
                         ) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """:func:`sigmas`, and the nondimensional constraint Jacobians H at the samples, shape
    ``(N, nr, nv)`` (for the aspect graph: the kinematics once; ``kin``: the samples'
    nondimensional kinematics if the cover has them already, ``sigma_h`` the singular
    values of their H)."""
    k = kin if kin is not None and len(kin.H) == len(Q) else kinematics_batch(mech, Q,
                                                                            scaled=True)
    sH = sigma_h if sigma_h is not None and k is kin and len(sigma_h) == len(Q) else \
        np.linalg.svd(k.H, compute_uv=False)
    rg = generic.constraint
    out: dict[str, np.ndarray] = {
        "configuration_space": linalg.relative_sigma(sH, rg) if rg else np.ones(len(Q))}
    if T is None:
        T = linalg.null_bases(k.H, rg)
    m = T.shape[2]
    if len(mech.actuated_v):
        A = T[:, mech.actuated_v, :]
        sA = linalg.singular_values(A)
        kf = m if len(mech.actuated_v) >= m else len(mech.actuated_v)
        out["actuator"] = linalg.relative_sigma(sA, kf, 1.0)
        if A.shape[1] == m:
            out["actuator_det"] = np.linalg.det(A)
    if mech.ee_frame_id is not None and generic.end_effector:
        B = k.J_e @ T
        sE = linalg.singular_values(B)
        re = generic.end_effector
        out["end_effector"] = linalg.relative_sigma(sE, re, linalg.top_singular_value(k.J_e))
        if B.shape[1] == B.shape[2] == re:
            out["end_effector_det"] = np.linalg.det(B)
        if len(mech.actuated_v) >= m:
            square = "actuator_det" in out and "end_effector_det" in out
            out["manipulability"] = linalg.manipulability_volume(
                A, B, re, sigma_a=sA,
                dets=(out["actuator_det"], out["end_effector_det"]) if square else None)
    return out, k.H


def candidates(sig: dict[str, np.ndarray], curve_ids: np.ndarray, closed: dict[int, bool]
                ) -> list[tuple[str, int]]:
    """(kind, sample index) of sign changes and small local minima along each curve, by
    curve (ascending id), then type, minima before sign changes, in sample order.

    A minimum is a sample with σ below :data:`MINIMUM_THRESHOLD` and no larger than its
    neighbours along the curve (an open curve's end: smaller than its one neighbour); a
    sign change of the determinant between two neighbours gives the one nearer zero. A
    closed curve's last and first samples are neighbours. All curves at once: each sample's
    neighbours are found on the samples ordered by curve (:func:`closedchain.curves.
    curve_order`; curves of fewer than two samples have none)."""
    n = len(curve_ids)
    if n < 2:
        return []
    co = curve_order(curve_ids)
    order = co.order
    seg = np.repeat(np.arange(len(co.start)), co.length)
    pos = np.arange(n)
    first, last = co.start[seg], co.last[seg]
    prv, nxt = np.where(pos == first, last, pos - 1), np.where(pos == last, first, pos + 1)
    wrap = np.array([bool(closed.get(int(cid), False)) for cid in co.ids.tolist()])[seg]
    two = co.length[seg] >= 2
    head, tail = ~wrap & (pos == first) & two, ~wrap & (pos == last) & two
    keys: list[np.ndarray] = []  # (curve, type, part, position) of each detection
    rows: list[np.ndarray] = []
    for r, kind in enumerate(TYPES):
        if kind not in sig:
            continue
        sv = np.asarray(sig[kind])[order]
        mins = (sv <= sv[prv]) & (sv <= sv[nxt]) & (sv < MINIMUM_THRESHOLD)
        mins[head] = sv[head] < np.fmin(MINIMUM_THRESHOLD, sv[nxt[head]])
        mins[tail] = sv[tail] < np.fmin(MINIMUM_THRESHOLD, sv[prv[tail]])
        i = np.flatnonzero(mins & two)
        keys.append(np.stack([seg[i], np.full(len(i), r), np.zeros(len(i), int), i]))
        rows.append(order[i])
        det = sig.get(kind.replace("_space", "") + "_det") if kind != \
            "configuration_space" else None
        if det is not None:
            d = np.asarray(det)[order]
            nd = d[nxt]
            ch = (np.sign(d) != np.sign(nd)) & two
            ch[tail] = False
            i = np.flatnonzero(ch)
            j = np.where(np.abs(d[i]) <= np.abs(nd[i]), i, nxt[i])
            keys.append(np.stack([seg[i], np.full(len(i), r), np.ones(len(i), int), i]))
            rows.append(order[j])
    if not keys:
        return []
    K, R = np.concatenate(keys, axis=1), np.concatenate(rows)
    by = np.lexsort(K[::-1])
    kinds = [TYPES[r] for r in K[1, by].tolist()]
    return list(zip(kinds, R[by].tolist(), strict=True))


def refine_batch(mech: Mechanism, generic: GenericRanks, kind: str, Q: np.ndarray,
                 P: np.ndarray, holds: Equations | None = None) -> list[np.ndarray | None]:
    """Refine each row of ``Q`` onto the singular set of ``kind`` (within the slice of
    ``holds``), all in one batched Newton on the extended system; ``None`` where it does not
    converge, or converges farther than :data:`REFINE_RADIUS` away (somewhere else
    entirely)."""
    if not len(Q):
        return []
    system = ExtendedSystem(mech, kind, generic, P, holds)
    # a row that wanders past REFINE_REACH is given up (it would have to come back within
    # REFINE_RADIUS; across the shipped models' snapshots kept ones went out as far as
    # 2.49 from their start, 2026-12-25: a smaller reach would drop some)
    Z, _, ok = newton_batch(system, system.start_batch(Q), tol=1e-13, max_iter=40,
                            reach=REFINE_REACH, stall=True)
    qz = system.config_batch(Z)
    ok &= mech.row_distances(Q, qz) <= REFINE_RADIUS  # else converged somewhere else
    return [qz[i] if ok[i] else None for i in range(len(Q))]


def refine_all(mech: Mechanism, generic: GenericRanks, cands: list[tuple[str, int]],
               Q: np.ndarray, sig: dict[str, np.ndarray], P: np.ndarray, radius: float,
               holds: Equations | None = None,
               curves: tuple[np.ndarray, np.ndarray] | None = None
               ) -> list[tuple[str, np.ndarray]]:
    """Refine detections (``(type, sample index)`` into ``Q``) onto their singular sets:
    ``(type, refined configuration)``, by type in :data:`~closedchain.classify.TYPES`
    order, then smallest σ first, each new to 1e-6 among its type's.

    A detection whose sample lies within ``radius`` of the sample of one refined before it
    is the same crossing seen from a neighbouring sample and is passed over -- unless
    ``curves`` (each sample's cover curve and group, the slice it lies in) puts the two on
    different curves of one slice: those are different sheets, or different stretches of
    one, and cross the singular set at different points however close (Solo-12's knees
    near straight, at a coarse resolution). Only the detections these rules leave are
    refined (in one batched Newton, :func:`refine_batch`: about a third of them on a 3-RPR
    slice); where one fails, the next round refines those it no longer passes over.
    """
    out: list[tuple[str, np.ndarray]] = []
    for kind in TYPES:  # the types are independent: their seeds and results apart
        order = sorted((c for c in set(cands) if c[0] == kind), key=lambda c: sig[kind][c[1]])
        if not order:
            continue
        rows = [i for _, i in order]
        near = mech.within(Q[rows], Q[rows], radius)  # samples of one crossing
        if curves is not None:  # ... but never two curves of one slice
            c, g = (np.asarray(x)[rows] for x in curves)
            near &= (c[:, None] == c[None, :]) | (g[:, None] != g[None, :])
        refined: list[np.ndarray | None] = [None] * len(rows)
        tried = np.zeros(len(rows), dtype=bool)
        while True:
            taken = _taken(near, refined, tried)
            todo = [k for k in taken if not tried[k]]
            if not todo:
                break
            for k, qr in zip(todo, refine_batch(mech, generic, kind, Q[[rows[k] for k in todo]],
                                                P, holds), strict=True):
                refined[k], tried[k] = qr, True
        qs = [refined[k] for k in taken]
        # refined onto one point: the first of them stands for it
        same = mech.within(np.array(qs), np.array(qs), 1e-6) if qs \
            else np.zeros((0, 0), dtype=bool)
        repeated = np.zeros(len(taken), dtype=bool)
        for i, qr in enumerate(qs):
            if not repeated[i]:
                repeated |= same[i]
                assert qr is not None
                out.append((kind, qr))
    return out


def _taken(near: np.ndarray, refined: list[np.ndarray | None], tried: np.ndarray) -> list[int]:
    """The detections (in order) that no earlier one taken lies near, counting one not yet
    refined as taken and one whose refinement failed as not."""
    blocked = np.zeros(len(refined), dtype=bool)  # near a seed taken already
    taken = []
    for k in range(len(refined)):
        if blocked[k] or (tried[k] and refined[k] is None):
            continue
        blocked |= near[k]
        taken.append(k)
    return taken


def min_distance(mech: Mechanism, q: np.ndarray, Q: np.ndarray) -> float:
    """Nondimensional joint-space distance from ``q`` to the nearest row of ``Q``."""
    return float(mech.distances(q, Q).min())


#: A configuration on a singular set lies on a curve traced along it when it is within this
#: many steps h of the curve's polyline: the chords' sagitta, κh²/8 for curvature κ.
ON_CURVE = 0.5


def curve_distances(mech: Mechanism, Q: np.ndarray, C: np.ndarray, closed: bool,
                    upto: float | None = None) -> np.ndarray:
    """Nondimensional joint-space distance from each row of ``Q`` to the polyline through
    the rows of ``C`` (with the segment from the last row back to the first if
    ``closed``), each segment straight in the tangent space at its first end (angles modulo
    2π), shape ``(n,)``.

    Two singular curves closer than the step h (a Solo-12 leg's two knee signs near the
    straight leg, at a coarse ``--resolution``) are told apart by this, where the distance
    to the nearest sample, up to h/2 on the curve itself, is not. ``upto``: as
    :func:`polyline_distances`'."""
    return polyline_distances(mech, Q, [(C, closed)], upto)


def polyline_distances(mech: Mechanism, Q: np.ndarray,
                       curves: Sequence[tuple[np.ndarray, bool]],
                       upto: float | None = None) -> np.ndarray:
    """Nondimensional joint-space distance from each row of ``Q`` to the nearest of the
    polylines ``curves`` (each ``(C, closed)``, as :func:`curve_distances` measures to one),
    shape ``(n,)``; ``inf`` where there is none.

    With ``upto`` (for callers that compare the distances with it), a free-flying robot's
    SE(3) logarithms are taken only for the (row, vertex) pairs that its joints' part
    (:meth:`~closedchain.mechanism.Mechanism.joint_part_differences`: the same
    components, a lower bound of every vertex's and segment's distance) leaves below
    ``upto``·(1 + 1e-9): the distances below that are the same, and a row whose distance
    is not gets a number that is not either (``inf`` where no pair is in doubt). On
    Solo-12's slices these distances took 11 of 75 s, every pair's logarithm.

    All of them in one batch: the vertices stacked, and each polyline's segments between
    its own vertices only. Each (row, vertex) and (row, segment) distance is formed as for
    one polyline, so the minimum is the smallest of :func:`curve_distances` over the
    polylines -- in a few numpy calls where a loop over them took a few each (the Delta's
    slices compare hundreds of detections with a hundred branches)."""
    Q = np.atleast_2d(Q)
    parts = [(np.atleast_2d(C), closed) for C, closed in curves if len(C)]
    if not parts or not len(Q):
        return np.full(len(Q), np.inf)
    V = np.concatenate([C for C, _ in parts])
    # each polyline's segments: from vertex i to i + 1 (and the last back to the first)
    ends = np.concatenate([np.roll(C, -1, axis=0) if closed and len(C) > 2 else C[1:]
                           for C, closed in parts])
    first = np.cumsum([0] + [len(C) for C, _ in parts[:-1]])
    seg = np.concatenate([f + np.arange(len(C) if closed and len(C) > 2 else len(C) - 1)
                          for f, (C, closed) in zip(first.tolist(), parts, strict=True)])
    starts: slice | np.ndarray = slice(0, len(seg)) if len(parts) == 1 else seg
    m = len(V)
    diffs: Callable[[np.ndarray], np.ndarray]  # rows of Q -> (rows, m, c): vertex to row
    if mech.scalar_joints:
        CC = mech.coordinates(V)
        S = mech.coordinate_differences(CC[starts], mech.coordinates(ends))  # (k, c)

        def diffs(rows: np.ndarray) -> np.ndarray:
            return mech.coordinate_differences(CC[None, :, :], mech.coordinates(rows)[:, None])
    else:
        S = mech.wrapped_difference_batch(V[starts], ends) * mech.v_scale if len(ends) \
            else np.zeros((0, len(mech.v_scale)))
        if upto is not None and mech.vector_groups:
            return _pruned_polyline(mech, Q, V, S, seg, upto)

        def diffs(rows: np.ndarray) -> np.ndarray:  # every (row, vertex) pair in one batch
            D = mech.wrapped_difference_batch(np.tile(V, (len(rows), 1)),
                                              np.repeat(rows, m, axis=0)) * mech.v_scale
            return D.reshape(len(rows), m, -1)
    out = np.empty(len(Q))
    step = max(1, PAIR_BLOCK // (m * S.shape[1]))  # bounded temporaries
    for a in range(0, len(Q), step):
        out[a:a + step] = _polyline_min(diffs(Q[a:a + step]), S, starts)
    return out


def _pruned_polyline(mech: Mechanism, Q: np.ndarray, V: np.ndarray, S: np.ndarray,
                     seg: np.ndarray, upto: float) -> np.ndarray:
    """:func:`polyline_distances` with ``upto`` on a free-flying robot: the vertices ``V``
    ``(m, nq)``, the segments ``S`` ``(k, nv)`` (scaled differences) from the vertices
    ``seg`` ``(k,)``. The joints' part of each (row, vertex) difference bounds that
    vertex's distance and, projected the same way onto the segment's joints' part, the
    segment's from below; the pairs either leaves in doubt get their full difference and
    the distances :func:`_polyline_min` gives them."""
    m, J = len(V), mech.joint_part_v
    SJ = S[:, J]
    SS, SSJ = np.einsum("kc,kc->k", S, S), np.einsum("kc,kc->k", SJ, SJ)
    seg_of = np.full(m, -1)
    seg_of[seg] = np.arange(len(seg))
    cut = upto * (1 + 1e-9)
    out = np.full(len(Q), np.inf)
    step = max(1, PAIR_BLOCK // (m * max(1, len(J))))  # bounded temporaries
    for a in range(0, len(Q), step):
        rows = Q[a:a + step]
        DJ = mech.joint_part_differences(V, rows)
        assert DJ is not None  # (vector groups)
        DJ = np.swapaxes(DJ, 0, 1)  # (rows, m, c): vertex to row, as the full differences
        need = np.einsum("nmc,nmc->nm", DJ, DJ) < cut * cut
        if len(seg):
            need[:, seg] |= _to_segments(DJ[:, seg], SJ, SSJ) < cut
        i, v = np.nonzero(need)
        if not len(i):
            continue
        D = mech.wrapped_difference_batch(V[v], rows[i]) * mech.v_scale
        best = np.full(len(rows), np.inf)
        np.minimum.at(best, i, np.sqrt(np.einsum("pc,pc->p", D, D)))
        on = seg_of[v] >= 0
        if on.any():
            k = seg_of[v[on]]
            np.minimum.at(best, i[on], _to_segments(D[on], S[k], SS[k]))
        out[a:a + step] = best
    return out


def _polyline_min(D: np.ndarray, S: np.ndarray, starts: slice | np.ndarray) -> np.ndarray:
    """Per row of ``D`` ``(n, m, c)`` (the vertices' differences to a point), the distance
    to the nearest of the segments ``S`` ``(k, c)`` (from the vertices ``starts``, k of
    them) or vertices."""
    vertex = np.sqrt(np.einsum("nmc,nmc->nm", D, D)).min(axis=1)
    if not len(S):
        return vertex
    return np.minimum(vertex, _to_segments(D[:, starts], S, np.einsum("kc,kc->k", S, S))
                      .min(axis=1))


def _to_segments(D: np.ndarray, S: np.ndarray, SS: np.ndarray) -> np.ndarray:
    """|D − t S| at the t in [0, 1] nearest: the distances of points at differences ``D``
    ``(..., c)`` from their segments' starts to the segments ``S`` (broadcast against
    ``D``), ``SS`` = |S|²."""
    t = np.clip(np.einsum("...c,...c->...", D, S) / np.maximum(SS, 1e-300), 0.0, 1.0)
    R = D - t[..., None] * S
    return np.sqrt(np.einsum("...c,...c->...", R, R))


def singular_runs(sig: dict[str, np.ndarray], curve_ids: np.ndarray,
                  closed: dict[int, bool], tol: float) -> list[tuple[str, np.ndarray, bool]]:
    """Intervals of cover curves on which a σ_min stays below ``tol``: singular sets of
    positive dimension that the cover runs *along* (a crank locked while the mechanism
    moves, an output locked while the crank turns, a C-space singular curve of a slice).

    Sign changes and minima cannot see them -- σ is identically zero there -- so they are
    taken whole, as branches.

    Returns:
        ``(type, sample indices in curve order, closed)`` per interval of at least
        :data:`MIN_RUN` samples, :data:`MIN_RUN` of them with that type's own σ below
        ``tol``; ``closed`` when it is a whole closed curve. An interval is
        one singular set whatever the types that hold on it (a C-space singularity is an
        actuator singularity too): it is listed once, under the first type in
        :data:`~closedchain.classify.TYPES` order, and classified as a whole later.
    """
    found: list[tuple[str, np.ndarray, bool]] = []
    cs = sig.get("configuration_space")
    curve_ids = np.asarray(curve_ids)
    lows: dict[str, np.ndarray] = {}
    own: dict[str, np.ndarray] = {}  # σ itself below tol
    for kind in TYPES:
        if kind in sig:
            low = own[kind] = np.asarray(sig[kind]) < tol
            if cs is not None and kind != "configuration_space":
                # a sample within σ_cs < √tol of a C-space singular point (a bifurcation
                # the run passes through) has an ill-conditioned tangent: its other σ are
                # round-off amplified by 1/σ_cs (a locked output's σ_e ≈ 1e-6 at σ_cs ≈
                # 2e-5 on the rhombus four-bar), so it does not cut a run -- nor makes one:
                # a run needs MIN_RUN samples of its own σ below tol (the Delta's slice
                # runs near its C-space singular curves with σ_a ≈ 1e-3, regular)
                low = low | (np.asarray(cs) < math.sqrt(tol))
            lows[kind] = low
    # only a curve with MIN_RUN low samples of some type can hold a run
    co = curve_order(curve_ids)
    many = np.zeros(len(co.ids), dtype=bool)
    for low in lows.values():
        if len(co.order):
            many |= np.add.reduceat(low[co.order].astype(int), co.start) >= MIN_RUN
    for k in np.flatnonzero(many).tolist():
        idx = co.members(k)
        wrap = bool(closed.get(int(co.ids[k]), False))
        for kind, low_all in lows.items():
            low = low_all[idx]
            if low.all() and len(idx) >= MIN_RUN:
                if np.count_nonzero(own[kind][idx]) >= MIN_RUN:
                    found.append((kind, idx, wrap))
                continue
            # a closed curve is cut where σ is above the tolerance, so no run wraps around
            order = np.roll(np.arange(len(idx)), -int(np.argmin(low))) if wrap else \
                np.arange(len(idx))
            edges = np.diff(np.concatenate([[0], low[order].astype(np.int8), [0]]))
            for i, j in zip(np.flatnonzero(edges == 1).tolist(),
                            np.flatnonzero(edges == -1).tolist(), strict=True):
                run = idx[order[i:j]]  # the run of low samples i .. j - 1
                if j - i >= MIN_RUN and np.count_nonzero(own[kind][run]) >= MIN_RUN:
                    found.append((kind, run, False))
    out: list[tuple[str, np.ndarray, bool]] = []
    for kind, idx, wrap in found:
        mine = set(idx.tolist())
        if not any(len(mine & set(o.tolist())) >= 0.9 * len(mine) for _, o, _ in out):
            out.append((kind, idx, wrap))
    return out


def make_branch(mech: Mechanism, generic: GenericRanks, kind: str, Bq: np.ndarray,
                closed: bool, tol: float, source: str = "extended-system",
                ends: tuple[str, ...] = ()) -> SingularBranch:
    """A traced singular curve as a branch, typed by its classified samples (the actuator
    sub-type by the locked-motion test at three samples)."""
    a = classify_arrays(mech, Bq, generic, tol=tol, closure_tol=1e-9)
    flags = np.column_stack([getattr(a, t) for t in TYPES])
    on = _most_common_row(flags)
    types = tuple(t for t, f in zip(TYPES, on.tolist(), strict=True) if f)
    if kind not in types:
        types = tuple(t for t in TYPES if t in (*types, kind))
    ga = GOSSELIN_ANGELES[int(_most_common_row(a.gosselin_angeles[:, None])[0])]
    sub = None
    if kind == "actuator":
        at = sorted({len(Bq) // 4, len(Bq) // 2, (3 * len(Bq)) // 4})
        votes = Counter(c.actuator_singularity for c in classify_batch(
            mech, Bq[at], generic, tol=tol, closure_tol=1e-9))
        sub = votes.most_common(1)[0][0]
    return SingularBranch(types, sub, ga, values_of_rows(mech, Bq), closed, kind, Bq, source,
                          ends)


def _most_common_row(X: np.ndarray) -> np.ndarray:
    """The row of ``X`` that occurs most often (ties: the one met first), as
    ``Counter(rows).most_common(1)`` would give it."""
    rows, first, counts = np.unique(X, axis=0, return_index=True, return_counts=True)
    best = np.lexsort((first, -counts))[0]  # most counts, then earliest
    return rows[best]


def values_of_rows(mech: Mechanism, Q: np.ndarray) -> tuple[dict[str, Any], ...]:
    """:meth:`Mechanism.q_to_values` of each row of ``Q``, vectorised where every joint has
    one degree of freedom (the same wrapping, :func:`closedchain.angles.wrap_angle`)."""
    if not mech.scalar_joints or not len(Q):
        return tuple(mech.q_to_values(q) for q in Q)
    names = [j.name for j in mech.joints]
    return tuple(dict(zip(names, row, strict=True)) for row in value_matrix(mech, Q).tolist())


def value_matrix(mech: Mechanism, Q: np.ndarray) -> np.ndarray:
    """The joint values :meth:`Mechanism.q_to_values` gives each row of ``Q``, as a matrix
    ``(N, joints)`` [rad, m] (mechanisms whose joints all have one degree of freedom)."""
    X = mech.coordinates(np.asarray(Q).reshape(-1, mech.nq), wrapped=True)
    cont = [c for c, j in enumerate(mech.joints) if j.kind == "continuous"]
    X[:, cont] = wrap_angle(X[:, cont])
    return X


def nearest_on_branch(mech: Mechanism, result: ScanResult, branch: SingularBranch,
                      q: np.ndarray, iterations: int = 30) -> np.ndarray:
    """The point of ``branch`` nearest to ``q``: the foot of the perpendicular from q on the
    singular curve, solved with the branch's extended system (not interpolated).

    Raises:
        StaleError: ``result`` was scanned before the mechanism's parameters changed.
    """
    mech.check_current(result.generic.stamp, "the scan result")
    holds = HoldEquations(mech, result.hold) if result.hold else None
    system = ExtendedSystem(mech, branch.traced, result.generic, result.row_space, holds)
    i = int(np.argmin(mech.distances(q, branch.q)))
    z, _, _ = newton(system, system.start(branch.q[i]), tol=1e-13, max_iter=40)
    for _ in range(iterations):
        t = tangent(system, z)
        zref = np.concatenate([q, system.split(z)[1]])
        z_new, _, ok = newton(system, z, extra=(t, zref), tol=1e-13, max_iter=20)
        moved = mech.distance(system.config(z), system.config(z_new))
        z = z_new
        if ok and moved < 1e-13:
            break
    return system.config(z)


def singular_sets(mech: Mechanism, generic: GenericRanks,
                  refined: Iterable[tuple[str, np.ndarray]],
                  P: np.ndarray, h: float, limits: Limits | None, tol: float,
                  known: list[SingularBranch] | None = None, *, dimension: int,
                  holds: Equations | None = None
                  ) -> tuple[list[SingularPoint], list[SingularBranch]]:
    """Confirm refined detections with the classifier; make them points or, for mobility 2,
    trace the singular curves through them into branches (configuration-space curves too;
    an isolated C-space point stays a point).

    Args:
        mech: The mechanism.
        generic: Its generic ranks.
        refined: ``(type, configuration)`` from :func:`refine_all`.
        P: Generic row-space basis of H.
        h: Continuation step (nondimensional).
        limits: Joint-limit predicate, or ``None``.
        tol: Relative singular-value tolerance.
        known: Branches found already (:func:`singular_runs`): a detection on one of them
            (within 2h, same type) is that branch, not a new set.
        dimension: The cover's dimension (the mobility, or the slice mobility): with 2,
            the singular sets are curves and are traced.
        holds: A slice's equations, kept by the tracing.

    Returns:
        The points, and the branches (``known`` first). A detection where the extended
        system converges but is degenerate (nullity > 1: two singular sets, or two sheets
        of the slice, meet there -- all along a curve where Solo-12's front and hind legs
        of a side stretch together) is not traced: it stays a point, flagged
        :attr:`~closedchain.scan.results.SingularPoint.untraced`.
    """
    branches: list[SingularBranch] = list(known or [])
    # a curve's seeds need only their types; the locked-motion test (the actuator sub-type)
    # runs on the detections that stay points
    found = _new_sets(mech, generic, list(refined), h, limits, tol, branches,
                      degeneracy=dimension != 2)
    if dimension == 2:
        return _traced_sets(mech, generic, found, P, h, limits, tol, branches, holds)
    points: list[SingularPoint] = []
    seen: list[np.ndarray] = []
    for _, q, c in found:
        _add_point(mech, points, seen, q, c)
    return points, branches


def _new_sets(mech: Mechanism, generic: GenericRanks, refined: list[tuple[str, np.ndarray]],
              h: float, limits: Limits | None, tol: float, branches: list[SingularBranch],
              *, degeneracy: bool = True) -> list[tuple[str, np.ndarray, Classification]]:
    """The refined detections the classifier confirms, inside the limits and not on a
    branch found already (within 2h), as ``(type traced, configuration, classification)``:
    a detection the classifier finds C-space singular (an actuator detection on a C-space
    singular curve, say) is on the C-space singular set, and traced as that. Without
    ``degeneracy`` the classifications lack the actuator sub-type (the types do not depend
    on it)."""
    out = []
    confirmed = _confirmed_batch(mech, generic, refined, tol, degeneracy)
    lim = on_rows(limits)
    inside = lim(np.array([q for _, q, _ in confirmed])) if lim is not None and confirmed \
        else np.ones(len(confirmed), dtype=bool)
    traced = np.array(["configuration_space" if "configuration_space" in c.types else kind
                       for kind, _, c in confirmed])
    new = inside.copy()  # (outside: refined onto the singular set beyond the joint limits)
    for kind in np.unique(traced[new]).tolist():
        rows = np.flatnonzero(new & (traced == kind))
        known = [(b.q, b.closed) for b in branches if b.traced == kind]
        on = polyline_distances(mech, np.array([confirmed[i][1] for i in rows]), known,
                                ON_CURVE * h)
        new[rows] = ~(on < ON_CURVE * h)  # on a singular set found already
    for (_, q, c), trace_kind, ok in zip(confirmed, traced.tolist(), new.tolist(),
                                         strict=True):
        if ok:
            out.append((trace_kind, q, c))
    return out


#: Two singular points closer than this (nondimensional joint-space distance) are one.
SAME_POINT = 1e-6


def _add_point(mech: Mechanism, points: list[SingularPoint], seen: list[np.ndarray],
               q: np.ndarray, c: Classification, untraced: bool = False) -> None:
    """``c`` (at ``q``) as a singular point, unless one lies within :data:`SAME_POINT` of it
    already (``untraced``: :attr:`SingularPoint.untraced`)."""
    if seen and mech.distances(q, np.array(seen)).min() < SAME_POINT:
        return
    seen.append(q)
    points.append(SingularPoint(c, untraced=untraced))


def merged_points(mech: Mechanism, points: list[SingularPoint], more: list[SingularPoint]
                  ) -> list[SingularPoint]:
    """``points`` and those of ``more`` (another :func:`singular_sets` call's, the limit
    boundaries') not within :data:`SAME_POINT` of one of them."""
    out = list(points)
    seen = [mech.q_from_values(p.classification.q, "scan") for p in points]
    for p in more:
        _add_point(mech, out, seen, mech.q_from_values(p.classification.q, "scan"),
                   p.classification, p.untraced)
    return out


def _traced_sets(mech: Mechanism, generic: GenericRanks,
                 found: list[tuple[str, np.ndarray, Classification]], P: np.ndarray,
                 h: float, limits: Limits | None, tol: float, branches: list[SingularBranch],
                 holds: Equations | None
                 ) -> tuple[list[SingularPoint], list[SingularBranch]]:
    """:func:`singular_sets` of a two-dimensional cover: every new confirmed detection
    (:func:`_new_sets`) seeds the continuation of its singular curve, and each type's
    curves are traced together (:func:`closedchain.continuation.trace_linked`: the
    detections on one curve -- one per cover slice crossing it -- share it out)."""
    points: list[SingularPoint] = []
    seen: list[np.ndarray] = []
    for kind in TYPES:
        of_kind = [(q, c) for k, q, c in found if k == kind]
        if not of_kind:
            continue
        Qs = np.array([q for q, _ in of_kind])
        system = ExtendedSystem(mech, kind, generic, P, holds)
        Z0, _, ok = newton_batch(system, system.start_batch(Qs), tol=1e-13, max_iter=40)
        J0 = system.evaluate_batch(Z0)[1]
        nullity = system.nullity(J0)
        untraced = ok & (nullity > 1)  # on the set, but degenerate there
        ok &= nullity == 1
        idx = np.flatnonzero(ok)
        traced: list[tuple[Curve, list[int]]] = [
            (lk.curve, [int(idx[i]) for i in lk.seeds])
            for lk in (trace_linked(system, Z0[ok], h=h, in_limits=on_rows(limits),
                                    tol=1e-12, max_points=5000) if ok.any() else [])]
        # two singular sets along one curve: traced along the tangent that leaves y still
        deg = np.flatnonzero(untraced)
        T, along = system.curve_tangents(Z0[deg], J0[deg])
        pieces = [(c, [int(deg[along][i]) for i in seeds]) for c, seeds in
                  _trace_degenerate(mech, system, Z0[deg[along]], T[along], h, limits)]
        traced += pieces
        covered = {i for _, seeds in pieces for i in seeds}
        lone = [i for i in np.flatnonzero(~ok).tolist() if i not in covered]
        mine: list[SingularBranch] = []
        on = np.zeros((len(traced), len(Qs)), dtype=bool)  # row k: the detections on mine[k]
        for curve, seeds in sorted(traced, key=lambda cs: -len(cs[0].points)):
            if len(curve.points) < 3:
                lone += seeds
                continue
            if on[:len(mine), seeds].all(axis=1).any():
                continue  # the same curve, traced twice
            Bq = system.config_batch(np.array(curve.points))
            ends: tuple[str, ...] = () if curve.closed else tuple(curve.end.split("/"))
            on[len(mine)] = curve_distances(mech, Qs, Bq, curve.closed, ON_CURVE * h) \
                < ON_CURVE * h
            mine.append(make_branch(mech, generic, kind, Bq, curve.closed, tol, ends=ends))
        branches += mine
        alone = [i for i in sorted(lone) if not on[:len(mine), i].any()]
        if alone:  # classified again, with the locked-motion test
            cls = classify_batch(mech, Qs[alone], generic, tol=tol, closure_tol=1e-9)
            for i, c in zip(alone, cls, strict=True):
                _add_point(mech, points, seen, Qs[i], c, bool(untraced[i]))
    return points, branches


#: :func:`_trace_degenerate`: rounds, and seeds traced together a round at most.
DEGENERATE_ROUNDS = 32
DEGENERATE_BATCH = 16


def _trace_degenerate(mech: Mechanism, system: ExtendedSystem, Z: np.ndarray, T: np.ndarray,
                      h: float, limits: Limits | None) -> list[tuple[Curve, list[int]]]:
    """The curves through seeds ``Z`` where ``system`` is degenerate by a turn of y
    (:meth:`closedchain.singular.ExtendedSystem.curve_tangents`, tangents ``T``), each with
    the seeds it passes within 2h of (indices into ``Z``).

    The linked tracer (:func:`closedchain.continuation.trace_linked`) finds its seeds'
    tangents itself, and here the Jacobian's kernel holds the turn of y as well. So: in
    rounds, the seeds no curve has passed yet, at most :data:`DEGENERATE_BATCH` and more
    than 4h apart, are traced along their tangents (:func:`closedchain.continuation.
    trace_many`), and those whose curve did not close the other way too: a piece that
    closed then is the cycle (the first, a lap that failed short of its seed, would only go
    round it again: Solo-12's lowest slice at ``--resolution 12`` had a branch of two laps),
    else the two pieces are joined."""
    def trace(rows: list[int], sign: float) -> list[Curve]:
        return trace_many(system, Z[rows], sign * T[rows], h=h, max_points=5000,
                          in_limits=on_rows(limits), tol=1e-12)

    out: list[tuple[Curve, list[int]]] = []
    left = list(range(len(Z)))
    Q = system.config_batch(Z)
    for _ in range(DEGENERATE_ROUNDS):
        if not left:
            break
        pick: list[int] = []
        for i in left:
            if len(pick) < DEGENERATE_BATCH and (
                    not pick or min_distance(mech, Q[i], Q[pick]) > 4 * h):
                pick.append(i)
        there = trace(pick, 1.0)
        opened = [i for i, c in zip(pick, there, strict=True) if not c.closed]
        back = dict(zip(opened, trace(opened, -1.0), strict=True)) if opened else {}
        for a, i in enumerate(pick):
            if there[a].closed:
                curve = there[a]
            elif back[i].closed:  # round the other way: the cycle, which the first way's
                # samples (a lap that failed short of the seed) would only repeat
                curve = Curve(points=back[i].points[::-1], closed=True, end=back[i].end)
            else:
                curve = Curve(points=[*back[i].points[::-1], *there[a].points[1:]],
                              closed=False, end=f"{back[i].end}/{there[a].end}")
            C = system.config_batch(np.array(curve.points))
            on = curve_distances(mech, Q[left], C, curve.closed, ON_CURVE * h) < ON_CURVE * h
            near = [j for j, o in zip(left, on.tolist(), strict=True) if o or j == i]
            out.append((curve, near))
        done = {j for _, seeds in out[-len(pick):] for j in seeds}
        left = [j for j in left if j not in done]
    return out


def _confirmed_batch(mech: Mechanism, generic: GenericRanks,
                     refined: list[tuple[str, np.ndarray]], tol: float,
                     degeneracy: bool = True
                     ) -> list[tuple[str, np.ndarray, Classification]]:
    """The refined detections the classifier confirms (one batch)."""
    if not refined:
        return []
    cls = classify_batch(mech, np.array([q for _, q in refined]), generic, tol=tol,
                         closure_tol=1e-9, degeneracy=degeneracy)
    return [(kind, q, c) for (kind, q), c in zip(refined, cls, strict=True)
            if kind in c.types]
