"""The lock-step tracer on plane curves with closed forms (circles, a lemniscate, a line cut
by limits): :func:`closedchain.continuation.trace_linked` must give each curve once, whole and
in order, however many seeds share it, and in fewer lock-steps the more seeds there are."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest

from closedchain import continuation
from closedchain.continuation import RowLimits, trace_linked, trace_many

H = 2 * math.pi / 48  # the scan's step at its default mobility-2 resolution


class Flat:
    """A :class:`~closedchain.continuation.BatchSystem`'s operations in a flat space, its
    points their own configurations."""

    def retract_batch(self, Z: np.ndarray, dZ: np.ndarray) -> np.ndarray:
        return Z + dZ

    def diff_batch(self, Z0: np.ndarray, Z1: np.ndarray) -> np.ndarray:
        return Z1 - Z0

    def q_part_batch(self, dZ: np.ndarray) -> np.ndarray:
        return dZ

    def config_batch(self, Z: np.ndarray) -> np.ndarray:
        return Z


class PlaneCurve(Flat):
    """F(x, y) = 0 in the plane as a :class:`~closedchain.continuation.BatchSystem`."""

    n = 2
    cheap_jacobian = True
    normal_equations = True

    def __init__(self, f: Callable[[np.ndarray, np.ndarray], np.ndarray],
                 grad: Callable[[np.ndarray, np.ndarray], np.ndarray]) -> None:
        self.f, self.grad = f, grad
        self.evaluations = 0  # batched calls: each lock-step makes a few

    def evaluate_batch(self, Z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        self.evaluations += 1
        return self.f(Z[:, 0], Z[:, 1])[:, None], self.grad(Z[:, 0], Z[:, 1])[:, None, :]

    def residual_batch(self, Z: np.ndarray) -> np.ndarray:
        self.evaluations += 1
        return self.f(Z[:, 0], Z[:, 1])[:, None]


def circle(cx: float = 0.0, r: float = 1.0) -> PlaneCurve:
    return PlaneCurve(lambda x, y: (x - cx) ** 2 + y ** 2 - r ** 2,
                      lambda x, y: np.stack([2 * (x - cx), 2 * y], axis=-1))


def ellipse(a: float, b: float) -> PlaneCurve:
    return PlaneCurve(lambda x, y: (x / a) ** 2 + (y / b) ** 2 - 1,
                      lambda x, y: np.stack([2 * x / a ** 2, 2 * y / b ** 2], axis=-1))


def lemniscate() -> PlaneCurve:
    """Bernoulli's (x² + y²)² = 2(x² − y²): two lobes crossing at right angles at 0."""
    return PlaneCurve(
        lambda x, y: (x ** 2 + y ** 2) ** 2 - 2 * (x ** 2 - y ** 2),
        lambda x, y: np.stack([4 * x * (x ** 2 + y ** 2) - 4 * x,
                               4 * y * (x ** 2 + y ** 2) + 4 * y], axis=-1))


def turning(P: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """The signed angle steps about ``centre`` between consecutive rows of ``P`` [rad]."""
    a = np.unwrap(np.arctan2(P[:, 1] - centre[1], P[:, 0] - centre[0]))
    return np.diff(a)


def seeds_on(a: np.ndarray, *, cx: float = 0.0, r: float = 1.0) -> np.ndarray:
    return np.column_stack([cx + r * np.cos(a), r * np.sin(a)])


@pytest.mark.parametrize("n_seeds", [1, 3, 12, 40])
def test_seeds_on_one_circle_give_it_once_whole_and_in_order(n_seeds):
    rng = np.random.default_rng(n_seeds)
    sysm = circle()
    out = trace_linked(sysm, seeds_on(rng.uniform(-math.pi, math.pi, n_seeds)), h=H)
    assert len(out) == 1
    lk = out[0]
    assert lk.curve.closed and lk.curve.end == "closed"
    assert sorted(lk.seeds) == list(range(n_seeds))
    P = np.array(lk.curve.points)
    assert np.abs(np.hypot(P[:, 0], P[:, 1]) - 1).max() < 1e-10  # on the circle
    steps = turning(np.vstack([P, P[:1]]), np.zeros(2))
    # one way round, no step back, no gap, no overlap: the turns add up to one full turn
    assert (np.sign(steps) == np.sign(steps[0])).all()
    assert np.abs(steps).max() < 1.3 * H
    assert abs(abs(steps.sum()) - 2 * math.pi) < 1e-9
    T = np.array(lk.curve.tangents)
    assert (np.einsum("ij,ij->i", T[1:], P[1:] - P[:-1]) > 0).all()  # tangents point on


def test_tracers_that_cross_in_a_step_are_trimmed_back():
    """14 seeds evenly round: neighbours 3.4 h apart, so facing tracers pass each other in
    their second step; their overlap is cut, and the curve never steps back."""
    a = np.linspace(0, 2 * math.pi, 14, endpoint=False) + 0.2
    (lk,) = trace_linked(circle(), seeds_on(a), h=H)
    P = np.array(lk.curve.points)
    steps = turning(np.vstack([P, P[:1]]), np.zeros(2))
    assert lk.curve.closed and (np.sign(steps) == np.sign(steps[0])).all()
    assert abs(abs(steps.sum()) - 2 * math.pi) < 1e-9


def test_more_seeds_take_fewer_lock_steps():
    one, many = circle(), circle()
    trace_linked(one, seeds_on(np.array([0.3])), h=H)
    trace_linked(many, seeds_on(np.linspace(0, 2 * math.pi, 16, endpoint=False) + 0.3), h=H)
    # one seed: half the circle per head, ≈ 24 lock-steps; sixteen: about one each
    assert many.evaluations * 6 < one.evaluations


def test_the_predictor_follows_the_curvature():
    """The predictor bends the tangent step by the tangent's last turn, so on a circle it
    lands O(h³) from the curve and the corrector's chord steps converge in fewer
    evaluations (a straight tangent step, O(h²) off: 7 a sample)."""
    sysm = circle()
    c = trace_many(sysm, np.array([[1.0, 0.0]]), np.array([[0.0, 1.0]]), h=H)[0]
    P = np.array(c.points)
    assert c.closed and np.abs(np.hypot(P[:, 0], P[:, 1]) - 1).max() < 1e-10
    assert sysm.evaluations < 4.5 * len(c.points)


def test_a_curve_steps_onto_a_limit_instead_of_bisecting_towards_it():
    """Tracing the circle up to the limit y ≤ 0.5: told where a straight move leaves the
    limits (``RowLimits.fraction``), the tracer takes the step that reaches it -- its last
    sample as close to it as bisection's, in fewer lock-steps."""
    def inside(Q: np.ndarray) -> np.ndarray:
        return Q[:, 1] <= 0.5

    def fraction(Q0: np.ndarray, Q1: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(Q1[:, 1] > 0.5, (0.5 - Q0[:, 1]) / (Q1[:, 1] - Q0[:, 1]), 1.0)
        return np.clip(t, 0.0, 1.0)

    ends = {}
    for name, limits in (("bisect", RowLimits(inside)), ("step", RowLimits(inside, fraction))):
        sysm = circle()
        c = trace_many(sysm, np.array([[1.0, 0.0]]), np.array([[0.0, 1.0]]), h=H,
                       in_limits=limits)[0]
        assert c.end == "limit"
        ends[name] = (sysm.evaluations, 0.5 - c.points[-1][1])
    for _, gap in ends.values():
        assert 0 <= gap < H / 64
    assert ends["step"][0] + 8 < ends["bisect"][0]  # ≥ 2 lock-steps fewer


def two_circles(cx: float, r: float) -> PlaneCurve:
    """The unit circle about 0 and the circle of radius ``r`` about (``cx``, 0), as one
    equation: the product of theirs."""
    def f(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return (x ** 2 + y ** 2 - 1) * ((x - cx) ** 2 + y ** 2 - r ** 2)

    def grad(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        a, b = x ** 2 + y ** 2 - 1, (x - cx) ** 2 + y ** 2 - r ** 2
        return np.stack([2 * x * b + 2 * (x - cx) * a, 2 * y * b + 2 * y * a], axis=-1)

    return PlaneCurve(f, grad)


def test_two_circles_and_their_seeds():
    sysm = two_circles(3.0, 1.0)
    a = np.linspace(0.1, 2 * math.pi, 5, endpoint=False)
    Z = np.vstack([seeds_on(a), seeds_on(a + 0.5, cx=3.0)])
    out = trace_linked(sysm, Z, h=H)
    assert sorted(sorted(lk.seeds) for lk in out) == [[0, 1, 2, 3, 4], [5, 6, 7, 8, 9]]
    for lk in out:
        P = np.array(lk.curve.points)
        c = np.array([0.0 if lk.seeds[0] < 5 else 3.0, 0.0])
        assert lk.curve.closed
        assert np.abs(np.hypot(*(P - c).T) - 1).max() < 1e-10
        assert abs(abs(turning(np.vstack([P, P[:1]]), c).sum()) - 2 * math.pi) < 1e-9


@pytest.mark.parametrize("gap", [0.2, 0.3, 0.5])
@pytest.mark.parametrize("turn", [0.0, 1.0, math.pi])
def test_circles_closer_than_a_step_are_two_curves(gap, turn):
    """Two circles ``gap`` steps apart, one seed on each (``turn`` apart round the centre):
    heads of the two meet side by side, tangents and chord nearly along one line, and a
    seed passed over for its neighbour lies within 0.75 h of the other circle's samples.
    Neither makes them one curve (before, one 'closed' curve of half of each, or one circle
    alone): each circle is traced whole, on its own."""
    sysm = two_circles(0.0, 1 + gap * H)
    Z = np.vstack([seeds_on(np.array([0.3])), seeds_on(np.array([0.3 + turn]), r=1 + gap * H)])
    out = trace_linked(sysm, Z, h=H)
    assert sorted(sorted(lk.seeds) for lk in out) == [[0], [1]]
    for lk in out:
        P = np.array(lk.curve.points)
        r = 1.0 if lk.seeds == [0] else 1 + gap * H
        assert lk.curve.closed and np.abs(np.hypot(P[:, 0], P[:, 1]) - r).max() < 1e-10
        assert abs(abs(turning(np.vstack([P, P[:1]]), np.zeros(2)).sum()) - 2 * math.pi) < 1e-9


class DoubleLap(Flat):
    """(x, y, u, v) with (u + iv)² = ε²(x + iy) and u² + v² = ε²: as (u, v) goes once round
    its circle of radius ε, (x, y) goes twice round the unit circle. After one lap the
    curve is 2ε from where it started, moving the same way."""

    n = 4
    cheap_jacobian = True
    normal_equations = True

    def __init__(self, eps: float) -> None:
        self.e2 = eps ** 2

    def residual_batch(self, Z: np.ndarray) -> np.ndarray:
        x, y, u, v = Z.T
        return np.column_stack([u ** 2 - v ** 2 - self.e2 * x, 2 * u * v - self.e2 * y,
                                u ** 2 + v ** 2 - self.e2])

    def evaluate_batch(self, Z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        x, _, u, v = Z.T
        o, z = np.ones_like(x), np.zeros_like(x)
        J = np.stack([np.stack([-self.e2 * o, z, 2 * u, -2 * v], axis=-1),
                      np.stack([z, -self.e2 * o, 2 * v, 2 * u], axis=-1),
                      np.stack([z, z, 2 * u, 2 * v], axis=-1)], axis=1)
        return self.residual_batch(Z), J


def test_a_curve_that_winds_twice_is_not_closed_after_one_lap():
    """Back within 0.75 h of its start and moving the same way after one lap -- but on a
    parallel strand 2ε = 0.4 h off: the tracer goes on round the second lap."""
    eps = 0.2 * H
    sysm = DoubleLap(eps)
    seed = np.array([[1.0, 0.0, eps, 0.0]])
    (lk,) = trace_linked(sysm, seed, h=H)
    P = np.array(lk.curve.points)
    assert lk.curve.closed and np.abs(sysm.residual_batch(P)).max() < 1e-10
    # (u, v) once round: the samples' angles about its centre add up to a full turn
    assert abs(abs(turning(np.vstack([P[:, 2:], P[:1, 2:]]), np.zeros(2)).sum())
               - 2 * math.pi) < 1e-9
    assert abs(abs(turning(np.vstack([P[:, :2], P[:1, :2]]), np.zeros(2)).sum())
               - 4 * math.pi) < 1e-9


def test_groups_are_traced_apart():
    a = np.linspace(0, 2 * math.pi, 8, endpoint=False)
    out = trace_linked(circle(), seeds_on(a), np.arange(8) % 2, h=H)
    assert sorted(sorted(lk.seeds) for lk in out) == [[0, 2, 4, 6], [1, 3, 5, 7]]
    assert all(lk.curve.closed for lk in out)


def test_an_open_curve_ends_at_its_limits_both_ways():
    sysm = PlaneCurve(lambda x, y: y - 0.5, lambda x, y: np.stack(
        [np.zeros_like(x), np.ones_like(y)], axis=-1))
    rng = np.random.default_rng(3)
    Z = np.column_stack([rng.uniform(-1.5, 1.5, 7), np.full(7, 0.5)])
    out = trace_linked(sysm, Z, h=H, in_limits=lambda Q: np.abs(Q[:, 0]) < 2)
    assert len(out) == 1
    lk = out[0]
    assert not lk.curve.closed and lk.curve.end == "limit/limit"
    x = np.array(lk.curve.points)[:, 0]
    dx = np.diff(x)
    assert (np.sign(dx) == np.sign(dx[0])).all() and np.abs(dx).max() < 1.3 * H
    assert 2 - H / 32 < max(abs(x[0]), abs(x[-1])) and min(abs(x[0]), abs(x[-1])) > 2 - H


def test_a_tightly_curved_ellipse_with_dense_seeds_is_one_curve():
    """Seeds about a step apart where the curve turns through tens of degrees per step:
    the tangents at neighbouring seeds differ by more than 25°, their chord does not."""
    a, b = 1.0, 0.45  # radius of curvature b²/a ≈ 1.5 H at (±1, 0): 37° a step
    sysm = ellipse(a, b)
    t = np.linspace(0, 2 * math.pi, 60, endpoint=False) + 0.01
    out = trace_linked(sysm, np.column_stack([a * np.cos(t), b * np.sin(t)]), h=H)
    assert len(out) == 1 and out[0].curve.closed
    P = np.array(out[0].curve.points)
    steps = turning(np.vstack([P, P[:1]]), np.zeros(2))
    assert abs(abs(steps.sum()) - 2 * math.pi) < 1e-9
    assert (np.sign(steps) == np.sign(steps[0])).all()


def dumbbell(a: float, b: float, w: float, k: float) -> tuple[PlaneCurve, Callable]:
    """y² = g(x), g(x) = (x + a)(b − x)(w² + k x⁴)/(ab): a closed curve over −a ≤ x ≤ b whose
    two strands pass within 2√g(x) of each other, 2w at x = 0 (a narrow neck), between a
    large bulb on the left and a small one on the right. Returns it and g."""
    def g(x: np.ndarray) -> np.ndarray:
        return (x + a) * (b - x) * (w ** 2 + k * x ** 4) / (a * b)

    def dg(x: np.ndarray) -> np.ndarray:
        return ((b - a - 2 * x) * (w ** 2 + k * x ** 4) + (x + a) * (b - x) * 4 * k * x ** 3
                ) / (a * b)

    return PlaneCurve(lambda x, y: y ** 2 - g(x),
                      lambda x, y: np.stack([-dg(x), 2 * y], axis=-1)), g


@pytest.mark.parametrize("w, k, xs", [(0.02, 2.0, 0.1), (0.009, 1.0, 0.0)])
def test_a_curve_that_passes_its_start_the_other_way_goes_on(w, k, xs):
    """A seed on a dumbbell's neck, whose other strand passes 0.36 h (0.14 h) away: the head
    that goes round the small bulb comes back along that strand -- near its start, but
    moving the other way -- and must go on round the large bulb, not call the curve closed
    there. (The 0.14 h neck is below the chord offset's 0.15 h, so there only the direction
    tells the strands apart; at 0.36 h the head passes where the flaring strands' tangents
    are more than 25° apart, and the offset is not measured either. Narrower necks are
    below what a step of h resolves: the corrector lands on the other strand now and
    then.)"""
    a, b = 1.5, 0.9
    sysm, g = dumbbell(a, b, w=w, k=k)
    seed = np.array([[xs, math.sqrt(g(xs))]])
    assert 2 * seed[0, 1] < 0.75 * H  # the premise: the other strand within the "back" radius
    out = trace_linked(sysm, seed, h=H)
    assert len(out) == 1 and out[0].curve.closed
    P = np.array(out[0].curve.points)
    assert np.abs(sysm.f(P[:, 0], P[:, 1])).max() < 1e-10
    # both bulbs, both strands: every point of the curve lies near a sample
    x = np.linspace(-a, b, 4001)
    ref = np.vstack([np.column_stack([x, s * np.sqrt(g(x))]) for s in (1, -1)])
    assert np.linalg.norm(ref[:, None] - P[None], axis=2).min(axis=1).max() < 0.75 * H
    # no jump (where two heads met, the pieces join within 1.25 h and a trimmed step)
    assert np.linalg.norm(np.diff(P, axis=0), axis=1).max() < 1.5 * H
    # one way round: from strand to strand only round the bulbs, never across the neck
    y = np.append(P[:, 1], P[0, 1])
    assert (np.sign(y[1:]) != np.sign(y[:-1])).sum() == 2

def test_the_lemniscate_is_covered_through_its_crossing():
    """Seeds on both lobes: every point of the figure eight lies near a sample, every sample
    lies on it, and no curve jumps (consecutive samples within 1.3 h)."""
    sysm = lemniscate()
    s = np.linspace(0, 2 * math.pi, 2000, endpoint=False)  # x = √2 cos s / (1 + sin² s)
    ref = np.column_stack([math.sqrt(2) * np.cos(s), math.sqrt(2) * np.cos(s) * np.sin(s)]
                          ) / (1 + np.sin(s) ** 2)[:, None]
    seeds = ref[[150, 420, 700, 1300, 1650, 1900]]
    out = trace_linked(sysm, seeds, h=H)
    P = np.vstack([np.array(lk.curve.points) for lk in out])
    assert np.abs(sysm.f(P[:, 0], P[:, 1])).max() < 1e-10
    d = np.linalg.norm(ref[:, None] - P[None], axis=2).min(axis=1)
    assert d.max() < 0.75 * H
    for lk in out:
        Q = np.array(lk.curve.points)
        assert np.linalg.norm(np.diff(Q, axis=0), axis=1).max() < 1.3 * H
    assert sorted(i for lk in out for i in lk.seeds) == list(range(6))


@pytest.mark.parametrize("spec", ["five_bar/five_bar.toml", "three_rpr/three_rpr.toml",
                                  "slider_crank/slider_crank.toml"])
def test_joint_bound_keeps_every_pair_within_the_radius(spec):
    """The linking hook's prefilter (continuation._maybe_within on joint_bound) keeps every
    pair of configurations whose distance -- the loop system's metric and the extended
    system's q-part difference alike -- is below r, and passes most of the others over:
    each joint's share (Mechanism.coordinate_gap) is a lower bound of the whole."""
    from conftest import MODELS

    import closedchain as cc
    from closedchain import continuation
    from closedchain.classify import generic_ranks
    from closedchain.singular import ExtendedSystem

    mech = cc.load(MODELS / spec)
    rng = np.random.default_rng(3)
    base = mech.nominal()
    Q = np.array([mech.integrate(base, rng.normal(size=mech.nv) * rng.uniform(0.01, 3.0))
                  for _ in range(300)])
    ia, ib = np.triu_indices(len(Q), 1)
    loops = continuation.LoopSystem(mech)
    ext = ExtendedSystem(mech, "actuator", generic_ranks(mech))
    Z = ext.start_batch(Q)
    C = loops.metric[0](Q)
    d_loop = loops.metric[1](C[ia], C[ib])
    d_ext = np.linalg.norm(ext.q_part_batch(ext.diff_batch(Z[ia], Z[ib])), axis=1)
    for system, d in ((loops, d_loop), (ext, d_ext)):
        B = system.bound[0](system.config_batch(Z if system is ext else Q))
        for r in (0.05, 0.3, 1.0):
            kept = continuation._maybe_within(system.bound[1], B, ia, B, ib, r)
            assert np.all(kept[d < r])
            assert kept.sum() < 0.8 * len(kept) or (d < r).mean() > 0.5
    gaps = np.array([mech.coordinate_gap(C[ia, c], C[ib, c], c) for c in range(C.shape[1])])
    assert np.all(gaps <= d_loop * (1 + 1e-12) + 1e-15)


def test_history_pages_hold_every_sample_of_every_curve():
    """The tracer's history keeps each curve's samples in pages (memory follows the samples
    traced, not curves × the longest curve): appended in the tracer's ragged order, every
    sample reads back where the dense rows would have it."""
    rng = np.random.default_rng(5)
    K, c, nt = 9, 4, 3
    hist = continuation._History(K, c, nt)
    rows: list[list[np.ndarray]] = [[] for _ in range(K)]
    tans: list[list[np.ndarray]] = [[] for _ in range(K)]
    rate = ((np.arange(K) + 1) / K) ** 2  # curves of a few samples to hundreds
    for step in range(300):
        idx = np.arange(K) if step == 0 else np.flatnonzero(rng.random(K) < rate)
        C, T = rng.normal(size=(len(idx), c)), rng.normal(size=(len(idx), nt))
        hist.append(idx, C, T)
        for r, k in enumerate(idx.tolist()):
            rows[k].append(C[r])
            tans[k].append(T[r])
    n = np.array([len(r) for r in rows])
    assert n.min() < continuation._PAGE < 4 * continuation._PAGE < n.max()
    assert np.array_equal(hist.n, n)
    assert hist.used == sum(-(-n // continuation._PAGE))  # no page beyond the samples
    got = hist.configs(np.arange(K), int(n.max()))
    for k in range(K):
        assert np.array_equal(got[k, :n[k]], np.array(rows[k]))
        j = rng.integers(0, n[k], size=5)
        assert np.array_equal(hist.tangent(np.full(5, k), j), np.array(tans[k])[j])


class MetricPlane(PlaneCurve):
    """A plane curve with the joint-value metric the tracer's rejoin check vectorises."""

    def __init__(self, *args) -> None:
        super().__init__(*args)
        self.largest = 0  # elements of the largest block of history compared at once

        def distance(Ca: np.ndarray, Cb: np.ndarray) -> np.ndarray:
            self.largest = max(self.largest, Cb.size)
            return np.sqrt(((Cb - Ca) ** 2).sum(-1))

        self.metric = (lambda Q: np.array(Q, dtype=float), distance)


def test_rejoin_in_blocks_equals_all_at_once(monkeypatch):
    """_rejoined compares each curve's new sample with all its history in blocks of bounded
    size (the Delta's 11,000 curves beside a few long ones took gigabytes at once): the same
    earlier samples found with blocks of a few curves as with one block; a new sample near
    an earlier one moving the other way is not a rejoin."""
    rng = np.random.default_rng(8)
    system = MetricPlane(circle().f, circle().grad)
    K = 40
    hist = continuation._History(K, 2, 2)
    lengths = rng.integers(1, 200, size=K)
    lengths[:3] = continuation._RECENT + np.arange(3)  # 0, 1 and 2 samples to compare
    a = [np.linspace(0, 2 * math.pi * rng.uniform(0.3, 1.2), n) for n in lengths]
    for s in range(int(lengths.max())):
        idx = np.flatnonzero(lengths > s)
        t = np.array([a[k][s] for k in idx])
        hist.append(idx, np.column_stack([np.cos(t), np.sin(t)]),
                    np.column_stack([-np.sin(t), np.cos(t)]))
    idx = rng.permutation(K)[:30]
    t = rng.uniform(0, 2 * math.pi, size=len(idx))
    Zn = np.column_stack([np.cos(t), np.sin(t)]) + rng.normal(scale=0.01, size=(len(idx), 2))
    Tq = np.column_stack([-np.sin(t), np.cos(t)]) * rng.choice([-1.0, 1.0], size=(len(idx), 1))
    idx[:3], Zn[:3], Tq[:3] = [0, 1, 2], [1.0, 0.0], [0.0, 1.0]  # back at their first sample
    whole = continuation._rejoined(system, hist, [], idx, Zn, Tq, H)
    assert whole[:3].tolist() == [-1, 0, 0]
    assert (whole >= 0).sum() >= 5 and (whole < 0).sum() >= 5
    for block in (1, 2 * 150, 2 * 7 * 150):
        monkeypatch.setattr(continuation, "PAIR_BLOCK", block)
        system.largest = 0
        assert np.array_equal(continuation._rejoined(system, hist, [], idx, Zn, Tq, H), whole)
        assert system.largest <= max(block, 2 * int(lengths.max()))  # one curve at least
    # the reference: each curve alone, all its samples before the recent ones
    for r, k in enumerate(idx.tolist()):
        m = hist.n[k] - continuation._RECENT
        if m <= 0:
            assert whole[r] == -1
            continue
        C = hist.configs(np.array([k]), m)[0]
        d = np.sqrt(((C - Zn[r]) ** 2).sum(-1))
        j = int(np.argmin(d))
        b = hist.tangent(np.array([k]), np.array([j]))[0]
        same = Tq[r] @ b > 0.9 * np.linalg.norm(Tq[r]) * np.linalg.norm(b)
        assert whole[r] == (j if d[j] < 0.5 * H and same else -1)


def test_head_values_follow_the_heads_that_moved():
    """The linking hook's per-head values are kept between lock-steps and computed again
    only where a head's sample or tangent changed: after any sequence of moves they equal
    the values computed afresh for every head."""
    rng = np.random.default_rng(2)
    system = MetricPlane(circle().f, circle().grad)
    bs = continuation.as_batch(system)
    heads = continuation._HeadValues(bs, system.metric[0])
    Z, T = rng.normal(size=(50, 2)), rng.normal(size=(50, 2))
    for _ in range(6):
        got = heads.at(Z, T)
        fresh = continuation._HeadValues(bs, system.metric[0]).at(Z.copy(), T.copy())
        for g, f in zip(got, fresh, strict=True):
            assert (g is None) == (f is None)
            if g is not None:
                assert np.array_equal(g, f)
        moved = rng.random(50) < 0.2
        Z[moved] += rng.normal(size=(moved.sum(), 2))  # in place, as the tracer does
        T[rng.random(50) < 0.1] *= -1.0


def test_a_trace_past_its_memory_budget_stops_with_a_clear_error(monkeypatch):
    """Past the budget (CLOSEDCHAIN_TRACE_GB, on the process's resident memory) the tracer
    raises TooLarge, naming the samples, the memory and the way out, instead of driving
    the machine into swap; within it, the same curves as without one; a budget that is not
    a positive number is refused by name."""
    from closedchain.exceptions import ClosedChainError, TooLarge

    rss = continuation.resident_gib()
    assert rss is not None and 0.01 < rss < 8  # this process, read from /proc
    system = circle()
    seeds = seeds_on(np.linspace(0, 2 * math.pi, 12, endpoint=False))
    tangents = np.column_stack([-seeds[:, 1], seeds[:, 0]])
    free = trace_many(system, seeds, tangents, h=H)
    memory = iter(np.linspace(rss, rss + 1.0, 1000))  # a process growing as it traces
    monkeypatch.setattr(continuation, "resident_gib", lambda: float(next(memory)))
    monkeypatch.setenv("CLOSEDCHAIN_TRACE_GB", str(rss + 0.004))
    with pytest.raises(TooLarge) as info:
        trace_many(system, seeds, tangents, h=H)
    assert info.value.gib > rss + 0.004 and 12 <= info.value.samples < 12 * 8
    assert "--resolution" in str(info.value) and "CLOSEDCHAIN_TRACE_GB" in str(info.value)
    monkeypatch.setenv("CLOSEDCHAIN_TRACE_GB", str(rss + 2.0))
    got = trace_many(system, seeds, tangents, h=H)
    assert [len(c.points) for c in got] == [len(c.points) for c in free]
    for bad in ("-1", "zero", "nan", "inf"):
        monkeypatch.setenv("CLOSEDCHAIN_TRACE_GB", bad)
        with pytest.raises(ClosedChainError, match="CLOSEDCHAIN_TRACE_GB"):
            trace_many(system, seeds, tangents, h=H)


def test_check_budget_counts_what_is_about_to_be_allocated(monkeypatch):
    """The cover's frames of a whole round (a few nv² numbers a sample) are checked before
    they are allocated: resident memory plus the allocation against the budget."""
    from closedchain.exceptions import TooLarge

    rss = continuation.resident_gib()
    assert rss is not None
    monkeypatch.setenv("CLOSEDCHAIN_TRACE_GB", str(rss + 0.5))
    continuation.check_budget(10, 0.1 * 2**30)
    with pytest.raises(TooLarge) as info:
        continuation.check_budget(10, 1.0 * 2**30)
    assert info.value.samples == 10 and info.value.gib > rss + 0.9


def test_newton_batch_gives_up_rows_that_go_past_their_reach():
    """``reach``: a row whose iterates move farther than it from their start stops, not
    converged (the refinement's rows that would land outside its radius anyway); rows
    that converge within it get exactly what they get without it."""
    from conftest import MODELS

    import closedchain as cc
    from closedchain.continuation import LoopSystem, newton_batch

    mech = cc.load(MODELS / "four_bar" / "crank_rocker.toml")
    system = LoopSystem(mech)
    q = cc.assemble(mech, mech.nominal()).q
    rng = np.random.default_rng(4)
    near = mech.integrate(q, 1e-3 * rng.normal(size=mech.nv))  # a small correction away
    far = mech.integrate(q, 0.5 * rng.normal(size=mech.nv))    # a large one
    Z = np.array([q, near, far])
    Z0, n0, ok0 = newton_batch(system, Z, tol=1e-12, max_iter=40)
    assert ok0.all()
    moved = np.linalg.norm(system.q_part_batch(system.diff_batch(Z, Z0)), axis=1)
    reach = 0.5 * (moved[1] + moved[2])  # between the near row's correction and the far's
    assert moved[1] < reach < moved[2]
    Z1, n1, ok1 = newton_batch(system, Z, tol=1e-12, max_iter=40, reach=reach)
    assert ok1.tolist() == [True, True, False]
    assert np.array_equal(Z1[:2], Z0[:2]) and np.array_equal(n1[:2], n0[:2])


class Lines(Flat):
    """F(x) = ((x - a)^p, (x - b)^p) for each row's own (a, b, p). With p = 1 its
    least-squares solution x = (a + b)/2 leaves |F| = |a - b|/√2, a zero only where a = b;
    with a = b and p = 3, Gauss–Newton converges onto it linearly (x → 2x/3: |F| falls
    0.3-fold an iterate). Counts each row's evaluations."""

    n = 2  # x and the row's tag
    cheap_jacobian = True
    normal_equations = False

    def __init__(self, a: np.ndarray, b: np.ndarray, p: np.ndarray) -> None:
        self.a, self.b, self.p = a, b, p
        self.evaluations = np.zeros(len(a), dtype=int)  # per row

    def residual_batch(self, Z: np.ndarray) -> np.ndarray:
        # (a row that stops leaves the batch: each row's offsets are found by its tag, its
        # index, in Z[:, 1], which no step changes)
        i = Z[:, 1].astype(int)
        np.add.at(self.evaluations, i, 1)
        x = Z[:, 0]
        return np.column_stack([(x - self.a[i]) ** self.p[i], (x - self.b[i]) ** self.p[i]])

    def evaluate_batch(self, Z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        i = Z[:, 1].astype(int)
        x, p = Z[:, 0], self.p[i]
        J = np.zeros((len(Z), 2, 2))
        J[:, 0, 0] = p * (x - self.a[i]) ** (p - 1)
        J[:, 1, 0] = p * (x - self.b[i]) ** (p - 1)
        return self.residual_batch(Z), J


def test_newton_batch_gives_up_rows_whose_residual_levels_off_above_zero():
    """``stall``: Gauss–Newton on an inconsistent system settles at once on its
    least-squares point and stays there, |F| constant and nonzero; with ``stall`` such a
    row stops after :data:`~closedchain.continuation.STALL_WINDOW` iterates, not after
    ``max_iter``, not converged either way. Rows that converge -- at once, or slowly
    through residuals above the floor -- get what they get without ``stall``, and a
    residual that levels off below the floor is not given up."""
    from closedchain.continuation import STALL_FLOOR, STALL_WINDOW, newton_batch

    # consistent; far from it; just off it (below the floor); slow (x³: 2x/3 an iterate)
    a = np.array([0.0, 0.0, 0.0, 0.0])
    b = np.array([0.0, 0.3, 0.1 * STALL_FLOOR, 0.0])
    p = np.array([1, 1, 1, 3])
    Z = np.column_stack([np.ones(4), np.arange(4.0)])
    runs = {}
    for stall in (False, True):
        s = Lines(a, b, p)
        Zs, nrm, ok = newton_batch(s, Z, tol=1e-13, max_iter=40, stall=stall)
        runs[stall] = (Zs, nrm, ok, s.evaluations)
    (Z0, n0, ok0, ev0), (Z1, n1, ok1, ev1) = runs[False], runs[True]
    assert ok0.tolist() == ok1.tolist() == [True, False, False, True]
    for i in (0, 2, 3):
        assert np.array_equal(Z0[i], Z1[i]) and n0[i] == n1[i] and ev0[i] == ev1[i]
    np.testing.assert_allclose(Z1[1, 0], 0.15)  # the least-squares point
    np.testing.assert_allclose(n1[1], 0.3 / math.sqrt(2))
    # without stall the inconsistent row runs all 40 iterations; with it, the window's
    assert ev0[1] - ev1[1] >= 40 - STALL_WINDOW
