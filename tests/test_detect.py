"""Detection helpers: the vectorised joint values of branch samples, the candidates and runs
along the cover, distances to curves, and the merging of singular points."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import replace

import geometry as G
import numpy as np
import pytest
from conftest import MODELS

import closedchain as cc
from closedchain.assembly import assemble_nominal
from closedchain.classify import TYPES
from closedchain.scan import detect
from closedchain.scan.detect import (
    MIN_RUN,
    MINIMUM_THRESHOLD,
    SAME_POINT,
    candidates,
    merged_points,
    singular_runs,
    values_of_rows,
)
from closedchain.scan.results import ScanResult, SingularPoint
from closedchain.singular import ExtendedSystem


@pytest.mark.parametrize("spec", ["five_bar/five_bar.toml", "three_rpr/three_rpr.toml",
                                  "four_bar/crank_rocker.toml", "slider_crank/slider_crank.toml"])
def test_values_of_rows_is_q_to_values(spec):
    """The same dicts, to the bit, as Mechanism.q_to_values row by row (angles wrapped into
    the limits, continuous angles into (-π, π], including at ±π and at the limits)."""
    mech = cc.load(MODELS / spec)
    rng = np.random.default_rng(0)
    q0 = assemble_nominal(mech).q
    Q = [mech.integrate(q0, 4 * rng.normal(size=mech.nv)) for _ in range(200)]
    for j in mech.joints:  # a joint exactly at ±π, and at its limits
        for x in (math.pi, -math.pi, j.lower, j.upper, j.lower - 2 * math.pi):
            if not math.isfinite(x):
                continue
            q = q0.copy()
            if j.kind == "continuous":
                q[j.idx_q:j.idx_q + 2] = math.cos(x), math.sin(x)
            else:
                q[j.idx_q] = x
            Q.append(q)
    Q = np.array(Q)
    assert values_of_rows(mech, Q) == tuple(mech.q_to_values(q) for q in Q)


@pytest.mark.parametrize("spec", ["five_bar/five_bar.toml", "three_rpr/three_rpr.toml"])
def test_cover_manipulability_is_the_classifiers_volume(spec):
    """The scan's per-sample volume (|det B| / |det A| from the determinants it keeps)
    against classify's (the proper values of J G⁻¹ Jᵀ, Park & Kim eq. 4), at regular
    configurations."""
    from closedchain.assembly import assemble
    from closedchain.classify import classify_arrays
    from closedchain.scan.detect import sigmas

    mech = cc.load(MODELS / spec)
    g = cc.generic_ranks(mech)
    rng = np.random.default_rng(4)
    Q = np.array([r.q for r in (assemble(mech, mech.random_configuration(rng))
                                for _ in range(30)) if r.is_closed()])
    a = classify_arrays(mech, Q, g)
    regular = ~a.singular
    assert regular.sum() >= 10
    vol = sigmas(mech, g, Q, None)["manipulability"]
    np.testing.assert_allclose(vol[regular], a.volume[regular], rtol=1e-8)


def _candidates_curve_by_curve(sig, curve_ids, closed):
    """detect.candidates as it was written first, one curve at a time (the reference)."""
    out = []
    for cid in np.unique(curve_ids):
        idx = np.nonzero(curve_ids == cid)[0]
        if len(idx) < 2:
            continue
        wrap = closed.get(int(cid), False)
        for kind in TYPES:
            if kind not in sig:
                continue
            s = sig[kind][idx]
            mins = (s <= np.roll(s, 1)) & (s <= np.roll(s, -1)) & (s < MINIMUM_THRESHOLD)
            if not wrap:
                mins[0] = s[0] < min(MINIMUM_THRESHOLD, s[1])
                mins[-1] = s[-1] < min(MINIMUM_THRESHOLD, s[-2])
            out += [(kind, int(idx[i])) for i in np.nonzero(mins)[0]]
            det = sig.get(kind.replace("_space", "") + "_det") if kind != \
                "configuration_space" else None
            if det is not None:
                d = det[idx]
                nd = np.roll(d, -1)
                ch = np.sign(d) != np.sign(nd)
                if not wrap:
                    ch[-1] = False
                for i in np.nonzero(ch)[0]:
                    j = i if abs(d[i]) <= abs(nd[i]) else (i + 1) % len(idx)
                    out.append((kind, int(idx[j])))
    return out


@pytest.mark.parametrize("seed", range(6))
def test_candidates_equal_the_curve_by_curve_rule(seed):
    """detect.candidates, all curves at once, gives the detections and the order of the
    curve-by-curve rule: open and closed curves of 1, 2, 3 and more samples, interleaved
    curve ids, ties, NaN and exact zeros."""
    rng = np.random.default_rng(seed)
    lengths = [1, 2, 2, 3, 5, 40, 200, 1, 17]
    curve = np.concatenate([np.full(k, c) for c, k in enumerate(lengths)])
    curve = curve[rng.permutation(len(curve))] if seed % 2 else curve
    n = len(curve)
    closed = {c: bool(rng.integers(2)) for c in range(len(lengths))}
    sig = {"configuration_space": rng.uniform(0, 0.2, n),
           "actuator": np.round(rng.uniform(0, 0.2, n), 2),
           "actuator_det": rng.normal(size=n),
           "end_effector": rng.uniform(0, 0.2, n),
           "end_effector_det": np.round(rng.normal(size=n), 1)}
    sig["actuator"][rng.integers(n, size=5)] = np.nan
    sig["end_effector_det"][rng.integers(n, size=5)] = np.nan
    got = candidates(sig, curve, closed)
    assert got == _candidates_curve_by_curve(sig, curve, closed)
    assert len(got) > 20


def _runs_curve_by_curve(sig, curve_ids, closed, tol):
    """detect.singular_runs' intervals, every curve looked at and walked sample by sample
    (the reference)."""
    found = []
    cs = sig.get("configuration_space")
    for cid in np.unique(curve_ids).tolist():
        idx = np.nonzero(curve_ids == cid)[0]
        wrap = bool(closed.get(int(cid), False))
        for kind in TYPES:
            if kind not in sig:
                continue
            own = sig[kind] < tol
            low = own[idx].copy()
            if cs is not None and kind != "configuration_space":
                low |= cs[idx] < math.sqrt(tol)
            if low.all() and len(idx) >= MIN_RUN:
                if own[idx].sum() >= MIN_RUN:
                    found.append((kind, idx, wrap))
                continue
            # a closed curve is walked from its first sample above tol: no run wraps round
            first = int(np.argmin(low)) if wrap else 0
            run: list[int] = []
            for step in range(len(idx) + 1):
                k = (first + step) % len(idx)
                if step < len(idx) and low[k]:
                    run.append(int(idx[k]))
                    continue
                if len(run) >= MIN_RUN and own[run].sum() >= MIN_RUN:
                    found.append((kind, np.array(run), False))
                run = []
    out = []
    for kind, idx, wrap in found:
        mine = set(idx.tolist())
        if not any(len(mine & set(o.tolist())) >= 0.9 * len(mine) for _, o, _ in out):
            out.append((kind, idx, wrap))
    return out


@pytest.mark.parametrize("seed", range(4))
def test_singular_runs_skip_only_curves_that_cannot_hold_one(seed):
    """detect.singular_runs looks only at curves with MIN_RUN low samples of some type;
    its runs are those of looking at every curve: whole low curves, runs cut by high
    samples, runs of one type and of another, runs that wrap round a closed curve's start."""
    rng = np.random.default_rng(seed)
    lengths = [1, 2, 3, 4, 30, 60, 2, 45]
    curve = np.concatenate([np.full(k, c) for c, k in enumerate(lengths)])
    curve = curve[rng.permutation(len(curve))] if seed % 2 else curve
    n, tol = len(curve), 1e-6
    closed = {c: bool(rng.integers(2)) for c in range(len(lengths))}
    sig = {k: np.where(rng.uniform(size=n) < 0.5, 1e-9, 0.3)
           for k in ("configuration_space", "actuator", "end_effector")}
    sig["configuration_space"] = np.where(rng.uniform(size=n) < 0.1, 1e-9, 0.3)
    for c in (3, 5):  # curves low throughout
        sig["actuator"][curve == c] = 1e-9
    # curves near a C-space singular set (σ_cs < √tol, not < tol): on curve 4 σ_a is small
    # but above tol at all but two samples -- no actuator run; on curve 7 the samples of
    # σ_a < tol join into runs across the others
    for c in (4, 7):
        sig["configuration_space"][curve == c] = 1e-4
    four = np.flatnonzero(curve == 4)
    sig["actuator"][four] = 1e-3
    sig["actuator"][four[[3, 9]]] = 1e-9
    got = singular_runs(sig, curve, closed, tol)
    ref = _runs_curve_by_curve(sig, curve, closed, tol)
    assert [(k, i.tolist(), w) for k, i, w in got] == [(k, i.tolist(), w) for k, i, w in ref]
    assert len(got) >= 3
    assert not [i for k, i, _ in got if k == "actuator" and np.isin(i, four).any()]
    seven = np.flatnonzero(curve == 7)
    assert [i for k, i, _ in got if k == "actuator" and np.isin(i, seven).any()]


@pytest.mark.parametrize("spec", ["solo12_stance/solo12_stance.toml",
                                  "robotiq_2f85/robotiq_2f85.toml", "three_rpr/three_rpr.toml"])
def test_within_equals_the_distances_row_by_row(spec, monkeypatch):
    """Mechanism.within: the same answer as ``distances(q, Q) < r`` row by row, on a free
    flyer (its SE(3) logarithms only where the one-degree-of-freedom joints' part, a lower
    bound, leaves a pair in doubt), on mimic joints (Pinocchio row by row) and on 1-DoF
    joints; in blocks of a few rows too; with the pairs filtered first by one joint's gap
    (at the small radii) and without. And the joints' part never exceeds the distance."""
    from closedchain import mechanism

    mech = cc.load(MODELS / spec)
    rng = np.random.default_rng(6)
    Q = np.array([mech.random_configuration(rng) for _ in range(200)])
    Q[100:] = Q[:100] + 0.02 * rng.normal(size=Q[:100].shape)  # near pairs, as on a cover
    Q = mech.normalize_batch(Q)
    gap = mechanism.Mechanism._gap_pairs
    filtered: list[float] = []

    def spy(*args):
        pairs = gap(*args)
        if pairs is not None:
            filtered.append(args[-1])
        return pairs

    monkeypatch.setattr(mechanism.Mechanism, "_gap_pairs", staticmethod(spy))
    D = np.array([mech.distances(q, Q) for q in Q])
    lower = mech.joint_part_distances(Q, Q)
    if mech.vector_groups:
        assert lower is not None and (lower <= D * (1 + 1e-12) + 1e-15).all()
        free = any(j.kind == "free" for j in mech.joints)
        assert (lower < 0.999 * D).any() == free  # the free flyer's part left out
    else:
        assert lower is None
    for r in (0.05, float(np.quantile(D, 0.02)), float(np.quantile(D, 0.3)), 3.0):
        want = D < r
        assert 0 < want.sum()
        assert np.array_equal(mech.within(Q, Q[::-1], r), want[:, ::-1])
        with monkeypatch.context() as m:
            m.setattr(mechanism, "PAIR_BLOCK", 5 * len(Q) * Q.shape[1])
            assert np.array_equal(mech.within(Q, Q, r), want)
    assert filtered  # the one-joint gap filter took part (at the small radii)


@pytest.mark.parametrize("spec", ["solo12_stance/solo12_stance.toml", "delta/delta.toml",
                                  "three_rpr/three_rpr.toml"])
def test_within_at_the_radius_along_one_joint_and_across_the_half_turn(spec):
    """Mechanism.within where its filters are tight: pairs that differ along one joint
    alone by 0.97 and 1.03 times the radius (whichever joint the one-joint gap filter
    takes, some pairs' whole distance lies in it, and on Solo-12 the joints' part is all
    of it), and pairs on either side of a revolute joint's half turn, 0.6 radius apart
    (2π less that unwrapped): the same answer as the distances row by row."""
    mech = cc.load(MODELS / spec)
    rng = np.random.default_rng(9)
    r = 0.1
    base = np.array([mech.random_configuration(rng) for _ in range(40)])
    rows = [base]
    for j in mech.joints:
        if j.nq != 1:
            continue
        e = np.zeros(mech.nv)
        e[j.idx_v] = r / mech.v_scale[j.idx_v]
        for f in (0.97, 1.03):
            rows.append(mech.integrate_batch(base[:6], np.tile(f * e, (6, 1))))
        if j.kind == "revolute":  # ... and across the half turn
            a, b = base[6:9].copy(), base[6:9].copy()
            a[:, j.idx_q] = np.pi - 0.3 * e[j.idx_v]
            b[:, j.idx_q] = -np.pi + 0.3 * e[j.idx_v]
            rows += [a, b]
    Q = np.vstack(rows)
    D = np.array([mech.distances(q, Q) for q in Q])
    want = D < r
    assert len(Q) >= 64 and ((0.9 * r < D) & want).sum() >= 24  # pairs at the radius
    assert np.array_equal(mech.within(Q, Q, r), want)


@pytest.mark.parametrize("spec", ["delta/delta.toml", "three_rpr/three_rpr.toml"])
def test_within_blocks_equal_all_pairs(spec, monkeypatch):
    from closedchain import mechanism

    """Mechanism.within (the refinement's nearness of detections) forms the pairwise
    differences in blocks (bounded memory: the Delta's detections at a coarse resolution
    took gigabytes as one array): the same matrix as all pairs at once, with blocks of a
    few rows."""
    mech = cc.load(MODELS / spec)
    rng = np.random.default_rng(3)
    Q = np.array([mech.random_configuration(rng) for _ in range(300)])
    C = mech.coordinates(Q)
    full = mech.coordinate_distances(C[:, None, :], C[None, :, :])
    monkeypatch.setattr(mechanism, "PAIR_BLOCK", 7 * Q.shape[0] * C.shape[1])  # 7 rows a block
    for r in (0.3, 1.0, 3.0):
        got = mech.within(Q, Q, r)
        assert np.array_equal(got, full < r)
    assert 0 < (full < 1.0).sum() < full.size


def _solo12_slice(z: float, resolution: int = 8
                  ) -> tuple[cc.Mechanism, ScanResult, Callable[..., np.ndarray]]:
    """Solo-12 level at height ``z`` [m], scanned at ``resolution``, and the closed form of
    the curves where a leg is straight: ``circle(leg, Q)``, zero where the body position
    of ``Q``'s rows has ``leg`` straight."""
    import pinocchio as pin

    from closedchain.holds import parse_holds

    mech = cc.load(MODELS / "solo12_stance" / "solo12_stance.toml")
    model = mech.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, assemble_nominal(mech).q)

    def circle(leg: str, Q: np.ndarray) -> np.ndarray:
        place = [model.jointPlacements[model.getJointId(f"{leg}_{j}")].translation
                 for j in ("HAA", "HFE", "KFE")]
        foot = model.frames[model.getFrameId(f"{leg}_FOOT")]
        d = abs(place[1][1] + place[2][1] + foot.placement.translation[1])
        L = -place[2][2] - foot.placement.translation[2]
        body = np.column_stack([Q[:, 0], Q[:, 1], np.full(len(Q), z)])
        delta = data.oMf[model.getFrameId(f"{leg}_FOOT")].translation - place[0] - body
        return np.einsum("ij,ij->i", delta, delta) - d ** 2 - L ** 2

    hold = parse_holds(["roll=0", "pitch=0", "yaw=0", f"z={z}"], mech)
    return mech, cc.scan(mech, cc.generic_ranks(mech), hold=hold, resolution=resolution), \
        circle


@functools.cache
def _solo12_level() -> tuple[cc.Mechanism, ScanResult, Callable[..., np.ndarray]]:
    """:func:`_solo12_slice` at z = 0.172 m, ``--resolution 8``: scanned once a test
    process (the tests that take it only read it)."""
    return _solo12_slice(0.172)


def _level_end_effector_system() -> tuple[cc.Mechanism, ExtendedSystem, np.ndarray,
                                          Callable[..., np.ndarray]]:
    """:func:`_solo12_level`'s mechanism, the end-effector extended system of its slice
    (its holds' equations with it), its first branch's samples ``(n, nq)`` and the
    straight-leg circles."""
    from closedchain.holds import HoldEquations, parse_holds

    mech, result, circle = _solo12_level()
    hold = parse_holds(["roll=0", "pitch=0", "yaw=0", "z=0.172"], mech)
    system = ExtendedSystem(mech, "end_effector", result.generic, result.row_space,
                            HoldEquations(mech, hold))
    b = result.singular_branches[0]
    return mech, system, np.array([mech.q_from_values(c) for c in b.configurations]), circle


def _foot_over_haa(mech: cc.Mechanism, leg: str) -> np.ndarray:
    """The foot's position less its HAA joint's in the body frame, at the nominal [m]."""
    import pinocchio as pin

    model = mech.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, assemble_nominal(mech).q)
    return data.oMf[model.getFrameId(f"{leg}_FOOT")].translation \
        - model.jointPlacements[model.getJointId(f"{leg}_HAA")].translation


def _two_legs_straight(mech: cc.Mechanism, Q: np.ndarray,
                       circle: Callable[..., np.ndarray]) -> None:
    """Every row of ``Q`` has the two knees of a side straight, and its body on that side's
    circle (:func:`_solo12_slice`)."""
    knee = {leg: np.abs(np.sin(Q[:, mech.joint(f"{leg}_KFE").idx_q])) < 1e-6
            for leg in ("FL", "FR", "HL", "HR")}
    left, right = knee["FL"] & knee["HL"], knee["FR"] & knee["HR"]
    assert np.all(left | right)
    for leg, side in (("FL", left), ("HL", left), ("FR", right), ("HR", right)):
        assert np.all(np.abs(circle(leg, Q[side])) < 1e-8)


def test_solo12_slice_singular_curves_of_two_legs_at_once_are_traced_whole():
    """Solo-12's feet stand straight below its hips, so the front and hind legs of a side
    stretch straight at the same body positions: a level slice's end-effector singular
    set is where a side's two legs are straight at once, the circle |foot - HAA point|² -
    d² = (l1 + l2)² of the body position (d: the leg plane's offset from the HAA axis;
    link numbers from the URDF's placements, the feet from Pinocchio at the nominal).
    Along it [H; J_e] has a two-dimensional null space and the extended system's
    solutions are a surface (the curve times a circle of y); traced along the tangent
    that leaves y still, every such curve comes out closed, each sample on its circle
    with the two knees straight, and no detection is left a point."""
    mech, result, circle = _solo12_level()
    assert result.counts()["end_effector"]["points"] == 0
    assert len(result.singular_branches) >= 20
    for b in result.singular_branches:
        assert b.closed and b.types == ("end_effector",)
        Q = np.array([mech.q_from_values(c) for c in b.configurations])
        _two_legs_straight(mech, Q, circle)
        # the body moves along its circle (not y turning at one configuration): an arc of
        # more than a radian about the circle's centre (the foot's (x, y) less the HAA
        # point's, the same for both legs of a side) -- an arc, not always the whole
        # circle, as the other side's legs must reach their feet
        side = "FL" if abs(np.sin(Q[0, mech.joint("FL_KFE").idx_q])) < 1e-6 else "FR"
        centre = _foot_over_haa(mech, side)
        angle = np.sort(np.arctan2(Q[:, 1] - centre[1], Q[:, 0] - centre[0]))
        assert 2 * np.pi - np.diff(np.r_[angle, angle[0] + 2 * np.pi]).max() > 1.0


def test_solo12_slice_covers_every_leg_mode_and_each_singular_arc_once():
    """Each Solo-12 leg reaches its foot four ways (hip abduction two ways, knee two ways),
    so the level slice has 4⁴ = 256 sheets, and the cover must reach all of them (random
    seeds alone reached 224 at this resolution: closedchain.subchains). Its end-effector
    singular set, where one side's two legs are straight: per side, the straight legs'
    abductions (2 × 2) times the bent legs' abductions and knees (4 × 4), 64 arcs of the
    circle in joint space, 128 in all, bounded by the lens tips where the bent legs
    straighten too. Every arc is traced, and none twice: each closed branch runs along two
    (out with the bent knees one way, back the other), 64 branches.

    At this coarse resolution (the step h = π/4) a bent knee's two signs near the straight
    leg are closer than 2h: nearest samples within 2h took the arcs of one sign for the
    other's, and detections on different curves of one slice were passed over as one
    crossing; that code traced 100 of the 128 arcs here."""
    mech, result, circle = _solo12_level()
    Q = np.asarray(result.cover.q)
    cols = [c for leg in ("FL", "FR", "HL", "HR") for c in G.solo_leg_sides(mech, Q, leg)]
    assert len(np.unique(np.column_stack(cols), axis=0)) == 256
    arcs: list[tuple[object, ...]] = []
    for b in result.singular_branches:
        B = np.array([mech.q_from_values(c) for c in b.configurations])
        _two_legs_straight(mech, B, circle)
        left = bool(np.all(np.abs(np.sin(B[:, mech.joint("FL_KFE").idx_q])) < 1e-6))
        bent = ("FR", "HR") if left else ("FL", "HL")
        away = np.min([np.abs(np.sin(B[:, mech.joint(f"{leg}_KFE").idx_q])) for leg in bent],
                      axis=0) > 0.05  # (off the tips, where the bent knees turn over)
        sides = [G.solo_leg_sides(mech, B[away], leg) for leg in ("FL", "FR", "HL", "HR")]
        rows = np.column_stack([s[0] for s in sides] + [G.solo_leg_sides(mech, B[away], leg)[1]
                                                        for leg in bent])
        arcs += [(left, *r) for r in np.unique(rows, axis=0).tolist()]
    assert len(arcs) == len(set(arcs)) == 128
    assert len(result.singular_branches) == 64 and not result.singular_points


def test_detections_on_a_degenerate_extended_system_not_traced_stay_flagged_points(
        monkeypatch):
    """Where the degenerate system's curve tangent is not found (here: never), the
    detections on those curves stay points, each flagged ``untraced`` -- in the summary and
    through scan.json -- and still lie on the closed-form circles."""
    from closedchain.report import scan_text, stack_text
    from closedchain.scan.stack import SliceAxis, SliceStack

    monkeypatch.setattr(ExtendedSystem, "curve_tangents", lambda self, Z, J=None: (
        np.zeros((len(Z), self.n)), np.zeros(len(Z), dtype=bool)))
    mech, result, circle = _solo12_slice(0.172)
    Q = np.array([mech.q_from_values(p.classification.q) for p in result.singular_points])
    assert len(Q) > 50 and not result.singular_branches
    _two_legs_straight(mech, Q, circle)
    assert all(p.untraced for p in result.singular_points)
    assert f"note: {len(Q)} end-effector points were not traced: the extended system is " \
        "degenerate through them" in scan_text(result)
    stack = SliceStack(SliceAxis("z", 0.172, 0.172, 1), (result,))
    assert f"end-effector {len(Q)} points ({len(Q)} untraced) 0 branches" in stack_text(stack)
    back = ScanResult.from_json(result.to_json(mech), mech)
    assert all(p.untraced for p in back.singular_points)


def test_a_degenerate_cycle_closed_the_other_way_is_traced_once(monkeypatch):
    """Where the first way round a degenerate singular cycle fails short of its seed (here:
    its last samples cut off) and the other way closes, the closed piece is the curve:
    one lap, not the failed lap and the closed one joined (a branch of two laps, as at
    Solo-12's lowest slice at ``--resolution 12``), closed, through the seed, on the
    closed-form circles."""
    mech, system, Q, circle = _level_end_effector_system()
    Z = detect.newton_batch(system, system.start_batch(Q[:1]), tol=1e-13, max_iter=40)[0]
    T, ok = system.curve_tangents(Z)
    assert ok.all()
    h = 2 * math.pi / 8
    real, forward = detect.trace_many, T[0]
    calls: list[float] = []

    def short_first_way(system, Z, T, **kw):
        curves = real(system, Z, T, **kw)
        calls.append(float(T[0] @ forward))
        if calls[-1] > 0:  # the first way: a lap that fails short of the seed
            for c in curves:
                assert c.closed
                c.points, c.closed, c.end = c.points[:-2], False, "failed"
        return curves

    monkeypatch.setattr(detect, "trace_many", short_first_way)
    (curve, seeds), = detect._trace_degenerate(mech, system, Z, T, h, None)
    assert len(calls) == 2 and calls[0] > 0 > calls[1]  # both ways were traced
    assert seeds == [0] and curve.closed
    C = system.config_batch(np.array(curve.points))
    lap = real(system, Z, -T, h=h, max_points=5000, in_limits=None, tol=1e-12)[0]
    assert lap.closed and len(curve.points) == len(lap.points)  # one lap, the other way's
    assert min(mech.distances(Z[0, :mech.nq], C)) < 1e-12  # through the seed
    _two_legs_straight(mech, C, circle)


def test_a_degenerate_singular_curve_cut_by_a_limit_is_traced_both_ways_and_joined():
    """Solo-12's straight-leg curves of its level slice (above), cut by a bound on the
    body's x (a predicate in the joint limits' place): each seed's curve, traced one way
    to the bound and then the other way, comes out open, its samples in order through the
    seed -- the two pieces joined end to end -- every sample inside the bound, ends at the
    bound both ways, and still on the closed-form circles."""
    mech, system, Q, circle = _level_end_effector_system()
    start = Q[np.argmin(np.abs(Q[:, 0]))][None]  # the sample nearest x = 0
    Z = detect.newton_batch(system, system.start_batch(start), tol=1e-13, max_iter=40)[0]
    T, ok = system.curve_tangents(Z)
    assert ok.all()
    h = 2 * math.pi / 8
    bound = 0.5 * float(np.abs(Q[:, 0]).max())

    def inside(q: np.ndarray) -> bool:
        return bool(abs(q[0]) < bound)

    (curve, seeds), = detect._trace_degenerate(mech, system, Z, T, h, inside)
    assert seeds == [0] and not curve.closed and curve.end == "limit/limit"
    C = system.config_batch(np.array(curve.points))
    assert np.all(np.abs(C[:, 0]) < bound)
    assert np.abs(np.abs(C[[0, -1], 0]) - bound).max() < 0.02 * bound  # both ends at it,
    assert C[0, 0] * C[-1, 0] < 0  # one on each side
    assert mech.row_distances(C[:-1], C[1:]).max() < 1.5 * h  # in order: no jump at the join
    assert min(mech.distances(Z[0, :mech.nq], C)) < 1e-12  # through the seed
    _two_legs_straight(mech, C, circle)


@pytest.mark.parametrize("spec, along, across", [
    ("five_bar/five_bar.toml", "j1", "j2"),
    ("solo12_stance/solo12_stance.toml", "FL_KFE", "HR_HFE"),  # a free flyer: Lie groups
])
def test_curve_distances_measure_to_the_segments_not_the_samples(spec, along, across):
    """A point δ off the middle of a segment one radian long is δ from the polyline (the
    nondimensional distance: times the joints' scales), though farther from both samples;
    so too where the segment crosses ±π; and the closing segment counts only on a closed
    curve."""
    mech = cc.load(MODELS / spec)
    q0 = assemble_nominal(mech).q
    a_, c_ = mech.joint(along).idx_v, mech.joint(across).idx_v
    e_a, e_c = np.zeros(mech.nv), np.zeros(mech.nv)
    e_a[a_], e_c[c_] = 1.0, 1.0
    s_a, s_c = mech.v_scale[a_], mech.v_scale[c_]
    delta = 0.1
    angle = mech.coordinates(q0)[0, [j.name for j in mech.joints].index(along)]
    for start in (0.0, math.pi - 0.3 - angle):  # the second across π
        a = mech.integrate(q0, start * e_a)
        b = mech.integrate(a, 0.6 * e_a)
        if start and mech.joint(along).kind == "revolute":  # stored a turn back, as wrapped
            b[mech.joint(along).idx_q] -= 2 * math.pi
        p = mech.integrate(a, 0.3 * e_a + delta * e_c)
        C = np.array([a, b])
        d = detect.curve_distances(mech, np.array([p, a]), C, closed=False)
        assert d == pytest.approx([delta * s_c, 0.0], abs=1e-9)
        # the nearest sample is farther: the distance samples alone would give
        assert mech.distances(p, C).min() == pytest.approx(math.hypot(0.3 * s_a, delta * s_c))
    # a triangle a -> b -> c: p beside its closing side c -> a
    a, b = q0, mech.integrate(q0, e_a)
    c = mech.integrate(q0, e_c)
    p = mech.integrate(q0, 0.5 * e_c - delta * e_a)
    open_, closed = (detect.curve_distances(mech, p[None], np.array([a, b, c]), closed=k)[0]
                     for k in (False, True))
    assert closed == pytest.approx(delta * s_a, abs=1e-9)
    assert open_ > 1.5 * closed



@pytest.mark.parametrize("spec, along, across", [
    ("five_bar/five_bar.toml", "j1", "j2"),
    ("solo12_stance/solo12_stance.toml", "FL_KFE", "HR_HFE"),  # a free flyer: Lie groups
])
def test_polyline_distances_measure_to_each_polyline_apart(spec, along, across):
    """Two polylines a -> b and c -> d along one joint, with a gap b -> c: a point δ beside
    the gap's middle is as far as the nearest end, not δ (no segment bridges two
    polylines); a point beside a triangle's closing side is δ from it only when that
    triangle is closed, whatever the other polylines; and the distance to several is the
    smallest of the distances to each."""
    mech = cc.load(MODELS / spec)
    q0 = assemble_nominal(mech).q
    e_a, e_c = np.zeros(mech.nv), np.zeros(mech.nv)
    e_a[mech.joint(along).idx_v], e_c[mech.joint(across).idx_v] = 1.0, 1.0
    s_a, s_c = mech.v_scale[mech.joint(along).idx_v], mech.v_scale[mech.joint(across).idx_v]
    delta = 0.05
    a, b, c, d = (mech.integrate(q0, t * e_a) for t in (0.0, 0.4, 0.8, 1.2))
    p = mech.integrate(q0, 0.6 * e_a + delta * e_c)  # beside the gap
    gap = detect.polyline_distances(mech, p[None], [(np.array([a, b]), False),
                                                   (np.array([c, d]), False)])
    assert gap == pytest.approx([math.hypot(0.2 * s_a, delta * s_c)], abs=1e-9)
    # a triangle t0 -> t1 -> t2 away from the line, and r beside its closing side t2 -> t0
    t0 = mech.integrate(q0, 0.3 * e_c)
    t1, t2 = mech.integrate(t0, e_a), mech.integrate(t0, e_c)
    r = mech.integrate(t0, 0.5 * e_c - delta * e_a)
    tri = np.array([t0, t1, t2])
    for closed in (False, True):
        curves = [(np.array([a, b]), False), (tri, closed), (np.array([c, d]), True)]
        got = detect.polyline_distances(mech, np.array([p, r]), curves)
        each = np.min([detect.curve_distances(mech, np.array([p, r]), C, k)
                       for C, k in curves], axis=0)
        assert got == pytest.approx(each, abs=1e-12)
        assert (got[1] == pytest.approx(delta * s_a, abs=1e-9)) == closed
    assert np.all(np.isinf(detect.polyline_distances(mech, np.array([p, r]), [])))


@pytest.mark.parametrize("spec", ["solo12_stance/solo12_stance.toml", "five_bar/five_bar.toml"])
def test_polyline_distances_up_to_a_bound_are_the_same_below_it(spec):
    """``upto``: on Solo-12 (a free flyer) the SE(3) logarithms only for the pairs its
    joints' part of the difference leaves in doubt -- every distance below ``upto`` the
    same number, every other one not below it either, so each comparison with ``upto``
    comes out the same. Among the rows: points beside the middle of long segments (near
    the segment, far from both its ends: only the segments' bound keeps them), points
    round a polyline of one vertex (only the vertices' bound keeps them), the vertices
    themselves, and points far off; polylines that move the body as well as the joints
    (where the joints' part underestimates the most), open and closed."""
    mech = cc.load(MODELS / spec)
    rng = np.random.default_rng(8)
    q0 = assemble_nominal(mech).q
    curves = []
    for k in range(4):
        q, C = mech.integrate(q0, 0.3 * rng.normal(size=mech.nv)), []
        for _ in range(12):
            C.append(q)
            q = mech.integrate(q, 0.6 * rng.normal(size=mech.nv) / np.sqrt(mech.nv))
        curves.append((np.array(C), k % 2 == 1))
    lone = mech.integrate(q0, rng.normal(size=mech.nv))
    curves.append((lone[None], False))  # one vertex: only the vertices' bound keeps its rows
    around = []  # joints moved only (the bound all but exact), at distances 0.01-2, 7 % apart
    for r in np.geomspace(0.01, 2.0, 80):
        v = np.zeros(mech.nv)
        v[mech.joint_part_v] = rng.normal(size=len(mech.joint_part_v))
        around.append(mech.integrate(lone, r * v / np.linalg.norm(v * mech.v_scale)))
    beside = [mech.integrate(C[i], 0.5 * mech.wrapped_difference(C[i], C[i + 1])
                             + 0.01 * rng.normal(size=mech.nv))
              for C, _ in curves for i in range(0, len(C) - 1, 3)]
    Q = np.array([*beside, *around, *curves[0][0][:4],
                  *(mech.integrate(q0, rng.normal(size=mech.nv)) for _ in range(20))])
    full = detect.polyline_distances(mech, Q, curves)
    seg = [np.linalg.norm(mech.wrapped_difference(C[i], C[i + 1]) * mech.v_scale)
           for C, _ in curves for i in range(len(C) - 1)]
    for upto in (0.02, 0.25 * float(np.median(seg)), float(np.median(full)), 10.0):
        got = detect.polyline_distances(mech, Q, curves, upto=upto)
        below = full < upto * (1 + 1e-9)
        assert 0 < below.sum() or upto < 0.05
        assert np.array_equal(got[below], full[below])
        assert (got[~below] >= upto).all()
        one = detect.curve_distances(mech, Q, *curves[1], upto=upto)
        alone = detect.curve_distances(mech, Q, *curves[1])
        assert np.array_equal(one < upto, alone < upto) and np.array_equal(one > upto,
                                                                           alone > upto)
    if mech.vector_groups and not mech.scalar_joints:  # the middles: far from every vertex
        near = full[:len(beside)] < 0.3 * np.min(seg)
        vertex = np.array([mech.distances(q, np.vstack([C for C, _ in curves])).min()
                           for q in Q[:len(beside)]])
        assert (near & (vertex > 2 * full[:len(beside)])).sum() >= 3

def test_merged_points_add_only_the_points_not_found_already():
    """scan() merges the limit boundaries' singular points into the cover pass's: one
    within SAME_POINT of a point found already is that point, a farther one is new, and
    the merged points keep their records (the untraced flag included)."""
    mech = cc.load(MODELS / "three_rpr" / "three_rpr.toml")
    nominal = assemble_nominal(mech).q
    at_nominal = cc.classify(mech, nominal, cc.generic_ranks(mech))

    def point(q: np.ndarray, untraced: bool = False) -> SingularPoint:
        """A point's record at ``q`` (the nominal's classification: only q matters)."""
        return SingularPoint(replace(at_nominal, q=mech.q_to_values(q)), untraced=untraced)

    d = np.zeros(mech.nv)
    d[mech.joint_names.index("r1")] = 1.0
    again = mech.integrate(nominal, 0.1 * SAME_POINT * d)  # the same point, off by round-off
    other = mech.integrate(nominal, 100 * SAME_POINT * d)
    first = [point(nominal)]
    merged = merged_points(mech, first, [point(again), point(other, untraced=True)])
    assert len(merged) == 2
    assert merged[0] is first[0]
    assert merged[1].untraced
    assert mech.distance(mech.q_from_values(merged[1].classification.q), other) < 1e-12
    assert merged_points(mech, [], [point(nominal), point(again)]) == [point(nominal)]
