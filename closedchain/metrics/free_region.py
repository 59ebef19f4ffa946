"""``free_fraction`` and the manipulability over the singularity-free region.

* ``free_fraction`` -- of the actuated-coordinate workspace (cells of a grid over the
  actuated joints reached by the C-space), the fraction in the nominal assembly mode's
  connected region around the nominal pose that is free of actuator singularities. The region
  is grown from the nominal pose cell by cell, continuing the nominal assembly mode, and stops
  at the cells holding the scan's actuator singularities, where the locked Jacobian
  [Pᵀ H; S_a] changes sign, or where the mode cannot be continued.
* ``manipulability_min`` / ``manipulability_mean`` -- the manipulability volume (paper eq. 4,
  nondimensional) over that region.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from .. import linalg
from ..angles import wrap_difference
from ..assembly import CLOSURE_TOL, assemble_batch, assemble_nominal
from ..classify import GenericRanks
from ..constraints import kinematics_batch
from ..mechanism import Mechanism
from ..scan.results import ScanResult
from .base import Metric, register

KEYS = ("free_fraction", "manipulability_min", "manipulability_mean", "region_cells",
        "reachable_cells")


def _grid_axes(mech: Mechanism, n: int) -> list[np.ndarray]:
    axes = []
    for name in mech.actuated:
        j = mech.joint(name)
        if j.limited:
            axes.append(np.linspace(j.lower, j.upper, n))
        elif j.is_angle:
            axes.append(np.linspace(-math.pi, math.pi, n, endpoint=False))
        else:
            axes.append(np.linspace(-2 * mech.length_scale, 2 * mech.length_scale, n))
    return axes


def free_region(mech: Mechanism, generic: GenericRanks, result: ScanResult, *,
                cells: int | None = None) -> dict[str, Any]:
    """The singularity-free actuator-space region around the nominal pose (see module doc).

    Returns:
        ``free_fraction``, ``manipulability_min``, ``manipulability_mean``, ``region_cells``,
        ``reachable_cells`` (``None`` values where undefined: under- or redundantly actuated,
        actuated joints with several DoF, more than two actuators).
    """
    mech.check_current(generic.stamp, "the generic ranks")
    none: dict[str, Any] = dict.fromkeys(KEYS)
    na = mech.n_actuated
    if na != generic.mobility or na not in (1, 2) or any(mech.joint(a).nv != 1
                                                        for a in mech.actuated):
        return none
    n = cells or (result.options["resolution"] if na == 2 else 2 * result.options["resolution"])
    axes = _grid_axes(mech, n)
    step = [a[1] - a[0] for a in axes]
    periodic = [mech.joint(a).is_angle and not mech.joint(a).limited for a in mech.actuated]
    acols = [mech.joint_names.index(a) for a in mech.actuated]

    lo, width, wraps = np.array([a[0] for a in axes]), np.array(step), np.array(periodic)

    def cells_of(V: np.ndarray) -> set[tuple[int, ...]]:
        """The cells of the actuator values ``V`` ``(N, na)``: the nearest grid index per
        actuator (half to even, as ``round``), wrapped where periodic, else clamped."""
        i = np.round((V - lo) / width).astype(int)
        i = np.where(wraps, i % n, np.clip(i, 0, n - 1))
        return set(map(tuple, i.tolist()))

    def cell_of(vals: np.ndarray) -> tuple[int, ...]:
        (c,) = cells_of(np.asarray(vals)[None])
        return c

    reach = cells_of(mech.coordinates(result.cover.q)[:, acols])
    q0 = assemble_nominal(mech).q
    k0 = kinematics_batch(mech, q0[None], scaled=True)
    P = linalg.row_space(k0.H[0], generic.constraint)
    S = linalg.selection(mech.actuated_v, mech.nv)

    def det_signs(Q: np.ndarray) -> np.ndarray:
        """Signs of det [Pᵀ H; S_a] at the rows of Q (they change across an actuator
        singularity)."""
        H = kinematics_batch(mech, Q, scaled=True).H
        M = np.concatenate([np.einsum("rk,nrv->nkv", P, H),
                            np.broadcast_to(S, (len(Q), *S.shape))], axis=1)
        return np.sign(np.linalg.det(M))

    s0 = float(det_signs(q0[None])[0])
    if s0 == 0:
        return none
    start = cell_of(mech.coordinates(q0[None])[0, acols])
    # the actuator singularities the scan found exactly block the region (a sign test alone
    # misses a determinant that touches zero, e.g. at a bifurcation point)
    blocked: set[tuple[int, ...]] = set()
    for p in result.singular_points:
        if "actuator" in p.classification.types:
            qp = mech.q_from_values(p.classification.q, "metrics")
            blocked.add(cell_of(mech.coordinates(qp[None])[0, acols]))
    for b in result.singular_branches:
        if "actuator" not in b.types:
            continue
        # every cell the branch's chords pass: k points a chord (linspace's values)
        A = mech.coordinates(b.q)[:, acols]
        A1 = np.roll(A, -1, axis=0) if b.closed else A[1:]
        A0 = A[:len(A1)]
        if not len(A0):
            continue
        D = A1 - A0
        D = np.where(wraps, wrap_difference(D), D)
        ks = np.maximum(2, (np.abs(D / width).max(axis=1) * 3).astype(int))
        pair = np.repeat(np.arange(len(D)), ks)
        j = np.arange(int(ks.sum())) - np.repeat(np.cumsum(ks) - ks, ks)
        t = j * (1.0 / (ks[pair] - 1))
        t[j == ks[pair] - 1] = 1.0
        blocked |= cells_of(A0[pair] + t[:, None] * D[pair])
    blocked.discard(start)
    region: dict[tuple[int, ...], np.ndarray] = {}
    reach_step = 4 * max(step)

    def at(cells: list[tuple[int, ...]], guesses: np.ndarray, near: bool = True
           ) -> list[np.ndarray | None]:
        """Each cell's configuration continued from its guess (its neighbour's in the
        region): assembled with the actuators at the cell, with the nominal determinant
        sign and (``near``) within ``reach_step`` of the guess; ``None`` where not (all
        cells in one batch)."""
        idx = np.array(cells, dtype=int).reshape(len(cells), na)
        G = mech.set_values_batch(guesses, mech.actuated, np.column_stack(
            [axes[k][idx[:, k]] for k in range(na)]))
        Q, res = assemble_batch(mech, G, hold=mech.actuated, max_iter=40)
        ok = res <= CLOSURE_TOL
        if near:
            ok &= mech.row_distances(guesses, Q) <= reach_step
        if ok.any():
            ok[ok] = det_signs(Q[ok]) == s0
        return [Q[i] if ok[i] else None for i in range(len(cells))]

    (q_start,) = at([start], q0[None])
    if q_start is None:
        return none
    region[start] = q_start
    if na == 1:
        _grow_line(mech, generic, region, start, n, step[0], periodic[0], blocked, reach_step,
                   at)
    # grown breadth first, a whole front at a time: each cell from the first cell of the
    # front next to it, and where that fails from the next one, and so on
    front = [start] if na > 1 else []
    while front:
        cand: dict[tuple[int, ...], list[np.ndarray]] = {}
        for c in front:
            for k in range(na):
                for d in (-1, 1):
                    nb = list(c)
                    nb[k] += d
                    if periodic[k]:
                        nb[k] %= n
                    elif not 0 <= nb[k] < n:
                        continue
                    nb_t = tuple(nb)
                    if nb_t not in region and nb_t not in blocked:
                        cand.setdefault(nb_t, []).append(region[c])
        r = 0
        while True:
            todo = [c for c, ps in cand.items() if c not in region and len(ps) > r]
            if not todo:
                break
            got = at(todo, np.array([cand[c][r] for c in todo]))
            for c, q in zip(todo, got, strict=True):
                if q is not None:
                    region[c] = q
            r += 1
        front = [c for c in cand if c in region]
    reach |= set(region)
    Q = np.array(list(region.values()))
    out = dict(none)
    out["region_cells"] = len(region)
    out["reachable_cells"] = len(reach)
    out["free_fraction"] = len(region) / len(reach)
    if mech.ee_frame_id is not None and generic.end_effector:
        kin = kinematics_batch(mech, Q, scaled=True)
        T = linalg.null_bases(kin.H, generic.constraint)
        vol = linalg.manipulability_volume(T[:, mech.actuated_v, :], kin.J_e @ T,
                                           generic.end_effector)
        vol = vol[np.isfinite(vol)]
        if len(vol):
            out["manipulability_min"] = float(vol.min())
            out["manipulability_mean"] = float(vol.mean())
    return out


#: Cells of a one-actuator line assembled in one batch, ahead of the last one reached.
AHEAD = 32


def _grow_line(mech: Mechanism, generic: GenericRanks, region: dict[tuple[int, ...], np.ndarray],
               start: tuple[int, ...], n: int, cell_step: float, periodic: bool,
               blocked: set[tuple[int, ...]], reach_step: float,
               at: Callable[..., list[np.ndarray | None]]) -> None:
    """One actuator: the region is an arc of cells, grown from ``start`` both ways.

    The next :data:`AHEAD` cells of each way are assembled together, each from the last
    configuration reached moved on along the C-space tangent (first) or by the last step
    (then), once per cell; the cells up to the first that fails (not assembled, farther
    than ``reach_step`` from the one before it, another determinant sign) join the region,
    and that way goes on from the last of them. A way ends at a blocked cell, one in the
    region already, or one that fails even from the configuration next to it (as the
    breadth-first growth of two actuators would try it)."""
    H = kinematics_batch(mech, region[start][None], scaled=True).H[0]
    t = linalg.null_bases(H[None], generic.constraint)[0, :, 0] / mech.v_scale
    a = mech.actuated_v[0]
    if abs(t[a]) < 1e-12:
        return
    ends: dict[int, tuple[int, np.ndarray, np.ndarray]] = {
        d: (start[0], region[start], d * cell_step * t / t[a]) for d in (-1, 1)}
    while ends:
        cells: list[tuple[int, ...]] = []
        guesses: list[np.ndarray] = []
        runs: list[tuple[int, int, bool]] = []
        for d, (i0, q, v) in ends.items():
            k, cut = 0, False
            for j in range(1, AHEAD + 1):
                i = i0 + d * j
                if periodic:
                    i %= n
                if not 0 <= i < n or (i,) in region or (i,) in blocked or (i,) in cells:
                    cut = True
                    break
                cells.append((i,))
                guesses.append(mech.integrate(q, j * v))
                k += 1
            runs.append((d, k, cut))
        if not cells:
            return
        got = at(cells, np.array(guesses), near=False)
        far = _far_from_previous(mech, got, runs, ends, reach_step)
        nxt: dict[int, tuple[int, np.ndarray, np.ndarray]] = {}
        pos = 0
        for d, k, cut in runs:
            i0, prev, v = ends[d]
            before = prev
            moved = False  # the first cell came from a step of its own
            for j in range(k):
                qj = got[pos + j]
                if qj is None or (mech.distance(prev, qj) > reach_step if moved
                                  else far[pos + j]):
                    if j:  # ahead of a cell reached: go on from there next time
                        cut = False
                        break
                    # the next cell itself: from the last configuration, as one step would
                    (qj,) = at([cells[pos]], prev[None])
                    if qj is None:
                        cut = True
                        break
                    moved = True
                region[cells[pos + j]] = qj
                before, i0, prev = prev, cells[pos + j][0], qj
            if prev is not ends[d][1]:
                v = mech.difference(before, prev)
            pos += k
            if not cut:
                nxt[d] = (i0, prev, v)
        ends = nxt


def _far_from_previous(mech: Mechanism, got: list[np.ndarray | None],
                       runs: list[tuple[int, int, bool]],
                       ends: dict[int, tuple[int, np.ndarray, np.ndarray]], reach_step: float
                       ) -> list[bool]:
    """Per cell of the runs of :func:`_grow_line`: whether its configuration lies farther than
    ``reach_step`` from the one before it in its run (the way's last one for the first
    cell), all in one batch; ``True`` where either is missing."""
    far = [True] * len(got)
    A: list[np.ndarray] = []
    B: list[np.ndarray] = []
    where: list[int] = []
    pos = 0
    for d, k, _ in runs:
        prev = ends[d][1]
        for j in range(k):
            qj = got[pos + j]
            if qj is None:
                break
            A.append(prev)
            B.append(qj)
            where.append(pos + j)
            prev = qj
        pos += k
    if where:
        for i, f in zip(where, (mech.row_distances(np.array(A), np.array(B)) > reach_step
                                ).tolist(), strict=True):
            far[i] = f
    return far


@register
class FreeRegion(Metric):
    name = "free_region"
    version = 2  # 2: the region grown a front at a time (each cell's guess: its first
    # neighbour in the front, not the first one dequeued)
    keys = KEYS

    def compute(self, mech: Mechanism, generic: GenericRanks, result: ScanResult
                ) -> dict[str, Any]:
        return free_region(mech, generic, result)
