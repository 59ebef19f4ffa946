"""assemble_batch: starts holding different joints, assembled as one batch."""

from __future__ import annotations

import numpy as np
from conftest import MODELS

import closedchain as cc
from closedchain.assembly import CLOSURE_TOL, assemble_batch


def test_held_rows_keep_their_joints_and_close_the_loops():
    """Each row keeps the joints its mask holds, exactly, and closes the loops; rows
    without a mask move every joint -- the same result as assembling each group alone
    with ``hold``."""
    mech = cc.load(MODELS / "four_bar" / "crank_rocker.toml")
    rng = np.random.default_rng(0)
    closed, r0 = assemble_batch(mech, mech.random_configurations(rng, 60))
    closed = closed[r0 <= CLOSURE_TOL][:30]  # reachable values of every joint
    G = mech.integrate_batch(closed, 0.3 * rng.normal(size=(30, mech.nv)))
    held = np.zeros((30, mech.nv), dtype=bool)
    j1, j3 = mech.joint("j1"), mech.joint("j3")
    held[:10, j1.idx_v] = True  # rows 0-9 hold j1, rows 10-19 hold j3, the rest nothing
    held[10:20, j3.idx_v] = True
    G[:20] = mech.set_values_batch(G[:20], ["j1", "j3"], mech.coordinates(closed[:20])[
        :, [0, 2]], where="test")  # the held values reachable
    Q, res = assemble_batch(mech, G, held_rows=held)
    G0 = mech.coordinates(mech.normalize_batch(G))
    X = mech.coordinates(Q)
    ok = res <= CLOSURE_TOL
    assert ok.sum() >= 25
    assert np.abs(X[:10, 0] - G0[:10, 0]).max() < 1e-12
    assert np.abs(X[10:20, 2] - G0[10:20, 2]).max() < 1e-12
    assert np.abs(X[20:] - G0[20:]).max(axis=1).min() > 1e-6  # free rows moved
    for rows, name in ((slice(0, 10), "j1"), (slice(10, 20), "j3"), (slice(20, 30), None)):
        alone, r_alone = assemble_batch(mech, G[rows], hold=[name] if name else [])
        np.testing.assert_allclose(mech.coordinates(alone), X[rows], atol=1e-9)
        np.testing.assert_array_equal(r_alone <= CLOSURE_TOL, ok[rows])
