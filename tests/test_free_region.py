"""``free_fraction``: the batched growth of the singularity-free region equals the definition
run cell by cell (a plain breadth-first search, one assembly per cell from its neighbour),
for one actuator (grown along a line, many cells ahead at a time) and for two."""

from __future__ import annotations

import math
from collections import deque

import numpy as np
import pytest
from conftest import MODELS

import closedchain as cc
from closedchain import linalg
from closedchain.assembly import assemble, assemble_nominal
from closedchain.constraints import kinematics_batch
from closedchain.metrics.free_region import _grid_axes, free_region
from closedchain.scan import scan


def region_cell_by_cell(mech, generic, result, cells):
    """The module docstring's definition, one cell at a time: the region's size."""
    n = cells
    axes = _grid_axes(mech, n)
    step = [a[1] - a[0] for a in axes]
    periodic = [mech.joint(a).is_angle and not mech.joint(a).limited for a in mech.actuated]
    acols = [mech.joint_names.index(a) for a in mech.actuated]

    def cell_of(vals):
        out = []
        for k, v in enumerate(vals):
            i = round((v - axes[k][0]) / step[k])
            out.append(i % n if periodic[k] else min(max(i, 0), n - 1))
        return tuple(out)

    q0 = assemble_nominal(mech).q
    P = linalg.row_space(kinematics_batch(mech, q0[None], scaled=True).H[0], generic.constraint)
    S = linalg.selection(mech.actuated_v, mech.nv)

    def sign(q):
        H = kinematics_batch(mech, q[None], scaled=True).H[0]
        return np.sign(np.linalg.det(np.vstack([P.T @ H, S])))

    blocked = set()
    for p in result.singular_points:
        if "actuator" in p.classification.types:
            qp = mech.q_from_values(p.classification.q, "test")
            blocked.add(cell_of(mech.coordinates(qp[None])[0, acols]))
    for b in result.singular_branches:
        if "actuator" in b.types:
            A = mech.coordinates(b.q)[:, acols]
            for a0, a1 in zip(A, np.roll(A, -1, axis=0) if b.closed else A[1:], strict=False):
                d = a1 - a0
                d = np.where(periodic, (d + math.pi) % (2 * math.pi) - math.pi, d)
                for t in np.linspace(0, 1, max(2, int(np.abs(d / np.array(step)).max() * 3))):
                    blocked.add(cell_of(a0 + t * d))
    start = cell_of(mech.coordinates(q0[None])[0, acols])
    blocked.discard(start)
    s0 = sign(q0)

    def at(cell, guess):
        vals = {a: float(axes[k][cell[k]]) for k, a in enumerate(mech.actuated)}
        res = assemble(mech, mech.q_from_values(vals, "test", require_all=False, base=guess),
                       hold=mech.actuated, max_iter=40)
        if not res.is_closed() or mech.distance(guess, res.q) > 4 * max(step):
            return None
        return res.q if sign(res.q) == s0 else None

    region = {start: at(start, q0)}
    todo = deque([start])
    while todo:
        c = todo.popleft()
        for k in range(len(acols)):
            for d in (-1, 1):
                nb = list(c)
                nb[k] += d
                if periodic[k]:
                    nb[k] %= n
                elif not 0 <= nb[k] < n:
                    continue
                nb = tuple(nb)
                if nb in region or nb in blocked:
                    continue
                q = at(nb, region[c])
                if q is not None:
                    region[nb] = q
                    todo.append(nb)
    return len(region)


@pytest.mark.parametrize("spec, params, cells", [
    ("four_bar/crank_rocker.toml", {"crank": 0.7384615, "ground": 0.9}, 512),  # triple rocker
    ("four_bar/crank_rocker.toml", {"crank": 0.8410256, "ground": 0.4666667}, 512),  # 2 cranks
    ("four_bar/kite.toml", {}, 512),  # joint limits
    ("five_bar/five_bar.toml", {}, 24),  # two actuators
])
def test_free_region_equals_the_cell_by_cell_definition(spec, params, cells):
    mech = cc.load(MODELS / spec)
    if params:
        mech.set_parameters(params)
    generic = cc.generic_ranks(mech)
    result = scan(mech, generic)
    got = free_region(mech, generic, result, cells=cells)
    assert got["region_cells"] == region_cell_by_cell(mech, generic, result, cells)
    assert 0 < got["free_fraction"] <= 1


def test_a_cell_failing_ahead_does_not_end_the_line(monkeypatch):
    """One actuator: a cell that fails only in a batch ahead of the last cell reached (its
    guess extrapolated too far) is reached again from there; the region is the same."""
    import closedchain.metrics.free_region as fr

    mech = cc.load(MODELS / "four_bar/crank_rocker.toml")
    mech.set_parameters({"crank": 0.7384615, "ground": 0.9})  # a triple rocker: the arc
    generic = cc.generic_ranks(mech)  # ends at singularities both ways, no way round
    result = scan(mech, generic)
    whole = free_region(mech, generic, result)["region_cells"]
    real, failed = fr.assemble_batch, []

    def flaky(m, G, **kw):
        Q, res = real(m, G, **kw)
        if len(G) > 8 and not failed:  # the first batch ahead: its fifth cell fails
            res = res.copy()
            res[4] = 1.0
            failed.append(True)
        return Q, res

    monkeypatch.setattr(fr, "assemble_batch", flaky)
    assert free_region(mech, generic, result)["region_cells"] == whole
    assert failed
