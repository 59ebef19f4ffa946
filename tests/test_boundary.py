"""closedchain.scan.boundary, piece by piece: which cover curves end on a bound, which
boundaries the corners of others lead to, where boundaries cross the held values, and
which branches only repeat one traced already. (End to end, against geometry: the 3-RPR
free radius in tests/test_slices.py; the Delta's rims, its corner arc and its cover's
completeness in tests/test_delta_slice.py.)"""

from __future__ import annotations

import itertools
import math

import numpy as np
from conftest import MODELS

import closedchain as cc
from closedchain.holds import HoldEquations, parse_holds
from closedchain.scan import boundary
from closedchain.scan.boundary import (
    AT_BOUND,
    BOUND_MARGIN,
    held_crossings,
    limit_ends,
    new_arcs,
    trace_boundaries,
)
from closedchain.scan.cover import CoverBuilder, JointLimits
from closedchain.scan.detect import ON_CURVE, curve_distances
from closedchain.scan.results import SingularBranch

SPEC = MODELS / "three_rpr" / "three_rpr.toml"  # legs p1, p2, p3 with strokes 0.1-3.0 m
H = 2 * math.pi / 48


def pose(mech: cc.Mechanism, **values: float) -> np.ndarray:
    """A configuration (not assembled: only its joint values matter here)."""
    return mech.q_from_values({"r1": 0.0, "p1": 1.0, "s1": 0.0, "r2": 0.0, "p2": 1.0,
                               "r3": 0.0, "p3": 1.0, **values})


def test_limit_ends_are_the_open_curves_ends_on_a_bound():
    mech = cc.load(SPEC)
    near = 0.5 * AT_BOUND * H * mech.length_scale  # [m]: within the tolerance of a bound
    cov = CoverBuilder(mech)
    frames = np.zeros((3, mech.nv, 2))
    # open, ends at p1's upper stroke
    cov.add(np.array([pose(mech, p1=2.0), pose(mech, p1=2.5), pose(mech, p1=3.0)]), frames,
            closed=False)
    # closed: no ends, though two samples sit on p2's lower stroke
    cov.add(np.array([pose(mech, p2=0.1), pose(mech, p2=0.5), pose(mech, p2=0.1 + near)]),
            frames, closed=True)
    # open, on p3's lower stroke in its middle only, its last sample near p2's lower one
    cov.add(np.array([pose(mech, p3=0.2), pose(mech, p3=0.1), pose(mech, p2=0.1 + near)]),
            frames, closed=False)
    ends = limit_ends(mech, cov, H)
    assert sorted(ends) == [("p1", 1), ("p2", 0)]
    assert np.array_equal(ends[("p1", 1)], [pose(mech, p1=3.0)])
    assert np.array_equal(ends[("p2", 0)], [pose(mech, p2=0.1 + near)])


def branch(Q: np.ndarray, traced: str = "actuator") -> SingularBranch:
    return SingularBranch((traced,), None, None, (), False, traced, q=Q)


def test_new_arcs_drops_only_the_branches_that_repeat_one_of_their_type():
    """Both ways: a boundary branch that repeats a cover branch, and a cover branch that a
    boundary branch traced whole."""
    mech = cc.load(SPEC)
    L = mech.length_scale
    line = np.array([pose(mech, p1=1.0 + 0.8 * k * H * L) for k in range(10)])
    beside = np.array([pose(mech, p1=1.0 + 0.8 * k * H * L, p2=1.0 + 0.1 * H * L)
                       for k in range(10)])  # 0.1 h off the line
    longer = np.array([pose(mech, p1=1.0 + 0.8 * k * H * L) for k in range(13)])
    one_more = np.array([pose(mech, p1=1.0 + 0.8 * k * H * L) for k in range(11)])
    aside = np.array([pose(mech, p1=1.0 + 0.8 * k * H * L, p2=1.0 + H * L)
                      for k in range(10)])  # a step off the line
    old, other = branch(line), branch(aside)
    kept = new_arcs(mech, [old, other, branch(beside), branch(one_more), branch(longer),
                           branch(line, "end_effector")], 2, H)
    # the repeat 0.1 h beside the old one and the one a sample longer go; the branch
    # three samples longer (2.4 h) and the other type's stay; the old one, all of it on
    # the longer one, goes too, and the cover's branch a step aside stays
    assert [len(b.q) for b in kept] == [10, 13, 10]
    assert kept[0] is other
    assert [b.traced for b in kept] == ["actuator", "actuator", "end_effector"]


def test_joint_limits_with_a_margin_do_not_merge_with_those_without():
    """Lock-step calls merge by their limits' key (closedchain.lockstep): the boundary
    pass's limits, which allow BOUND_MARGIN past a bound, must not stand in for the
    cover's in a merged call, nor the other way round."""
    mech = cc.load(SPEC)
    assert JointLimits(mech).key == JointLimits(cc.load(SPEC)).key
    assert JointLimits(mech, BOUND_MARGIN).key == JointLimits(mech, BOUND_MARGIN).key
    assert JointLimits(mech).key != JointLimits(mech, BOUND_MARGIN).key


def test_boundaries_are_traced_from_the_corners_of_those_traced_before(monkeypatch):
    """A cover of one curve whose two ends lie on p3's upper stroke (the 3-RPR at yaw 0.5):
    p3's boundary is traced from them, and where it ends at p1's and p2's upper strokes
    (corners: two legs at 3.0 m), their boundaries are traced from there, each from a
    sample with both legs at their strokes to round-off. Without the corner rounds only
    p3's is."""
    mech = cc.load(SPEC)
    generic = cc.generic_ranks(mech)
    hold = parse_holds(["yaw=0.5"], mech)
    r = cc.scan(mech, generic, hold=hold)
    Q, curve = np.asarray(r.cover.q), np.asarray(r.cover.curve)
    p = {n: mech.joint_names.index(n) for n in ("p1", "p2", "p3")}
    cov = None
    for c in np.unique(curve):
        if r.cover.closed.get(int(c), False):
            continue
        cov = CoverBuilder(mech)
        cov.add(Q[curve == c], np.zeros((int((curve == c).sum()), mech.nv, 2)), closed=False)
        ends = limit_ends(mech, cov, r.cover.step)
        if sorted(ends) == [("p3", 1)] and len(ends[("p3", 1)]) == 2:
            break
    else:
        raise AssertionError("no cover curve with both ends on p3's upper stroke")

    def traced() -> dict[str, np.ndarray]:
        out = trace_boundaries(mech, generic, cov, r.cover.step,
                               JointLimits(mech, BOUND_MARGIN), {}, HoldEquations(mech, hold))
        return {k: mech.coordinates(np.array(b.q)) for k, b in out.items()}

    got = traced()
    assert sorted(got) == ["p1", "p2", "p3"]
    # and each boundary curve once: a corner's seed on a curve traced already is skipped
    # (p1's and p2's corners lead back to p3's boundary)
    out = trace_boundaries(mech, generic, cov, r.cover.step, JointLimits(mech, BOUND_MARGIN),
                           {}, HoldEquations(mech, hold))
    for name, b in out.items():
        Q, cur = np.array(b.q), np.array(b.curve)
        ids = np.unique(cur)
        for i, j in itertools.permutations(ids, 2):
            d = curve_distances(mech, Q[cur == i], Q[cur == j], b.closed.get(int(j), False))
            assert int((d > ON_CURVE * r.cover.step).sum()) >= 2, (name, i, j)
    for name in ("p1", "p2"):
        C = got[name]
        assert np.all(np.abs(C[:, p[name]] - 3.0) < 1e-9)  # on its own upper stroke
        assert np.min(np.abs(C[:, p["p3"]] - 3.0)) < 1e-9  # from a corner with p3's
    monkeypatch.setattr(boundary, "CORNER_ROUNDS", 0)
    assert sorted(traced()) == ["p3"]


def test_held_crossings_find_every_held_value_between_two_samples(monkeypatch):
    """held_crossings on a boundary curve of the Delta (its slice joint a1 turns freely):
    a pair of samples crosses the held values strictly between them, modulo 2π across
    ±π, and each crossing's guess is the nearer sample with a1 set to the value (the
    assembly stubbed: only the crossings are checked here)."""
    mech = cc.load(MODELS / "delta" / "delta.toml")
    monkeypatch.setattr(boundary, "assemble_guesses",
                        lambda mech, G, *a: (np.asarray(G), np.ones(len(G), dtype=bool)))
    a1 = [0.3, 1.0, 3.0, -3.0, -2.9]  # crosses pi/2 (near 1.0) and -pi (near -3.0)
    Q = np.array([mech.q_from_values({"a1": v}, require_all=False) for v in a1])
    bcov = CoverBuilder(mech)
    bcov.add(Q, np.zeros((len(Q), mech.nv, 1)), closed=False, group=1)
    grid = np.array([-math.pi, -math.pi / 2, 0.0, math.pi / 2])
    got = held_crossings(mech, {"s1x": bcov}, {}, "a1", grid, JointLimits(mech), {}, None)
    col = mech.joint_names.index("a1")
    assert sorted(k for k, _ in got) == [0, 3]
    for k, q in got:
        C = mech.coordinates(q[None])[0]
        assert abs(math.remainder(C[col] - grid[k], 2 * math.pi)) < 1e-12
    assert held_crossings(mech, {"s1x": bcov}, {"s1x": 4}, "a1", grid, JointLimits(mech),
                          {}, None) == []  # nothing after the samples seen already
