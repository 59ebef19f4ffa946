"""Aspects and connections: the connected components of the C-space (or of a held slice)
minus the actuator singular set (Wenger & Chablat's *aspects*), and paths between two
configurations that cross no actuator singularity.

The graph is built on a scan's cover (:class:`closedchain.scan.results.Cover`): its nodes
are the cover samples that are not actuator-singular (actuator σ_min at or above the
tolerance), its edges join

* consecutive samples of a traced curve (closed curves wrap round);
* samples of two traced curves within 0.6 steps of each other (a curve traced twice, in
  part, from two seeds);
* for a cover of dimension 2 (mobility 2, or a held slice of mobility 2: slices at a grid
  of one joint), each sample and its nearest sample on the neighbouring slices, within 2.5
  times the larger of the step and the grid spacing.

An edge is **cut** where it crosses the actuator singular set: where the actuator
determinant d(q) = det [P·H(q); S_a] changes sign between its ends (P: the generic row
space of H, :attr:`ScanResult.row_space`; with exact actuation the matrix is square and
d vanishes exactly where rank [H; S_a] < nv, the actuator singularities), or where a
refined actuator-singular point of the scan (C-space singularities included: they are
actuator singularities too, so bifurcation points separate) lies on it (the sum of its
distances to the two ends at most 1.25 times the edge's length). The aspects are the
connected components of what is left with at least :data:`MIN_SAMPLES` samples.

``connect`` locates both configurations on the graph (a straight local continuation from
each to a nearby node, projected onto the loops and the holds, regular all along), searches
the shortest path (Dijkstra, edge lengths in the nondimensional joint space) and densifies
it: every edge is subdivided into steps of at most a quarter of the cover's step, each
sample projected onto the loops and holds by Newton and checked regular with the same
determinant sign; an edge that fails is dropped and the search repeated.

What this guarantees: a path that is found is a path (every printed sample closes the
loops and holds and is regular, and consecutive samples are close). "Not connectable" is
as complete as the cover: two configurations in one aspect whose cover the scan did not
join (a sheet no seed reached, a gap between slices wider than the edge radius) would be
reported apart. Defined for exact actuation (as many actuated degrees of freedom as the
mobility) on covers of dimension 1 or 2; otherwise the count is ``None`` with the reason.
"""

from __future__ import annotations

import heapq
import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from . import linalg
from .arrays import PAIR_BLOCK
from .classify import DEFAULT_TOL, GenericRanks
from .constraints import kinematics_batch
from .continuation import LoopSystem, newton_batch
from .curves import curve_order
from .holds import Hold, HoldEquations, holds_json
from .mechanism import Mechanism

if TYPE_CHECKING:  # the scan package imports this module; no cycle at run time
    from .scan.results import ScanResult

#: A connected set of fewer regular cover samples is not counted as an aspect.
MIN_SAMPLES = 3
#: Longest step of a densified path, as a fraction of the cover's step.
PATH_STEP = 0.25
#: Path points projected in one batch (:meth:`_Projector.links`): the Delta's slice asked
#: for 350,000 at once, gigabytes of kinematics temporaries.
PATH_BLOCK = 20_000
#: Nodes tried when a configuration is located on the graph.
LOCATE_CANDIDATES = 24


def actuator_values(mech: Mechanism, generic: GenericRanks, P: np.ndarray, Q: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray]:
    """The actuator determinant det [PᵀH; S_a] and the actuator σ_min (relative, as
    :func:`closedchain.classify.classify_batch` computes it) at each row of ``Q``.

    Returns:
        ``(det, sigma)``, each of shape ``(N,)``.
    """
    return actuator_values_of(mech, generic, P, kinematics_batch(mech, np.atleast_2d(Q),
                                                                  scaled=True).H)


def actuator_values_of(mech: Mechanism, generic: GenericRanks, P: np.ndarray, H: np.ndarray
                       ) -> tuple[np.ndarray, np.ndarray]:
    """:func:`actuator_values` from the configurations' nondimensional constraint
    Jacobians ``H`` (shape ``(N, nr, nv)``; computed already by the scan's detection)."""
    det = actuator_det_of(mech, P, H)
    T = tangent_bases(generic, H)
    sA = linalg.singular_values(T[:, mech.actuated_v, :])
    return det, linalg.relative_sigma(sA, T.shape[2], 1.0)


def bordered_values(generic: GenericRanks, P: np.ndarray, H: np.ndarray, B: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray]:
    """det [PᵀH; B] (:func:`bordered_det`) and the σ_min of the rows ``B`` ``(N, k, nv)``
    on null(H), relative to their largest, at each of the Jacobians ``H`` ``(N, nr, nv)``:
    :func:`actuator_values_of` for other rows (a redundantly actuated robot's outputs,
    :func:`closedchain.scan.zones.mode_range`)."""
    T = tangent_bases(generic, H)
    return bordered_det(P, H, B), linalg.relative_sigma(linalg.singular_values(B @ T),
                                                        T.shape[2])


def tangent_bases(generic: GenericRanks, H: np.ndarray) -> np.ndarray:
    """Orthonormal bases of null(H) ``(N, nv, m)`` at each of the Jacobians ``H``
    ``(N, nr, nv)``, as the detection and classify_batch take them: a QR of H's rows (about
    half the SVD's cost; the singular values that follow come from the Gram matrix)."""
    _, vt = linalg.right_singular(H, generic.constraint, DEFAULT_TOL)
    return linalg.null_space(vt, generic.constraint)


def actuator_det_of(mech: Mechanism, P: np.ndarray, H: np.ndarray) -> np.ndarray:
    """det [PᵀH; S_a] at each of the Jacobians ``H`` ``(N, nr, nv)`` (NaN unless square):
    its sign is the same whatever the tangent basis, so it tells the aspects apart."""
    S = np.zeros((len(mech.actuated_v), mech.nv))
    S[np.arange(len(mech.actuated_v)), mech.actuated_v] = 1.0
    return bordered_det(P, H, np.broadcast_to(S, (len(H), *S.shape)))


def bordered_det(P: np.ndarray, H: np.ndarray, B: np.ndarray) -> np.ndarray:
    """det [PᵀH; B] at each row (NaN unless square): zero exactly where the rows ``B``
    ``(N, k, nv)`` lose rank on null(H) (k = the mobility), its sign unchanged between
    such points. ``P`` ``(nr, r_H)``: H's generic row-space basis; ``H`` ``(N, nr, nv)``."""
    M = np.concatenate([np.einsum("ri,nij->nrj", P.T, H), B], axis=1)
    return np.linalg.det(M) if M.shape[1] == M.shape[2] else np.full(len(H), np.nan)


@dataclass(frozen=True)
class AspectGraph:
    """The aspects of a scanned C-space (or slice) and the graph they come from.

    Attributes:
        count: Number of aspects (``None`` where undefined: :attr:`reason`).
        labels: Aspect of each cover sample, shape ``(n,)``; ``-1`` for actuator-singular
            samples and for connected sets too small to count (:data:`MIN_SAMPLES`).
        sizes: Samples per aspect.
        components: Connected component of each cover sample in the graph without cuts
            (the C-space's components as the cover joined them).
        reason: Why the aspects are not defined (``None`` where they are).
        edges: Candidate edges (pairs of sample indices), shape ``(E, 2)``.
        cut: Which edges cross the actuator singular set, shape ``(E,)``.
        det: The actuator determinant at each sample.
        sigma: The actuator σ_min at each sample.
        step: The cover's step (nondimensional).
    """

    count: int | None
    labels: np.ndarray
    sizes: tuple[int, ...]
    components: np.ndarray
    reason: str | None
    edges: np.ndarray = field(repr=False)
    cut: np.ndarray = field(repr=False)
    det: np.ndarray = field(repr=False)
    sigma: np.ndarray = field(repr=False)
    step: float = 0.0

    def to_json(self) -> dict[str, Any]:
        """``aspects`` (the count), ``aspect_sizes`` and, where undefined, the reason."""
        d: dict[str, Any] = {"aspects": self.count, "aspect_sizes": list(self.sizes)}
        if self.reason:
            d["aspects_note"] = self.reason
        return d


def undefined_reason(mech: Mechanism, result: ScanResult) -> str | None:
    """Why the aspects of ``result`` are not defined, or ``None``."""
    dim = result.slice_mobility if result.hold else result.mobility
    if result.cover.method != "continuation" or dim not in (1, 2):
        return (f"aspects are computed for a C-space or held slice of mobility 1 or 2; this "
                f"one has mobility {dim} (hold coordinates to leave 1 or 2)")
    if mech.n_actuated != result.generic.mobility:
        return (f"aspects need exact actuation ({mech.n_actuated} actuated degrees of freedom "
                f"for mobility {result.generic.mobility}): the actuator singular set does not "
                "separate the C-space otherwise")
    if not len(result.cover.q):
        return "the cover is empty"
    return None


def _embedding(mech: Mechanism, Q: np.ndarray) -> np.ndarray | None:
    """Euclidean coordinates whose chord distances bound the nondimensional joint-space
    distances from below (angles as cos, sin; lengths divided by L); ``None`` if a joint
    has several degrees of freedom."""
    if not mech.scalar_joints:
        return None
    X = mech.coordinates(Q)
    cols = []
    for c, j in enumerate(mech.joints):
        s = float(mech.v_scale[j.idx_v])
        if j.is_angle:
            cols += [np.cos(X[:, c]) * s, np.sin(X[:, c]) * s]
        else:
            cols.append(X[:, c] * s)
    return np.column_stack(cols)


def _pairs_within(mech: Mechanism, Q: np.ndarray, r: float) -> np.ndarray:
    """Pairs (i < j) of rows of ``Q`` within nondimensional distance ``r``."""
    E = _embedding(mech, Q)
    if E is not None:
        cand = close_pairs(E, r)
    else:
        cand = np.array([(i, j) for i in range(len(Q)) for j in np.nonzero(
            mech.distances(Q[i], Q[i + 1:]) < r)[0] + i + 1], dtype=int).reshape(-1, 2)
    if not len(cand):
        return np.zeros((0, 2), dtype=int)
    return cand[edge_lengths(mech, Q, cand) < r]


def close_pairs(E: np.ndarray, r: float, chunk: int = 2_000_000) -> np.ndarray:
    """Pairs (i < j) of rows of ``E`` within Euclidean distance ``r``, in numpy (scipy's k-d
    tree costs 0.4 s to import, the whole of a four-bar's scan): a grid of cells of side
    ``r`` on the (up to) three principal directions of the rows; each row is compared with
    the rows after it in its own cell and with those of the 13 neighbouring cells ahead of
    it (the other 13 look back), pruned on those directions, then on the distance.
    Candidates are made in blocks of about ``chunk``, their distances in blocks of
    :data:`~closedchain.arrays.PAIR_BLOCK` elements."""
    n = len(E)
    if n < 2:
        return np.zeros((0, 2), dtype=int)
    Y, key, radix, side = _grid(E, r, PRUNE_AXES)
    axes = np.arange(len(radix))
    order = np.argsort(key, kind="stable")
    X, Yo, ks = E[order], Y[order], key[order]
    rows = np.arange(n)
    spans = [(rows + 1, np.searchsorted(ks, ks, side="right"))]  # own cell, after the row
    for off in itertools.product((-1, 0, 1), repeat=len(axes)):
        if off <= (0,) * len(axes):
            continue  # (the lexicographically positive offsets: each pair of cells once)
        t = ks + int(np.dot(off, radix))
        spans.append((np.searchsorted(ks, t, side="left"), np.searchsorted(ks, t, side="right")))
    out = [np.zeros((0, 2), dtype=int)]
    for first, stop in spans:
        counts = np.maximum(stop - first, 0)
        csum = np.cumsum(counts)
        if not csum[-1]:
            continue
        # row blocks of about `chunk` candidates (a row with more is a block of its own)
        cuts = np.unique(np.searchsorted(csum, np.arange(chunk, int(csum[-1]), chunk),
                                         side="right"))
        for start, end in zip([0, *cuts.tolist()], [*cuts.tolist(), n], strict=True):
            cnt = counts[start:end]
            i = np.repeat(np.arange(start, end), cnt)
            j = np.repeat(first[start:end], cnt) + \
                (np.arange(len(i)) - np.repeat(np.cumsum(cnt) - cnt, cnt))
            # prune on single principal coordinates (cheap gathers) first: the grid's and
            # the next ones (a projection never lengthens a distance)
            for d in range(Y.shape[1]):
                near = np.abs(Yo[i, d] - Yo[j, d]) <= side
                i, j = i[near], j[near]
            keep = np.empty(len(i), dtype=bool)
            step = max(1, PAIR_BLOCK // X.shape[1])  # the differences: the Delta's 18 joints
            for s in range(0, len(i), step):        # made 2 million rows 549 MB an array
                D = X[i[s:s + step]] - X[j[s:s + step]]
                keep[s:s + step] = np.einsum("ij,ij->i", D, D) <= r * r
            out.append(np.column_stack([order[i[keep]], order[j[keep]]]))
    return np.sort(np.vstack(out), axis=1)


#: Principal coordinates :func:`close_pairs` prunes candidate pairs on: the grid's three and
#: the next five. The Delta's dearest slice (11,443 samples in 36 embedding coordinates,
#: r = 1.31): 8.8 million candidates in the grid's neighbouring cells, 1.6 million left
#: after the eight coordinates' test, 194,321 pairs; 0.66-0.77 s against 1.21-1.31 s with
#: the grid's three alone (5 alternating runs, 2026-12-25), the same pairs.
PRUNE_AXES = 8


def _grid(E: np.ndarray, r: float, dims: int = 3
          ) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """A grid of cells of side ``r`` on the (up to) three principal directions of the rows
    of ``E`` (an orthogonal projection never lengthens a distance, and a surface of samples
    spreads over them most evenly).

    Args:
        E: The rows, ``(n, d)``.
        r: The cell side.
        dims: Principal coordinates to return (at least the grid's; at most ``d``).

    Returns:
        (the rows' coordinates on the first ``dims`` principal directions ``(n, ≤ dims)``,
        the grid on the first three of them: each row's cell as one sortable key, the key of
        a unit step along each grid direction (a neighbour's key is ``key + offset @
        radix``), the cell side: ``r`` and a hair more, so that the projection's round-off
        never loses a pair at exactly ``r``)
    """
    C = E - E.mean(axis=0)
    Y = C @ np.linalg.svd(C, full_matrices=False)[2][:max(dims, 3)].T
    side = r * (1 + 1e-9)
    cells = np.floor((Y[:, :3] - Y[:, :3].min(axis=0)) / side).astype(np.int64) + 1
    width = cells.max(axis=0) + 2  # cells 0 .. max + 1 on each axis: no wrap-around
    radix = np.cumprod(np.concatenate([[1], width[:0:-1]]))[::-1]
    return Y, cells @ radix, radix, side


def edge_lengths(mech: Mechanism, Q: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Nondimensional joint-space lengths of the edges (pairs of row indices of ``Q``)."""
    if not len(edges):
        return np.zeros(0)
    return mech.row_distances(Q[edges[:, 0]], Q[edges[:, 1]])


def _unique_edges(edges: np.ndarray, n: int) -> np.ndarray:
    """The distinct undirected edges among ``edges`` (pairs of indices below ``n``), each as
    (lower, higher), sorted: ``np.unique(np.sort(edges, axis=1), axis=0)`` on one integer
    key per edge (a row-wise unique is several times slower)."""
    if not len(edges):
        return np.zeros((0, 2), dtype=int)
    key = np.unique(edges.min(axis=1).astype(np.int64) * n + edges.max(axis=1))
    return np.column_stack([key // n, key % n]).astype(int)


def _nearest(mech: Mechanism, Q: np.ndarray, A: np.ndarray, B: np.ndarray, r: float,
             E: np.ndarray | None) -> np.ndarray:
    """For each index of ``A``, an edge to its nearest index of ``B`` within ``r`` (``E``:
    the rows' :func:`_embedding`, ``None`` for multi-DoF joints)."""
    if not len(A) or not len(B):
        return np.zeros((0, 2), dtype=int)
    if E is not None:  # nearest by chord, kept by the true distance
        k, _ = _nearest_chord(E[A], E[B])
        e = np.column_stack([A, B[k]])
    else:
        e = np.array([(a, int(B[np.argmin(mech.distances(Q[a], Q[B]))])) for a in A.tolist()])
    return e[edge_lengths(mech, Q, e) < r]


def _slice_edges(mech: Mechanism, result: ScanResult, Q: np.ndarray, curve: np.ndarray
                 ) -> np.ndarray:
    """Edges between neighbouring slices of a cover of dimension 2."""
    name = result.cover.slice_joint
    if name is None:
        return np.zeros((0, 2), dtype=int)
    j = mech.joint(name)
    col = mech.joint_names.index(name)
    x = mech.coordinates(Q)[:, col] if mech.scalar_joints else \
        np.array([mech.q_to_values(q)[name] for q in Q])
    ids, first_at = np.unique(curve, return_index=True)
    first = x[first_at]  # each curve's slice joint value, at its first sample
    values = np.unique(np.round(first, 9))
    if len(values) < 2:
        return np.zeros((0, 2), dtype=int)
    spacing = float(np.median(np.diff(values)))
    slot_of = np.argmin(np.abs(values[None, :] - first[:, None]), axis=1)  # per curve
    slot = slot_of[np.searchsorted(ids, curve)]  # per sample
    members = [np.flatnonzero(slot == k) for k in range(len(values))]
    pairs = [(k, k + 1) for k in range(len(values) - 1)]
    if j.is_angle and not j.limited and \
            abs(2 * math.pi - (values[-1] - values[0]) - spacing) < 0.5 * spacing:
        pairs.append((len(values) - 1, 0))  # the grid wraps round
    r = 2.5 * max(spacing * float(mech.v_scale[j.idx_v]), result.cover.step)
    E = _embedding(mech, Q)
    blocks = [bl for a, b in pairs for bl in ((members[a], members[b]),
                                              (members[b], members[a]))]
    if E is None:
        return np.vstack([np.zeros((0, 2), dtype=int),
                          *[_nearest(mech, Q, A, B, r, E) for A, B in blocks]])
    # each sample's nearest by chord in the neighbouring slice, kept by the true distance
    # (one distance call for all of them)
    e = np.vstack([np.zeros((0, 2), dtype=int),
                   *[np.column_stack([A, B[_nearest_chord(E[A], E[B])[0]]])
                     for A, B in blocks if len(A) and len(B)]])
    return e[edge_lengths(mech, Q, e) < r]


def _curve_edges(curve: np.ndarray, closed: dict[int, bool]) -> np.ndarray:
    """Edges between consecutive samples of each curve (``curve``: each sample's curve id),
    and from a closed curve's last sample to its first where it has more than two."""
    if len(curve) < 2:
        return np.zeros((0, 2), dtype=int)
    co = curve_order(curve)
    inner = np.ones(len(curve), dtype=bool)  # positions followed by their curve's next
    inner[co.last] = False
    p = np.flatnonzero(inner)
    ring = (co.length >= 3) & np.array([bool(closed.get(int(k), False))
                                        for k in co.ids.tolist()], dtype=bool)
    return np.vstack([np.column_stack([co.order[p], co.order[p + 1]]),
                      np.column_stack([co.order[co.last[ring]], co.order[co.start[ring]]])])


def _order_key(mech: Mechanism, Q: np.ndarray, labels: np.ndarray
               ) -> Callable[[int], tuple[float, ...]]:
    """How aspects are numbered: by their mean joint values (circular means of the angles),
    compared joint by joint -- where they lie, not the order the cover met them in, so the
    numbers do not change with the tracing (a mechanism with multi-DoF joints: by first
    sample)."""
    if not mech.scalar_joints:
        return lambda c: (float(np.nonzero(labels == c)[0][0]),)
    X = mech.coordinates(Q)
    angle = np.array([j.is_angle for j in mech.joints], dtype=bool)

    def key(c: int) -> tuple[float, ...]:
        x = X[labels == c]
        m = x.mean(axis=0)
        m[angle] = np.arctan2(np.sin(x[:, angle]).mean(axis=0),
                              np.cos(x[:, angle]).mean(axis=0))
        return tuple(np.round(m, 6).tolist())

    return key


def _union_find(n: int, edges: np.ndarray) -> np.ndarray:
    """Component labels (0, 1, ... in order of first appearance) of a graph on n nodes:
    hook each edge's larger root onto the smaller, then compress the pointers, until no
    edge joins two roots (numpy; a few rounds for a cover's curves and slices)."""
    parent = np.arange(n)
    if len(edges):
        a, b = edges[:, 0], edges[:, 1]
        while True:
            ra, rb = parent[a], parent[b]
            differ = ra != rb
            if not differ.any():
                break
            lo, hi = np.minimum(ra[differ], rb[differ]), np.maximum(ra[differ], rb[differ])
            np.minimum.at(parent, hi, lo)
            while True:  # pointer jumping: every node to its root
                nxt = parent[parent]
                if np.array_equal(nxt, parent):
                    break
                parent = nxt
    _, first, inverse = np.unique(parent, return_index=True, return_inverse=True)
    rank = np.empty(len(first), dtype=int)
    rank[np.argsort(first, kind="stable")] = np.arange(len(first))
    return rank[inverse]


def singular_points(mech: Mechanism, result: ScanResult) -> np.ndarray:
    """The scan's refined actuator-singular points (C-space singular points included),
    shape ``(k, nq)``."""
    pts = [mech.q_from_values(p.classification.q, "scan")
           for p in result.singular_points if "actuator" in p.classification.types]
    return np.array(pts) if pts else np.zeros((0, mech.nq))


def aspect_graph(mech: Mechanism, result: ScanResult, tol: float | None = None, *,
                 H: np.ndarray | None = None, T: np.ndarray | None = None) -> AspectGraph:
    """The aspects of the C-space (or held slice) that ``result`` scanned, on its cover.

    Args:
        mech: The mechanism.
        result: A scan of it (with its cover: a :func:`closedchain.scan` result, not one
            read back from ``scan.json``, whose cover holds a summary only).
        tol: Relative singular-value tolerance (default: the scan's).
        H: The nondimensional constraint Jacobians at the cover's samples, shape
            ``(n, nr, nv)``, if the caller has them (the scan's detection does); else
            computed. With them, the actuator σ_min is the cover's own (``cover.sigma``),
            not measured again.
        T: Orthonormal bases of null(H) at the cover's samples, shape ``(n, nv, m)``, if
            the caller has them (the scan's tangent frames); else computed where needed.

    Raises:
        StaleError: ``result`` was scanned before the mechanism's parameters changed.
    """
    mech.check_current(result.generic.stamp, "the scan result")
    cov = result.cover
    Q = np.asarray(cov.q)
    n = len(Q)
    empty = np.zeros((0, 2), dtype=int)
    reason = undefined_reason(mech, result)
    if reason is not None:
        none = np.full(n, -1)
        return AspectGraph(None, none, (), none, reason, empty, np.zeros(0, bool),
                           np.zeros(n), np.zeros(n), cov.step)
    tol = float(result.options.get("tol", DEFAULT_TOL)) if tol is None else tol
    own = cov.sigma.get("actuator")
    if H is not None and len(H) == n and own is not None and len(own) == n:
        # the cover's own actuator σ (the same formula: exact actuation)
        det, sigma = actuator_det_of(mech, result.row_space, H), np.asarray(own)
    elif H is not None and len(H) == n:
        det, sigma = actuator_values_of(mech, result.generic, result.row_space, H)
    else:
        det, sigma = actuator_values(mech, result.generic, result.row_space, Q)
    curve = np.asarray(cov.curve)
    near = _pairs_within(mech, Q, 0.6 * cov.step)
    near = near[curve[near[:, 0]] != curve[near[:, 1]]]
    edges = np.vstack([_curve_edges(curve, cov.closed), near,
                       _slice_edges(mech, result, Q, curve), empty])
    edges = _unique_edges(edges, n)
    components = _union_find(n, edges)
    regular = sigma >= tol
    cs = cov.sigma.get("configuration_space")
    if cs is not None and len(cs) == n:
        # a C-space singular sample is actuator singular (its σ here, on m of the more
        # than m directions of null(H), says nothing)
        regular &= np.asarray(cs) >= tol
    cut = ~regular[edges[:, 0]] | ~regular[edges[:, 1]] | \
        (np.sign(det[edges[:, 0]]) != np.sign(det[edges[:, 1]]))
    points = singular_points(mech, result)
    cut |= _through_points(mech, Q, edges, points)
    across = curve[edges[:, 0]] != curve[edges[:, 1]]
    if len(points) and len(edges):
        # two curves pass close to each other near a singular point where branches cross:
        # there, nearness is no connection (each branch is cut at the point itself)
        dp = np.min([mech.distances(p, Q) for p in points], axis=0)
        cut |= across & (np.minimum(dp[edges[:, 0]], dp[edges[:, 1]]) < 2 * cov.step)
    if across.any():
        # likewise along a curve of C-space singularities, where sheets of the C-space
        # cross (a parallelogram's branches times a free joint): two samples near each
        # other on different sheets have tangent spaces the crossing angle apart
        if T is None or len(T) != n:
            ends = np.unique(edges[across])
            Hs = H[ends] if H is not None and len(H) == n else \
                kinematics_batch(mech, Q[ends], scaled=True).H
            T = np.zeros((n, mech.nv, result.generic.mobility))
            T[ends] = linalg.null_bases(Hs, result.generic.constraint)
        cut[across] |= ~_same_sheet(T, edges[across])
    labels = _union_find(n, edges[~cut])
    labels[~regular] = -1
    bridges = _bridges(mech, result, Q, labels, det, tol, points)
    if len(bridges):  # components the nearest-neighbour edges missed joining
        edges = np.vstack([edges, bridges])
        cut = np.concatenate([cut, np.zeros(len(bridges), dtype=bool)])
        labels = _union_find(n, edges[~cut])
        labels[~regular] = -1
    kept = [c for c in np.unique(labels[regular]).tolist()
            if int(np.sum(labels == c)) >= MIN_SAMPLES]
    kept.sort(key=_order_key(mech, Q, labels))
    remap = np.full(int(labels.max()) + 2 if n else 1, -1)
    for k, c in enumerate(kept):
        remap[c] = k
    out = np.where(labels >= 0, remap[labels], -1)
    sizes = tuple(int(np.sum(out == k)) for k in range(len(kept)))
    return AspectGraph(len(kept), out, sizes, components, None, edges, cut, det, sigma,
                       cov.step)


#: Bridges between components are looked for within this many cover steps.
BRIDGE_RADIUS = 5.0
#: Candidate bridges checked per pair of components (the shortest first).
BRIDGE_TRIES = 3


def _bridges(mech: Mechanism, result: ScanResult, Q: np.ndarray, labels: np.ndarray,
             det: np.ndarray, tol: float, points: np.ndarray) -> np.ndarray:
    """Edges between regular samples of different components of the cut graph that a
    regular path joins: the straight chord, densified to :data:`PATH_STEP` steps and each
    point projected onto the loops and holds, stays regular with the determinant's sign
    and does not jump (:meth:`_Projector.links`).

    The graph's edges go to nearest neighbours only, and near a fold of the singular curve
    (a slice that crosses it twice, close together) a sample's nearest neighbour in the
    next slice can lie across the curve while a sample on its own side is a little
    farther: the sliver between the crossings was then an aspect of its own, and the count
    changed with the seed; and where a sheet is steep in the slice joint (the
    parallelogram arm's anti-parallelogram sheet near its crossing) consecutive slices lie
    4 steps apart, beyond the slice edges' reach. Here every same-sign pair within
    :data:`BRIDGE_RADIUS` steps is a candidate, the :data:`BRIDGE_TRIES` shortest per
    pair of components are checked, and a component is joined to another only through a
    checked path that keeps a step clear of where branches of the C-space cross (singular
    points, C-space singular branches: branches crossing there are joined only through
    the crossing, and a projection near it can slip from one branch onto the other
    without a jump); its ends keep two steps clear.

    Returns:
        The bridges, shape ``(E, 2)``.
    """
    empty = np.zeros((0, 2), dtype=int)
    step = result.cover.step
    reg = np.flatnonzero(labels >= 0)
    E = _embedding(mech, Q[reg])
    if E is None or len(np.unique(labels[reg])) < 2:
        return empty
    r = BRIDGE_RADIUS * step
    sign = np.sign(det[reg])
    near = _mixed_cells(E, labels[reg], sign, r)  # rows that can have a partner at all
    reg, E = reg[near], E[near]
    pr = close_pairs(E, r)
    a, b = reg[pr[:, 0]], reg[pr[:, 1]]
    keep = (labels[a] != labels[b]) & (np.sign(det[a]) == np.sign(det[b]))
    a, b = a[keep], b[keep]
    avoid = _crossings(mech, result, points)
    if len(avoid) and len(a):
        far = _far_from(mech, Q, avoid, 2 * step)
        keep = far[a] & far[b]
        a, b = a[keep], b[keep]
    if not len(a):
        return empty
    d = mech.row_distances(Q[a], Q[b])
    la, lb = np.minimum(labels[a], labels[b]), np.maximum(labels[a], labels[b])
    order = np.lexsort((d, lb, la))  # by pair of components, shortest first
    la, lb = la[order], lb[order]
    first = np.r_[True, (la[1:] != la[:-1]) | (lb[1:] != lb[:-1])]
    rank = np.arange(len(order)) - np.maximum.accumulate(np.where(first, np.arange(len(order)),
                                                                  0))
    pick = order[(rank < BRIDGE_TRIES) & (d[order] < r)]
    a, b = a[pick], b[pick]
    ok = _Projector(mech, result, tol).links(Q[a], Q[b], np.sign(det[a]), PATH_STEP * step,
                                             avoid=avoid, clearance=step)
    return np.column_stack([a[ok], b[ok]])


#: Tangent spaces of two samples on one sheet of the C-space are closer than this [rad].
SHEET_ANGLE = math.radians(30.0)


def _same_sheet(frames: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Whether the tangent spaces at each edge's two samples (orthonormal bases ``frames``
    ``(n, nv, m)``) lie within :data:`SHEET_ANGLE` of each other: their largest principal
    angle, from the smallest singular value of T_aᵀ T_b."""
    if not len(edges):
        return np.zeros(0, dtype=bool)
    C = np.swapaxes(frames[edges[:, 0]], 1, 2) @ frames[edges[:, 1]]
    return linalg.sigma_min_at_least(C, math.cos(SHEET_ANGLE))


def _mixed_cells(E: np.ndarray, labels: np.ndarray, sign: np.ndarray, r: float
                 ) -> np.ndarray:
    """Which rows of ``E`` have, in their own or a neighbouring cell of a grid of side
    ``r`` (on the rows' three principal directions), a row of another label and the same
    sign: the only rows that can be within ``r`` of one (a cell-level test, so that the
    pairs are then looked for among few rows)."""
    n = len(E)
    if n < 2:
        return np.zeros(n, dtype=bool)
    _, cell, radix, _ = _grid(E, r)
    s = (sign > 0).astype(np.int64)
    L = int(labels.max()) + 1
    # (cell, sign) and (cell, sign, label) as single sortable keys
    cs, csl = cell * 2 + s, (cell * 2 + s) * L + labels
    ucs, ucsl = np.unique(cs), np.unique(csl)
    # distinct labels per (cell, sign)
    per = np.searchsorted(ucsl // L, ucs, side="right") - np.searchsorted(ucsl // L, ucs)
    ok = np.zeros(n, dtype=bool)
    for off in itertools.product((-1, 0, 1), repeat=len(radix)):
        t = cs + 2 * int(np.dot(off, radix))  # the neighbouring cell, the same sign
        k = np.searchsorted(ucs, t)
        there = (k < len(ucs)) & (ucs[np.minimum(k, len(ucs) - 1)] == t)
        count = np.where(there, per[np.minimum(k, len(ucs) - 1)], 0)
        tl = t * L + labels  # is this row's own label among them?
        j = np.searchsorted(ucsl, tl)
        mine = (j < len(ucsl)) & (ucsl[np.minimum(j, len(ucsl) - 1)] == tl)
        ok |= count - mine > 0
    return ok


def _crossings(mech: Mechanism, result: ScanResult, points: np.ndarray) -> np.ndarray:
    """Where branches of the C-space may cross, which a bridge keeps clear of: the singular
    points and the samples of the C-space singular branches, shape ``(k, nq)``."""
    cs = [b.q for b in result.singular_branches if "configuration_space" in b.types]
    return np.concatenate([points.reshape(-1, mech.nq), *cs]) if cs else \
        points.reshape(-1, mech.nq)


def _far_from(mech: Mechanism, Q: np.ndarray, avoid: np.ndarray, r: float) -> np.ndarray:
    """Which rows of ``Q`` lie at least ``r`` from every row of ``avoid`` (chord distances
    in :func:`_embedding`, never longer than the joint-space ones, where it exists)."""
    if not len(avoid) or not len(Q):
        return np.ones(len(Q), dtype=bool)
    EQ, EA = _embedding(mech, Q), _embedding(mech, avoid)
    if EQ is None or EA is None:
        return np.array([mech.distances(q, avoid).min() >= r for q in Q], dtype=bool)
    return _nearest_chord(EQ, EA)[1] >= r * r


def _nearest_chord(EA: np.ndarray, EB: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each row of ``EA``, the index of the nearest row of ``EB`` and its squared
    Euclidean distance (blocks of at most 1024 rows and :data:`~closedchain.arrays.PAIR_BLOCK`
    pairs: memory bounded).

    The nearest is chosen on |a|² + |b|² − 2 a·b (one matrix product, ≈ 7× faster than
    forming every difference), whose round-off (≈ 1e-16 |a|²) can only swap rows whose
    distances tie to that; the distance returned is the chosen pair's, from its
    difference."""
    nb = np.einsum("ij,ij->i", EB, EB)
    idx, d2 = [], []
    rows = min(1024, max(1, PAIR_BLOCK // max(1, len(EB))))
    for s in range(0, len(EA), rows):
        A = EA[s:s + rows]
        k = np.argmin(nb[None, :] - 2.0 * (A @ EB.T), axis=1)  # |a|² is the row's own
        d = A - EB[k]
        idx.append(k)
        d2.append(np.einsum("ij,ij->i", d, d))
    return np.concatenate(idx), np.concatenate(d2)


def _through_points(mech: Mechanism, Q: np.ndarray, edges: np.ndarray, points: np.ndarray
                    ) -> np.ndarray:
    """Which edges have a singular point on them (its distances to the two ends add up to
    at most 1.25 times the edge's length)."""
    out = np.zeros(len(edges), dtype=bool)
    if not len(points) or not len(edges):
        return out
    length = edge_lengths(mech, Q, edges)
    for p in points:
        d = mech.distances(p, Q)
        out |= d[edges[:, 0]] + d[edges[:, 1]] <= 1.25 * length + 1e-12
    return out


# ------------------------------------------------------------------------- connect
@dataclass(frozen=True)
class Connection:
    """The answer of ``connect``: a regular path between two configurations, or what
    separates them.

    Attributes:
        mechanism: The mechanism's name.
        connected: Whether a path was found.
        path: The path's configurations, shape ``(n, nq)`` (empty without a path),
            read-only; the first is the start, the last the goal.
        sigma: The actuator σ_min at each path sample.
        aspects: The number of aspects of the C-space (or slice).
        from_aspect: The aspect of the start (``None``: not located).
        to_aspect: The aspect of the goal.
        separated_by: Without a path: the actuator-singular sets of the scan that bound the
            start's aspect (and the goal's), each ``{"kind": "branch" | "point", "index",
            "types", "actuator_singularity", "gosselin_angeles", "q"}`` (``index`` into
            scan.json's ``singular_branches`` / ``singular_points``, ``q`` the sample
            nearest to where the aspect meets it).
        reason: One sentence on the answer.
        hold: The holds of the slice.
    """

    mechanism: str
    connected: bool
    path: np.ndarray
    sigma: np.ndarray
    aspects: int | None
    from_aspect: int | None
    to_aspect: int | None
    separated_by: tuple[dict[str, Any], ...]
    reason: str
    hold: tuple[Hold, ...] = ()

    def __post_init__(self) -> None:
        self.path.setflags(write=False)
        self.sigma.setflags(write=False)

    def to_json(self, mech: Mechanism) -> list[dict[str, Any]] | dict[str, Any]:
        """With a path: the list of its configurations, each ``{"q": {joint: value},
        "sigma_actuator": σ}``; without: one object (``connected: false``, the aspects and
        ``separated_by``)."""
        if self.connected:
            return [{"q": mech.q_to_values(q), "sigma_actuator": float(s)}
                    for q, s in zip(self.path, self.sigma, strict=True)]
        return {"mechanism": self.mechanism, "connected": False, "hold": holds_json(self.hold),
                "aspects": self.aspects, "from_aspect": self.from_aspect,
                "to_aspect": self.to_aspect, "separated_by": list(self.separated_by),
                "reason": self.reason}


def _path_points(d: np.ndarray, max_step: float) -> np.ndarray:
    """Points of each densified path of length ``d``: steps of at most ``max_step``."""
    return np.maximum(1, np.ceil(d / max_step)).astype(int)


class _Projector:
    """Projection onto the loops (and the holds) and the regularity checks of a path."""

    def __init__(self, mech: Mechanism, result: ScanResult, tol: float) -> None:
        self.mech = mech
        self.result = result
        self.tol = tol
        eqs = HoldEquations(mech, result.hold) if result.hold else None
        self.system = LoopSystem(mech, extra=eqs)

    def values(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return actuator_values(self.mech, self.result.generic, self.result.row_space, Q)

    def link(self, qa: np.ndarray, qb: np.ndarray, sign: float, max_step: float
             ) -> list[np.ndarray] | None:
        """Samples from qa (excluded) to qb (included), at most ``max_step`` apart, each
        projected onto the loops and holds, regular and of determinant sign ``sign``;
        ``None`` if that fails."""
        R, _, ok = self._paths(qa[None], qb[None], np.array([float(sign)]), max_step)
        return list(R) if ok[0] else None

    def links(self, QA: np.ndarray, QB: np.ndarray, signs: np.ndarray, max_step: float, *,
              avoid: np.ndarray | None = None, clearance: float = 0.0) -> np.ndarray:
        """:meth:`link` for the pairs of rows of ``QA`` and ``QB`` at once: whether each
        pair is joined, every path point at least ``clearance`` from the rows of
        ``avoid``; the pairs' paths in batches of about :data:`PATH_BLOCK` points."""
        ends = np.cumsum(_path_points(self.mech.row_distances(QA, QB), max_step))
        ok = np.zeros(len(QA), dtype=bool)
        a = 0
        while a < len(QA):
            b = max(a + 1, int(np.searchsorted(ends, (ends[a - 1] if a else 0) + PATH_BLOCK,
                                               side="right")))
            ok[a:b] = self._paths(QA[a:b], QB[a:b], signs[a:b], max_step, avoid, clearance)[2]
            a = b
        return ok

    def _paths(self, QA: np.ndarray, QB: np.ndarray, signs: np.ndarray, max_step: float,
               avoid: np.ndarray | None = None, clearance: float = 0.0
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The straight chords from the rows of ``QA`` to those of ``QB``, densified to at
        most ``max_step`` and projected onto the loops and holds by Newton (every inner
        point of every path in one batch).

        Returns:
            (the path points ``(M, nq)``, QA's row excluded and QB's included, in order;
            the pair each belongs to ``(M,)``; per pair whether its path holds: every
            projection converged, no step jumped (farther than twice the chord's), every
            point is regular with the pair's determinant sign and, with ``avoid``, at
            least ``clearance`` from its rows)
        """
        mech = self.mech
        P = len(QA)
        if not P:
            return np.zeros((0, mech.nq)), np.zeros(0, dtype=int), np.zeros(0, dtype=bool)
        d = mech.row_distances(QA, QB)
        k = _path_points(d, max_step)
        V = mech.wrapped_difference_batch(QA, QB)
        pid = np.repeat(np.arange(P), k)  # path points: k per pair, the last one QB
        i = np.arange(len(pid)) - np.repeat(np.cumsum(k) - k, k) + 1
        last = i == k[pid]
        R = np.empty((len(pid), mech.nq))
        R[last] = QB
        inner = ~last
        ok = np.ones(P, dtype=bool)
        if inner.any():
            G = mech.integrate_batch(QA[pid[inner]],
                                     V[pid[inner]] * (i[inner] / k[pid[inner]])[:, None])
            R[inner], _, conv = newton_batch(self.system, G, max_iter=20)
            ok[pid[inner][~conv]] = False
        prev = np.where(i[:, None] == 1, QA[pid], np.roll(R, 1, axis=0))
        jump = mech.row_distances(prev, R) > 2.0 * d[pid] / k[pid] + 1e-9
        det, sig = self.values(R)
        bad = jump | (sig < self.tol) | (np.sign(det) != signs[pid])
        if avoid is not None and len(avoid):
            bad |= ~_far_from(mech, R, avoid, clearance)
        ok[pid[bad]] = False
        return R, pid, ok


def locate(mech: Mechanism, graph: AspectGraph, proj: _Projector, q: np.ndarray
           ) -> tuple[int, list[np.ndarray]] | None:
    """A graph node reachable from ``q`` by a regular straight local continuation, and the
    samples of that link (ending at the node); ``None`` if no nearby node is."""
    Q = np.asarray(proj.result.cover.q)
    det, sig = proj.values(q[None])
    if sig[0] < proj.tol:
        return None
    ok = np.nonzero((graph.labels >= 0) & (np.sign(graph.det) == np.sign(det[0])))[0]
    if not len(ok):
        return None
    d = mech.distances(q, Q[ok])
    order = np.argsort(d)[:LOCATE_CANDIDATES]
    for i in order.tolist():
        if d[i] > 6 * graph.step:
            break
        link = proj.link(q, Q[ok[i]], float(np.sign(det[0])), PATH_STEP * graph.step)
        if link is not None:
            return int(ok[i]), link
    return None


def _dijkstra(n: int, adj: dict[int, list[tuple[int, float]]], a: int, b: int
              ) -> list[int] | None:
    dist = {a: 0.0}
    prev: dict[int, int] = {}
    heap = [(0.0, a)]
    while heap:
        du, u = heapq.heappop(heap)
        if u == b:
            path = [b]
            while path[-1] != a:
                path.append(prev[path[-1]])
            return path[::-1]
        if du > dist.get(u, math.inf):
            continue
        for v, w in adj.get(u, ()):
            nd = du + w
            if nd < dist.get(v, math.inf):
                dist[v] = nd
                prev[v] = u
                heapq.heappush(heap, (nd, v))
    return None


def connect(mech: Mechanism, result: ScanResult, q_from: np.ndarray, q_to: np.ndarray, *,
            graph: AspectGraph | None = None, tol: float | None = None,
            where: Sequence[str] = ("--from", "--to")) -> Connection:
    """A path from ``q_from`` to ``q_to`` in the scanned C-space (or slice) that crosses no
    actuator singularity, or the singular sets that separate them.

    Args:
        mech: The mechanism.
        result: A scan of it (or of the slice holding both configurations), with its cover.
        q_from: The start (closes the loops and meets the scan's holds).
        q_to: The goal.
        graph: The aspect graph of ``result`` (built if not given).
        tol: Relative singular-value tolerance (default: the scan's).
        H: The nondimensional constraint Jacobians at the cover's samples, shape
            ``(n, nr, nv)``, if the caller has them (the scan's detection does); else
            computed.
        where: How to name the two configurations in messages.

    Raises:
        ConfigurationError: The aspects are not defined for this scan, or a configuration
            is actuator-singular or cannot be joined to the cover.
        StaleError: ``result`` was scanned before the mechanism's parameters changed.
    """
    from .exceptions import ConfigurationError

    graph = graph or aspect_graph(mech, result, tol)
    if graph.count is None:
        raise ConfigurationError(where[0], graph.reason or "aspects undefined")
    tol = float(result.options.get("tol", DEFAULT_TOL)) if tol is None else tol
    proj = _Projector(mech, result, tol)
    ends = []
    for q, w in zip((q_from, q_to), where, strict=True):
        sig = proj.values(q[None])[1]
        if sig[0] < tol:
            raise ConfigurationError(w, f"is actuator-singular (actuator σ_min {sig[0]:.2g} "
                                        f"< {tol:g}): it lies in no aspect")
        at = locate(mech, graph, proj, q)
        if at is None:
            raise ConfigurationError(w, "no cover sample is reachable from it by a regular "
                                        "straight continuation; scan finer (--resolution)")
        ends.append(at)
    (na, link_a), (nb, link_b) = ends
    la, lb = int(graph.labels[na]), int(graph.labels[nb])
    Q = np.asarray(result.cover.q)
    hold = tuple(result.hold)
    if la != lb:
        return _separated(mech, result, graph, q_from, q_to, la, lb, hold)
    adj: dict[int, list[tuple[int, float]]] = {}
    lengths = edge_lengths(mech, Q, graph.edges).tolist()
    for (i, j), c, w in zip(graph.edges.tolist(), graph.cut.tolist(), lengths, strict=True):
        if not c:
            adj.setdefault(i, []).append((j, w))
            adj.setdefault(j, []).append((i, w))
    sign = float(np.sign(graph.det[na]))
    for _ in range(200):
        nodes = _dijkstra(len(Q), adj, na, nb)
        if nodes is None:
            break
        samples = [q_from, *link_a]
        bad = None
        for u, v in itertools.pairwise(nodes):
            seg = proj.link(Q[u], Q[v], sign, PATH_STEP * graph.step)
            if seg is None:
                bad = (u, v)
                break
            samples += seg
        if bad is not None:  # drop the edge that failed and search again
            u, v = bad
            adj[u] = [(x, w) for x, w in adj[u] if x != v]
            adj[v] = [(x, w) for x, w in adj[v] if x != u]
            continue
        samples += [*list(reversed(link_b))[1:], q_to]  # the goal's link, walked back
        P = np.array(samples)
        _, sig = proj.values(P)
        return Connection(mech.name, True, P, sig, graph.count, la, lb, (),
                          f"connected in aspect {la} of {graph.count}: {len(P)} "
                          "configurations, none actuator-singular", hold)
    return Connection(mech.name, False, np.zeros((0, mech.nq)), np.zeros(0), graph.count,
                      la, lb, (), "both lie in one aspect of the cover, but no path of it "
                                  "could be densified regularly; scan finer", hold)


def _separated(mech: Mechanism, result: ScanResult, graph: AspectGraph, q_from: np.ndarray,
               q_to: np.ndarray, la: int, lb: int, hold: tuple[Hold, ...]) -> Connection:
    """The answer without a path: the actuator-singular sets of the scan bounding both
    aspects (else the start's)."""
    Q = np.asarray(result.cover.q)

    def boundary(label: int) -> np.ndarray:
        """Samples of the aspect with a cut edge."""
        e = graph.edges[graph.cut]
        ends = np.concatenate([e[graph.labels[e[:, 0]] == label, 0],
                               e[graph.labels[e[:, 1]] == label, 1]])
        return np.unique(ends)

    reach = 4 * graph.step
    found: dict[tuple[str, int], dict[str, Any]] = {}
    near_sets: list[set[tuple[str, int]]] = []
    for label in (la, lb):
        B = Q[boundary(label)]
        mine: set[tuple[str, int]] = set()
        for k, br in enumerate(result.singular_branches):
            if "actuator" not in br.types or not len(br.q) or not len(B):
                continue
            D = np.array([mech.distances(b, br.q) for b in B])
            if D.min() < reach:
                mine.add(("branch", k))
                if ("branch", k) not in found:
                    i = int(np.unravel_index(np.argmin(D), D.shape)[1])
                    found[("branch", k)] = {
                        "kind": "branch", "index": k, "types": list(br.types),
                        "actuator_singularity": br.actuator_singularity,
                        "gosselin_angeles": br.gosselin_angeles,
                        "q": mech.q_to_values(br.q[i])}
        for k, p in enumerate(result.singular_points):
            c = p.classification
            if "actuator" not in c.types or not len(B):
                continue
            qp = mech.q_from_values(c.q, "scan")
            if mech.distances(qp, B).min() < reach:
                mine.add(("point", k))
                found.setdefault(("point", k), {
                    "kind": "point", "index": k, "types": list(c.types),
                    "actuator_singularity": c.actuator_singularity,
                    "gosselin_angeles": c.gosselin_angeles, "q": dict(c.q)})
        near_sets.append(mine)
    both = near_sets[0] & near_sets[1]
    keys = sorted(both or near_sets[0])
    sets = tuple(found[k] for k in keys)
    same_component = bool(graph.components[graph.labels == la][0]
                          == graph.components[graph.labels == lb][0])
    if not same_component:
        why = (f"not connected: aspect {la} and aspect {lb} (of {graph.count}) lie on "
               "different connected components of the C-space as covered (no path at all)")
    else:
        why = (f"not connected: aspect {la} and aspect {lb} (of {graph.count}) are "
               "separated by the actuator singular set"
               + (f" ({len(sets)} of its sets bound them)" if sets else ""))
    return Connection(mech.name, False, np.zeros((0, mech.nq)), np.zeros(0), graph.count,
                      la, lb, sets, why, hold)


def aspect_of(mech: Mechanism, result: ScanResult, graph: AspectGraph, q: np.ndarray,
              tol: float | None = None) -> int | None:
    """The aspect of configuration ``q`` (``None``: actuator-singular, or not joined to the
    cover)."""
    if graph.count is None:
        return None
    tol = float(result.options.get("tol", DEFAULT_TOL)) if tol is None else tol
    at = locate(mech, graph, _Projector(mech, result, tol), q)
    return None if at is None else int(graph.labels[at[0]])
