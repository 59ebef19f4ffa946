"""closedchain.curves: samples ordered by curve, against the per-curve selection."""

from __future__ import annotations

import numpy as np

from closedchain.curves import curve_order


def test_curve_order_lists_each_curves_samples_in_their_order():
    """Interleaved ids (not starting at 0, with gaps): each curve's members are the samples
    with its id in sample order, its start, length and last position consistent."""
    rng = np.random.default_rng(0)
    curve = rng.choice([2, 5, 6, 11], size=60)
    co = curve_order(curve)
    assert co.ids.tolist() == [2, 5, 6, 11]
    for k, cid in enumerate(co.ids.tolist()):
        assert co.members(k).tolist() == np.flatnonzero(curve == cid).tolist()
        assert co.length[k] == np.sum(curve == cid)
        assert co.order[co.last[k]] == np.flatnonzero(curve == cid)[-1]
    assert sorted(co.order.tolist()) == list(range(60))


def test_curve_order_of_no_samples_and_of_one_curve():
    empty = curve_order(np.zeros(0, dtype=int))
    assert len(empty.order) == len(empty.ids) == len(empty.start) == 0
    one = curve_order(np.array([4, 4, 4]))
    assert one.ids.tolist() == [4] and one.start.tolist() == [0] and one.length.tolist() == [3]
