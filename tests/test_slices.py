"""Slices (``scan --hold``): the planar 3-RPR at constant orientation against the geometry
of its legs, and bad holds.

The 3-RPR's actuator (Type II) singularities are where the three leg lines are concurrent
(or parallel): det[d_i, A_i × d_i] = 0 with d_i = B_i − A_i the leg vectors. At constant
orientation that is a conic in the platform position (Sefrioui & Gosselin 1995). Everything
here is computed from that formula and the platform geometry, not by the code under test.
"""

from __future__ import annotations

import importlib
import itertools
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import MODELS
from geometry import free_disk, segments_distance
from processes import default_sigint, kill_all, left_behind, live_processes
from scipy.optimize import brentq, minimize

import closedchain as cc
from closedchain.cli import main
from closedchain.holds import parse_holds
from closedchain.scan import zones
from closedchain.scan.cover import JointLimits
from closedchain.scan.detect import curve_distances
from closedchain.scan.stack import SliceAxis, shares

SPEC = MODELS / "three_rpr" / "three_rpr.toml"
A = np.array([(0.0, 0.0), (1.591, 0.0), (0.0, 1.0)])
_TH = 0.882603
Bp = np.array([(0.0, 0.0), (1.704, 0.0), (2.084 * math.cos(_TH), 2.084 * math.sin(_TH))])
STROKE = (0.1, 3.0)
YAW = 0.5
CENTRE = np.array([0.6, 0.9])  # the nominal pose's B1


def legs(x: float, y: float, yaw: float) -> np.ndarray:
    """Leg vectors d_i = B_i − A_i for a platform pose (rows)."""
    c, s = math.cos(yaw), math.sin(yaw)
    B = np.array([x, y]) + Bp @ np.array([[c, s], [-s, c]])
    return B - A


def locus(x: float, y: float, yaw: float = YAW) -> float:
    """det[d_i, A_i × d_i] with unit d_i: zero where the leg lines are concurrent."""
    d = legs(x, y, yaw)
    n = np.linalg.norm(d, axis=1, keepdims=True)
    if n.min() < 1e-12:  # a leg of length zero: no line
        return math.nan
    u = d / n
    M = np.column_stack([u, A[:, 0] * u[:, 1] - A[:, 1] * u[:, 0]])
    return float(np.linalg.det(M))


def reachable(x: float, y: float, yaw: float = YAW, margin: float = 0.0) -> bool:
    n = np.linalg.norm(legs(x, y, yaw), axis=1)
    return bool(np.all((n > STROKE[0] + margin) & (n < STROKE[1] - margin)))


def locus_points(n: int = 161, yaw: float = YAW, margin: float = 0.03) -> np.ndarray:
    """Points of the locus inside the reachable slice (by ``margin`` [m] of stroke), by root
    finding on vertical and horizontal lines."""
    out = []
    grid = np.linspace(-3.2, 3.2, n)
    fine = np.linspace(-3.2, 3.2, 801)
    for c in grid:
        for vertical in (True, False):
            def f(t: float, c: float = c, vertical: bool = vertical) -> float:
                return locus(c, t, yaw) if vertical else locus(t, c, yaw)
            vals = [f(t) for t in fine]
            for t0, t1, f0, f1 in zip(fine[:-1], fine[1:], vals[:-1], vals[1:], strict=True):
                if f0 * f1 < 0:  # (NaN compares false)
                    t = brentq(f, t0, t1, xtol=1e-12)
                    p = (c, t) if vertical else (t, c)
                    # a true root, not the jump where a leg vector passes through zero
                    if abs(locus(*p, yaw)) < 1e-9 and reachable(*p, yaw, margin=margin):
                        out.append(p)
    return np.array(out)


def locus_distance(yaw: float = YAW, n: int = 81) -> float:
    """The distance from the nominal B1 to the reachable locus at ``yaw``, minimised on the
    locus by SLSQP from the locus points nearest it, the legs kept within their strokes
    (the nearest point may be where a leg reaches one)."""
    pts = locus_points(n, yaw, margin=0.0)
    d = np.linalg.norm(pts - CENTRE, axis=1)
    best = math.inf

    def strokes(p: np.ndarray) -> np.ndarray:
        n = np.linalg.norm(legs(*p, yaw), axis=1)
        return np.concatenate([n - STROKE[0], STROKE[1] - n])

    for p0 in pts[np.argsort(d)[:8]]:
        res = minimize(lambda p: float(np.sum((p - CENTRE) ** 2)), p0, method="SLSQP",
                       constraints=[{"type": "eq", "fun": lambda p: locus(*p, yaw)},
                                    {"type": "ineq", "fun": strokes}],
                       options={"ftol": 1e-14, "maxiter": 200})
        if res.success and reachable(*res.x, yaw, margin=-1e-9):
            best = min(best, float(np.sqrt(res.fun)))
    return best


@pytest.fixture(scope="module")
def sliced():
    mech = cc.load(SPEC)
    hold = parse_holds([f"yaw={YAW}"], mech)
    return mech, cc.scan(mech, hold=hold)


def platform(mech: cc.Mechanism, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """B1 positions and platform yaws from the joint values (leg 1 carries the platform:
    B1 = A1 + p1·(cos r1, sin r1), yaw = r1 + s1)."""
    C = mech.coordinates(Q)
    col = {n: C[:, i] for i, n in enumerate(mech.joint_names)}
    B1 = np.column_stack([col["p1"] * np.cos(col["r1"]), col["p1"] * np.sin(col["r1"])])
    return B1, np.angle(np.exp(1j * (col["r1"] + col["s1"])))


def test_slice_keeps_its_hold_and_classifies_as_the_mechanism(sliced):
    mech, r = sliced
    assert r.slice_mobility == 2 and r.mobility == 3
    _, yaw = platform(mech, r.cover.q)
    assert np.abs(yaw - YAW).max() < 1e-9
    for b in r.singular_branches:
        _, yaw = platform(mech, b.q)
        assert np.abs(yaw - YAW).max() < 1e-9
        # the classification is the unheld mechanism's, as analyze reports it
        for c in cc.classify_batch(mech, b.q[:: max(1, len(b.q) // 4)], r.generic):
            assert "actuator" in c.types and c.types == b.types
            assert c.mobility == 3 and c.ranks.tangent_dimension == 3


def test_every_traced_actuator_sample_is_on_the_leg_line_locus(sliced):
    mech, r = sliced
    act = [b for b in r.singular_branches if "actuator" in b.types]
    assert len(act) >= 2 and sum(len(b.q) for b in act) > 50
    for b in act:
        B1, _ = platform(mech, b.q)
        assert max(abs(locus(x, y)) for x, y in B1) < 1e-8


def test_every_reachable_locus_point_is_near_a_traced_branch(sliced):
    """Completeness: the locus found by root finding, inside the reachable slice, lies on
    the traced branches (within 5 mm of their polylines)."""
    mech, r = sliced
    polylines = [platform(mech, b.q)[0] for b in r.singular_branches
                 if "actuator" in b.types and len(b.q) > 1]
    pts = locus_points()
    assert len(pts) > 100
    far = [p for p in pts if min(segments_distance(p, P) for P in polylines) > 5e-3]
    assert not far, f"{len(far)} of {len(pts)} locus points missed, e.g. {far[:3]}"


def test_free_radius_is_the_distance_to_the_locus(sliced):
    """The largest singularity-free disk around the nominal B1: the distance from it to the
    reachable locus, minimised on the locus by SLSQP from every locus point."""
    _, r = sliced
    assert r.free_radius == pytest.approx(locus_distance(), abs=1e-5)
    assert json.loads(json.dumps(r.to_json(cc.load(SPEC))))["free_radius"] == r.free_radius


def test_free_radius_where_the_nearest_locus_arc_ends_at_the_strokes():
    """At yaw = -0.1 (slice 9 of the README's 21-slice stack) the locus nearest the nominal
    is an arc between two held values of r1 that ends where legs reach their strokes: no
    cover curve crosses it, and before the limit boundaries were traced
    (:mod:`closedchain.scan.boundary`) the scan gave a free radius of 1.0650 m against the
    0.9929 m of the geometry."""
    mech = cc.load(SPEC)
    r = cc.scan(mech, hold=parse_holds(["yaw=-0.1"], mech))
    assert r.free_radius == pytest.approx(locus_distance(-0.1), abs=1e-5)


def test_held_scan_cli_and_json(tmp_path, capsys):
    assert main(["scan", str(SPEC), "--hold", f"yaw={YAW}", "--out", str(tmp_path),
                 "--quiet", "--resolution", "24"]) == 0
    out = capsys.readouterr().out
    assert f"slice: yaw={YAW:g} held, slice mobility 2; free radius" in out
    assert "; in the nominal's mode " in out
    d = json.loads((tmp_path / "scan.json").read_text())
    assert d["hold"] == {"yaw": YAW} and d["slice_mobility"] == 2
    assert d["free_radius"] > 0 and d["mode_free_radius"] > 0


@pytest.mark.parametrize("argv,message", [
    (["--hold", "wobble=1"], "unknown name 'wobble'; joints and pose coordinates: r1, p1"),
    (["--hold", "yaw=nan"], "VALUE must be finite"),
    (["--hold", "yaw=abc"], "VALUE must be a number"),
    (["--hold", "yaw"], "expected NAME=VALUE"),
    (["--hold", "yaw=0.1", "--hold", "yaw=0.2"], "'yaw' is held twice"),
    (["--hold", "x=50"], "cannot be assembled with x=50"),
    (["--hold", "yaw=0.1", "--hold", "x=0.5", "--hold", "y=0.8"], "slice mobility 0"),
], ids=lambda x: x[1] if isinstance(x, list) else "")
def test_bad_holds_exit_2_with_one_message(tmp_path, capsys, argv, message):
    rc = main(["scan", str(SPEC), "--out", str(tmp_path), "--quiet", "--resolution", "16",
               *argv])
    err = capsys.readouterr().err
    assert rc == 2 and message in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "scan.json").exists()


def test_pose_hold_needs_an_end_effector(tmp_path, capsys):
    rc = main(["scan", str(MODELS / "spherical_6r" / "spherical_6r.toml"), "--out",
               str(tmp_path), "--quiet", "--hold", "z=0.1"])
    assert rc == 2 and "spec has no [end_effector]" in capsys.readouterr().err


def test_slice_of_mobility_one_finds_every_crossing():
    """yaw and x held: the slice is a set of curves in y, and its actuator singularities are
    exactly the reachable roots in y of the locus on the line x = 0.6 (points, each on the
    slice and on the locus)."""
    mech = cc.load(SPEC)
    r = cc.scan(mech, hold=parse_holds([f"yaw={YAW}", "x=0.6"], mech))
    assert r.slice_mobility == 1
    fine = np.linspace(-3.2, 3.2, 3201)
    vals = [locus(0.6, t) for t in fine]
    roots = [brentq(lambda t: locus(0.6, t), a, b, xtol=1e-12)
             for a, b, fa, fb in zip(fine[:-1], fine[1:], vals[:-1], vals[1:], strict=True)
             if fa * fb < 0]
    roots = sorted(t for t in roots if abs(locus(0.6, t)) < 1e-9 and reachable(0.6, t))
    act = [p.classification for p in r.singular_points if "actuator" in p.classification.types]
    Q = np.array([mech.q_from_values(c.q) for c in act])
    B1, yaw = platform(mech, Q)
    assert np.abs(yaw - YAW).max() < 1e-9 and np.abs(B1[:, 0] - 0.6).max() < 1e-9
    assert sorted(B1[:, 1]) == pytest.approx(roots, abs=1e-7)
    assert len(roots) >= 1


def test_a_stack_of_slices_equals_its_slices_scanned_alone(tmp_path, capsys):
    """--slices runs the slices in parallel (2 workers); each record is the standalone
    scan of that slice, in order, and the stack's free radius is their minimum."""
    assert main(["scan", str(SPEC), "--slices", "yaw=0.3:0.5:3", "--workers", "2",
                 "--resolution", "24", "--out", str(tmp_path), "--quiet"]) == 0
    assert "3 slices along yaw from 0.3 to 0.5" in capsys.readouterr().out
    d = json.loads((tmp_path / "scan.json").read_text())
    assert [s["hold"] for s in d["slices"]] == [{"yaw": 0.3}, {"yaw": 0.4}, {"yaw": 0.5}]
    assert {p.name for p in tmp_path.iterdir()} >= {"scan.json", "stack.svg", "slices.svg"}
    mech = cc.load(SPEC)
    for rec in d["slices"]:
        alone = cc.scan(mech, hold=parse_holds([f"yaw={rec['hold']['yaw']}"], mech),
                        resolution=24)
        assert rec["counts"] == alone.counts()
        assert rec["free_radius"] == pytest.approx(alone.free_radius, abs=1e-12)
        assert rec["mode_free_radius"] == pytest.approx(alone.mode_free_radius, abs=1e-12)
    assert d["free_radius"] == min(s["free_radius"] for s in d["slices"])
    assert d["mode_free_radius"] == min(s["mode_free_radius"] for s in d["slices"])


class CountingBar:
    """What a progress bar is told (tqdm's ``n``, ``refresh`` and ``close``)."""

    def __init__(self, total: int) -> None:
        self.total, self.n, self.shown, self.closed = total, 0, [], False

    def refresh(self) -> None:
        self.shown.append(self.n)

    def close(self) -> None:
        self.closed = True


@pytest.mark.parametrize("workers", [1, 2])
def test_a_stack_shows_its_slices_done_on_a_progress_bar(workers, monkeypatch):
    """With ``progress`` (``scan --slices`` without ``--quiet``, on a terminal) a bar counts
    the slices done -- in the pool's workers too -- rising to all of them, and is closed
    after; without it there is none."""
    mod = importlib.import_module("closedchain.scan.stack")  # (closedchain.scan.scan hides it)
    bars: list[CountingBar] = []

    def bar(total, desc, unit, *, quiet=False):
        if quiet:
            return None
        bars.append(CountingBar(total))
        return bars[-1]

    monkeypatch.setattr(mod, "progress_bar", bar)
    monkeypatch.setattr("closedchain.progress.FOLLOW_PERIOD", 0.01)
    mech = cc.load(SPEC)
    axis = SliceAxis("yaw", 0.3, 0.5, 3)
    mod.scan_stack(mech, SPEC, [], axis, workers=workers, resolution=12)
    assert bars == []
    mod.scan_stack(mech, SPEC, [], axis, workers=workers, resolution=12, progress=True)
    (b,) = bars
    assert b.total == 3 and b.closed and b.shown[-1] == 3
    assert b.shown == sorted(b.shown)  # it only rises


@pytest.mark.parametrize("n,workers", [(1, 2), (3, 2), (21, 2), (5, 3), (8, 4)])
def test_stack_shares_take_every_slice_once_and_span_the_range(n, workers):
    """Each slice goes to one worker; the shares differ by one slice at most, and each
    holds every ``workers``-th slice, so that each spans the stepped range."""
    split = shares(n, workers)
    assert len(split) == workers
    assert sorted(i for idx in split for i in idx) == list(range(n))
    assert max(map(len, split)) - min(map(len, split)) <= 1
    assert all(b - a == workers for idx in split for a, b in itertools.pairwise(idx))


@pytest.mark.skipif(not Path("/proc/self/stat").is_file(), reason="reads /proc")
@pytest.mark.parametrize("workers,group", [(1, False), (2, False), (2, True)],
                         ids=["1-worker", "2-workers", "2-workers-terminal"])
def test_interrupted_stack_stops_at_once_and_writes_nothing(tmp_path, workers, group):
    """SIGINT to the command (``kill -INT``), or to its process group (a terminal's Ctrl-C,
    which reaches the workers too), mid-way through a stack: exit 130 within seconds
    saying no scan.json was written, none written, and no process of it left -- the
    workers' running shares (most of the job) are not waited for."""
    out = tmp_path / f"interrupted-{workers}-{group}"
    exe = Path(sys.executable).with_name("closedchain")
    log = tmp_path / "stderr.txt"  # a file, not a pipe: a stray worker could hold a pipe open
    with log.open("w") as err_file:
        p = subprocess.Popen([str(exe), "scan", str(SPEC), "--slices", "yaw=-1:1:21",
                              "--workers", str(workers), "--out", str(out), "--quiet"],
                             stdout=subprocess.DEVNULL, stderr=err_file, text=True,
                             start_new_session=True, preexec_fn=default_sigint)
    try:
        deadline = time.time() + 60
        while len(live_processes(p.pid, str(out))) < 1 + (workers > 1) and \
                time.time() < deadline:
            time.sleep(0.05)
        time.sleep(1.5)  # the slices are under way (the whole stack takes ≥ 8 s)
        assert p.poll() is None, log.read_text()
        if group:
            os.killpg(p.pid, signal.SIGINT)
        else:
            p.send_signal(signal.SIGINT)
        t0 = time.time()
        code = p.wait(timeout=60)
        waited = time.time() - t0
        assert left_behind(p.pid, str(out)) == []
    finally:
        kill_all(p, str(out))
    err = log.read_text()
    assert code == 130 and "no scan.json was written" in err, (code, err)
    assert err.count("Traceback") == 0, err
    assert waited < 3.0, waited
    assert not (out / "scan.json").exists()


@pytest.mark.parametrize("argv,message", [
    (["--slices", "yaw=0.5:0.1:3"], "LO 0.5 > HI 0.1"),
    (["--slices", "yaw=0.1:0.5:0"], "N must be at least 1"),
    (["--slices", "yaw=0.1:0.5"], "expected NAME=LO:HI:N"),
    (["--slices", "wobble=0:1:2"], "unknown name 'wobble'"),
    (["--slices", "yaw=0:1:2", "--hold", "yaw=0.2"], "'yaw' is held twice"),
], ids=lambda x: x[1] if isinstance(x, list) else "")
def test_bad_slices_exit_2(tmp_path, capsys, argv, message):
    rc = main(["scan", str(SPEC), "--out", str(tmp_path), "--quiet", *argv])
    err = capsys.readouterr().err
    assert rc == 2 and message in err and len(err.strip().splitlines()) == 1


def test_sweep_of_held_slices_ranks_by_free_radius(tmp_path):
    """sweep --hold scans each design's slice; its free_radius is the standalone scan's
    of that design (and the test of test_metric_registry: a new metric, one file)."""
    res = cc.sweep(SPEC, [cc.Range("base_a2", 1.3, 1.7, 2)], out=tmp_path, workers=2,
                   resolution=24, progress=False, hold=[f"yaw={YAW}"], metric="free_radius")
    assert [r["status"] for r in res.records] == ["ok", "ok"]
    mech = cc.load(SPEC)
    for r in res.records:
        mech.set_parameters({"base_a2": r["params"]["base_a2"]})
        alone = cc.scan(mech, hold=parse_holds([f"yaw={YAW}"], mech), resolution=24)
        assert r["metrics"]["free_radius"] == pytest.approx(alone.free_radius, abs=1e-12)
    best = res.ranked(1)[0]
    assert best["metrics"]["free_radius"] == max(r["metrics"]["free_radius"]
                                                 for r in res.records)
    with pytest.raises(cc.ConfigurationError, match="unknown name 'wobble'"):
        cc.sweep(SPEC, [cc.Range("base_a2", 1.3, 1.7, 2)], out=tmp_path / "b", workers=1,
                 progress=False, hold=["wobble=1"])


def test_gough_stewart_at_constant_orientation_and_height():
    """Level platform at 0.9 m (tests/geometry.py's Plücker determinant of the six leg
    lines): turned 0.3 rad the determinant keeps one sign over the slice -- no actuator
    singularity, no free radius; turned 90° it vanishes everywhere -- the whole slice is one
    actuator singular set (runs of the cover, the Fichter singularity) and the free radius
    is 0."""
    import sys

    import geometry as G

    if str(MODELS.parent / "scripts") not in sys.path:
        sys.path.insert(0, str(MODELS.parent / "scripts"))
    from make_models import stewart_points

    B, P, conn = stewart_points()
    mech = cc.load(MODELS / "stewart_gough" / "stewart_gough.toml")
    g = cc.generic_ranks(mech)
    for yaw, singular in ((0.3, False), (math.pi / 2, True)):
        grid = np.linspace(-1.5, 1.5, 31)
        dets = np.array([[G.stewart_line_det(B, P, conn, G._rz(yaw), np.array([x, y, 0.9]))
                          for x in grid] for y in grid])
        r = cc.scan(mech, g, resolution=12, hold=parse_holds(
            ["z=0.9", "roll=0", "pitch=0", f"yaw={yaw!r}"], mech))
        assert r.slice_mobility == 2 and len(r.cover.q) > 100
        if not singular:
            assert dets.max() < 0 or dets.min() > 0  # one sign: no locus
            assert r.counts()["actuator"] == {"points": 0, "branches": 0}
            assert r.free_radius is None
        else:
            assert np.abs(dets).max() < 1e-8  # singular everywhere
            assert np.all(r.cover.sigma["actuator"] < 1e-6)
            assert r.counts()["actuator"]["branches"] == r.cover.branches
            assert r.free_radius == 0.0


@pytest.mark.parametrize("spec,axis,held", [
    ("three_rrr/three_rrr.toml", "yaw", ()),
    ("delta/delta.toml", "z", ()),
    ("stewart_gough/stewart_gough.toml", "z", ("roll", "pitch", "yaw")),
    ("planar_6r/planar_6r_ee_a3.toml", None, ()),
    ("spherical_6r/spherical_6r.toml", None, ()),
])
def test_automatic_slices_of_mobility_three_and_more(spec, axis, held):
    """Without --hold, mobility ≥ 3 is sliced as the field does: a planar robot along its
    orientation, a translational one along z, six outputs along z with the orientation held
    at the nominal pose; where no such slice exists (no orientation or z output, no end
    effector) the scan samples and says why."""
    from closedchain.scan.stack import default_stack

    mech = cc.load(MODELS / spec)
    plan = default_stack(mech, cc.generic_ranks(mech).mobility)
    if axis is None:
        assert plan.axis is None and plan.reason
        return
    assert plan.axis is not None and plan.axis.name == axis and plan.axis.lo < plan.axis.hi
    assert tuple(h.partition("=")[0] for h in plan.hold) == held


def test_scan_without_hold_slices_a_mobility_three_robot(tmp_path, capsys):
    assert main(["scan", str(SPEC), "--out", str(tmp_path), "--quiet", "--resolution", "12"]
                ) == 0
    out = capsys.readouterr().out
    assert ("scan: mobility 3: 5 slices along yaw over the range the nominal's mode reaches: "
            "--slices yaw=") in out
    d = json.loads((tmp_path / "scan.json").read_text())
    assert d["slices_along"]["name"] == "yaw" and len(d["slices"]) == 5
    assert main(["scan", str(SPEC), "--out", str(tmp_path / "s"), "--quiet", "--sample",
                 "--resolution", "8"]) == 0
    assert json.loads((tmp_path / "s" / "scan.json").read_text())["cover"]["method"] == \
        "sampling"


SWEPT = "yaw=-0.4:0.0:3"  # yaws -0.4, -0.2, 0: worst at 0 for platform_b2 = 1.6, -0.4 for 1.8


def test_sweep_of_slice_stacks_takes_each_designs_worst_slice(tmp_path):
    """sweep --slices: each design is scanned on the stack's slices and its free_radius [m]
    is the smallest of the standalone held scans at those slice values (a design's worst
    slice; the two designs' worst slices differ, first and last); resuming recomputes
    nothing, and a store made with other slices (or none) is refused."""
    kw: dict = {"out": tmp_path, "workers": 2, "resolution": 24, "progress": False,
                "metric": "free_radius"}
    ranges = [cc.Range("platform_b2", 1.6, 1.8, 2)]
    res = cc.sweep(SPEC, ranges, slices=SWEPT, **kw)
    assert [r["status"] for r in res.records] == ["ok", "ok"] and res.new == 2
    mech = cc.load(SPEC)
    worst = []
    for r in res.records:
        mech.set_parameters({"platform_b2": r["params"]["platform_b2"]})
        scans = {y: cc.scan(mech, hold=parse_holds([f"yaw={y!r}"], mech), resolution=24,
                            quiet=True) for y in (-0.4, -0.2, 0.0)}
        alone = {y: s.free_radius for y, s in scans.items()}
        assert all(v is not None for v in alone.values())
        y_min = min(alone, key=lambda y: alone[y])
        assert r["metrics"]["free_radius"] == pytest.approx(alone[y_min], abs=1e-12)
        assert r["metrics"]["mode_free_radius"] == pytest.approx(
            min(s.mode_free_radius for s in scans.values()), abs=1e-12)
        assert r["metrics"]["worst_slice"] == pytest.approx(y_min, abs=1e-12)
        assert r["metrics"]["slices_failed"] == 0
        worst.append(y_min)
    assert len(set(worst)) == 2  # the minimum is not always the same slice's
    again = cc.sweep(SPEC, ranges, slices=SWEPT, **kw)
    assert again.new == 0 and again.records == res.records
    for other in ({"slices": "yaw=-0.4:0.0:2"}, {"slices": "yaw=-0.4:0.2:3"}, {}):
        with pytest.raises(cc.SweepError, match="differs in slices"):
            cc.sweep(SPEC, ranges, **other, **kw)


@pytest.mark.parametrize("argv,message", [
    (["--slices", "yaw=0.5:0.1:3"], "--slices yaw=0.5:0.1:3: LO 0.5 > HI 0.1"),
    (["--slices", "yaw=0.1:0.5:0"], "N must be at least 1"),
    (["--slices", "yaw=0.1:0.5"], "expected NAME=LO:HI:N"),
    (["--slices", "yaw=a:0.5:2"], "LO and HI must be numbers"),
    (["--slices", "wobble=0:1:2"], "unknown name 'wobble'"),
    (["--slices", "yaw=0:1:2", "--hold", "yaw=0.2"], "'yaw' is held twice"),
], ids=lambda x: x[1] if isinstance(x, list) else "")
def test_bad_sweep_slices_exit_2_before_any_design(tmp_path, capsys, argv, message):
    """sweep --slices refuses what scan --slices refuses, with the same one message, before
    a store is made."""
    rc = main(["sweep", str(SPEC), "--param", "platform_b2=1.6:1.8:2", "--out",
               str(tmp_path / "s"), "--quiet", *argv])
    err = capsys.readouterr().err
    assert rc == 2 and message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "s").exists()


def test_singular_curves_of_a_compact_slice_are_closed_and_traced_once():
    """The 3-RRR (revolute joints without limits: a compact C-space) at constant orientation:
    every singular set of the slice is a closed curve, traced as one closed branch -- not in
    pieces, not twice. Its curves turn sharply in joint space, tens of degrees a step, and
    the tracers from neighbouring detections on them must still meet."""
    mech = cc.load(MODELS / "three_rrr" / "three_rrr.toml")
    r = cc.scan(mech, hold={"yaw": 0.0})
    h = r.cover.step
    assert {t for b in r.singular_branches for t in b.types} == {"actuator", "end_effector"}
    for b in r.singular_branches:
        assert b.closed and not b.ends, (b.types, b.ends)
        assert mech.row_distances(b.q[:-1], b.q[1:]).max() < 2.5 * h
    for i, a in enumerate(r.singular_branches):
        for b in r.singular_branches[i + 1:]:
            if a.traced == b.traced:
                shared = np.mean([mech.distances(x, b.q).min() < 0.5 * h for x in a.q])
                assert shared < 0.2  # two curves may cross; one is not traced twice
    # read back from its scan.json (as `view --from` and a stack's workers do), the curves
    # stay closed
    from closedchain.scan.results import ScanResult

    back = ScanResult.from_json(json.loads(json.dumps(r.to_json(mech))), mech)
    assert [b.closed for b in back.singular_branches] == [True] * len(r.singular_branches)


def leg_barriers(x: float, y: float) -> np.ndarray:
    """The leg-line determinant and the legs' strokes' margins at a platform position."""
    n = np.linalg.norm(legs(x, y, YAW), axis=1)
    return np.array([locus(x, y), *(n - STROKE[0]), *(STROKE[1] - n)])


def test_mode_free_radius_is_the_geometric_disk(sliced):
    """The 3-RPR has one configuration per pose (its legs' lengths and angles), so its mode's
    disk is the first of the leg-line locus and the strokes' ends along rays from the
    centre (``geometry.free_disk``): here the locus, as ``free_radius``."""
    mech, r = sliced
    centre = platform(mech, r.nominal[None])[0][0]  # B1 of the nominal as assembled
    assert np.abs(centre - CENTRE).max() < 1e-5  # (the spec's joint values: 6 decimals)
    expected = free_disk(leg_barriers, centre, 3.0, ds=5e-3)
    assert r.mode_free_radius == pytest.approx(expected, abs=1e-6)
    assert r.mode_free_radius == pytest.approx(r.free_radius, abs=1e-9)
    assert json.loads(json.dumps(r.to_json(cc.load(SPEC))))["mode_free_radius"] == \
        r.mode_free_radius


def test_mode_free_radius_finds_the_disk_from_the_fan_alone(sliced):
    """Without the scan's branches, the rays' own detection (the leg lines' determinant
    changing sign) and the refinement onto the locus give the same disk."""
    mech, r = sliced
    lim = JointLimits(mech)
    at = zones.slice_centre(mech, r.generic, r.hold, r.nominal, lim)
    assert at is not None
    alone = zones.mode_free_radius(mech, r.generic, at, r.row_space, 0.02, r.cover.step,
                                   cc.DEFAULT_TOL, lim)
    assert alone == pytest.approx(r.mode_free_radius, abs=1e-12)


def test_a_held_scan_reads_back_from_its_json(sliced, tmp_path):
    """A held slice's scan.json, read back (``view --from``, a stack's workers): the same
    holds -- a joint hold still a joint's, not a pose coordinate -- the slice mobility and
    both radii."""
    from closedchain.scan.io import read_scan
    from closedchain.scan.results import ScanResult

    mech, r = sliced
    (tmp_path / "scan.json").write_text(json.dumps(r.to_json(mech)))
    back = read_scan(tmp_path / "scan.json", mech)
    assert back.hold == r.hold and back.slice_mobility == r.slice_mobility == 2
    assert (back.free_radius, back.mode_free_radius) == (r.free_radius, r.mode_free_radius)
    assert r.free_radius is not None
    five = cc.load(MODELS / "five_bar" / "five_bar.toml")
    held = cc.scan(five, hold={"j1": 1.2}, resolution=64)
    again = ScanResult.from_json(json.loads(json.dumps(held.to_json(five))), five)
    assert again.hold == held.hold and held.hold[0].kind == "joint"


def test_a_held_angle_is_the_same_one_turn_away():
    """Yaw held at 3.1 rad beside a position hold (x = 0.6 m: slice mobility 1) and at
    3.1 − 2π: the same platforms, the same slice -- the yaw the platform's rotation gives
    lies in (−π, π], so the hold's residual must be wrapped (without it the second slice
    would not assemble)."""
    mech = cc.load(SPEC)
    generic = cc.generic_ranks(mech)
    a = cc.scan(mech, generic, hold={"yaw": 3.1, "x": 0.6}, resolution=64)
    b = cc.scan(mech, generic, hold={"yaw": 3.1 - 2 * math.pi, "x": 0.6}, resolution=64)
    assert len(a.cover.q) == len(b.cover.q) > 20
    # the same curve (sampled from other starts: round-off in the wrapped residual can
    # make the seeds' assemblies differ): every sample of each within half a step (and the
    # sag) of a sample of the other
    for p, q in ((a.cover.q, b.cover.q), (b.cover.q, a.cover.q)):
        gap = max(mech.distances(x, np.asarray(q)).min() for x in np.asarray(p))
        assert gap < 0.6 * a.cover.step
    _, yaw = platform(mech, np.asarray(b.cover.q))
    assert np.abs(np.angle(np.exp(1j * (yaw - 3.1)))).max() < 1e-9
    assert len(a.singular_points) == len(b.singular_points) >= 1


def test_a_held_continuous_joint_keeps_its_value():
    """The five-bar with its actuated joint j1 (continuous) held at 1.2 rad: every cover
    sample and singular point of the slice has j1 = 1.2, read from the joint values
    (``Mechanism.coordinates``), not from the hold's own equations."""
    mech = cc.load(MODELS / "five_bar" / "five_bar.toml")
    r = cc.scan(mech, hold={"j1": 1.2})
    j1 = mech.joint_names.index("j1")
    Q = np.asarray(r.cover.q)
    assert len(Q) > 50
    assert np.abs(np.angle(np.exp(1j * (mech.coordinates(Q)[:, j1] - 1.2)))).max() < 1e-9
    for p in r.singular_points:
        assert math.isclose(p.classification.q["j1"], 1.2, abs_tol=1e-9)


def test_slice_mobility_is_the_generic_rank_whatever_one_sample_says(monkeypatch):
    """The five-bar (mobility 2) with x and y held has slice mobility 0, even where one of
    the assembled samples the rank is measured on lies on an end-effector singularity
    (there J_e T has rank 1): the generic rank is the largest met, not the smallest."""
    import closedchain.assembly as assembly
    from closedchain.holds import slice_mobility

    mech = cc.load(MODELS / "five_bar" / "five_bar.toml")
    generic = cc.generic_ranks(mech)
    scan = cc.scan(mech, generic)
    q_sing = next(b.q[0] for b in scan.singular_branches if "end_effector" in b.types)
    real = assembly.assemble_batch

    def with_a_singular_sample(m, guesses, **kw):
        Q, res = real(m, guesses, **kw)
        Q[0], res[0] = q_sing, 0.0
        return Q, res

    monkeypatch.setattr(assembly, "assemble_batch", with_a_singular_sample)
    holds = parse_holds(["x=0.1", "y=0.2"], mech)
    assert slice_mobility(mech, generic, holds) == 0


@pytest.mark.parametrize("rays", [36, 5, 3, 1])
def test_a_disk_ended_by_a_stroke_is_the_distance_to_its_circle(tmp_path, rays):
    """With the legs' strokes cut to 2.4 m, leg 3 (2.184 m at the centre) reaches its end
    before the leg-line locus (0.32 m off): at constant orientation, the platform
    positions where leg i has length ρ are the circle of radius ρ about A_i − R b_i, so
    the disk's radius is ρ − |d_3|. Five rays miss the circle's nearest point by up to
    36°, one ray (along x, which meets the stroke 0.41 m off) by 63°; the refinement onto
    the curve where p3 stays at its limit finds it (with four rays or fewer it may search
    the whole disk)."""
    urdf = (MODELS / "three_rpr" / "three_rpr.urdf").read_text()
    assert urdf.count('upper="3.0"') == 3
    (tmp_path / "short.urdf").write_text(urdf.replace('upper="3.0"', 'upper="2.4"'))
    spec = tmp_path / "short.toml"
    spec.write_text(SPEC.read_text().replace('urdf = "three_rpr.urdf"', 'urdf = "short.urdf"'))
    mech = cc.load(spec)
    generic = cc.generic_ranks(mech)
    from closedchain.assembly import assemble_nominal
    from closedchain.constraints import kinematics_batch
    from closedchain.linalg import row_space

    q0 = assemble_nominal(mech).q
    P = row_space(kinematics_batch(mech, q0[None], scaled=True).H[0], generic.constraint)
    lim = JointLimits(mech)
    at = zones.slice_centre(mech, generic, parse_holds([f"yaw={YAW}"], mech), q0, lim)
    assert at is not None
    c = platform(mech, q0[None])[0][0]
    lengths = np.linalg.norm(legs(*c, YAW), axis=1)
    expected = 2.4 - lengths.max()
    assert expected == pytest.approx(0.2156, abs=1e-4)
    r = zones.mode_free_radius(mech, generic, at, P, 0.02, 2 * math.pi / 48, cc.DEFAULT_TOL,
                               lim, rays=rays)
    assert r == pytest.approx(expected, abs=1e-9)


def test_no_free_disk_where_the_nominal_pose_does_not_assemble():
    """A design the spec's joint values do not assemble (B2 3 m out: the legs at their
    nominal lengths cannot reach it) has no centre for the disks: both radii are None, not
    measured about an open configuration; the slice itself is still scanned."""
    from closedchain.assembly import assemble_nominal

    mech = cc.load(SPEC)
    mech.set_parameters({"platform_b2": 3.0})
    assert not assemble_nominal(mech).is_closed()
    r = cc.scan(mech, hold=parse_holds([f"yaw={YAW}"], mech), resolution=16)
    assert len(r.cover.q) > 100
    assert r.free_radius is None and r.mode_free_radius is None


def test_three_rrr_slice_traces_every_stretched_and_folded_leg():
    """The 3-RRR's end-effector singularities at constant orientation, built from its
    geometry (``geometry.RRR``, equal links l1 = l2): a leg stretched, its platform joint on
    the circle of radius l1 + l2 about the base joint, or folded, the platform joint on the
    base joint and the elbow anywhere on its circle; the other legs' elbows either way
    where they reach. Every such configuration lies on a traced end-effector branch (within
    h/2), and every branch sample is one of them. At this slice of the default stack, two
    of these curves pass within 0.013 of each other, closer than the step h = 0.26: the
    on-curve test by nearest samples within 2h took one curve for the other, and traced 2
    of its 3 branches."""
    from geometry import RRR, circle_intersections, three_rrr_points, three_rrr_q

    mech = cc.load(MODELS / "three_rrr" / "three_rrr.toml")
    phi = -2.0522
    r = cc.scan(mech, hold={"yaw": phi}, resolution=24)  # the default stack's resolution
    h = r.cover.step
    ee = [b for b in r.singular_branches if b.traced == "end_effector"]
    closest = min(curve_distances(mech, a.q, b.q, b.closed).min()
                  for a in ee for b in ee if b is not a)
    assert closest < 0.014 < 0.5 * h  # two curves closer than the on-curve radius
    l1, l2 = RRR["l1"], RRR["l2"]
    A, offset = three_rrr_points((0.0, 0.0), phi)  # offset: C_i less the centre
    expected = []
    for i in range(3):
        others = [j for j in range(3) if j != i]
        # stretched: the centre on a circle; folded: at one point, the elbow turning
        stretched = [(A[i] - offset[i] + (l1 + l2) * np.array([math.cos(t), math.sin(t)]),
                     None) for t in np.linspace(0, 2 * math.pi, 3600, endpoint=False)]
        folded = [(A[i] - offset[i], t) for t in np.linspace(0, 2 * math.pi, 60,
                                                                 endpoint=False)]
        for centre, t in stretched + folded:
            _, C = three_rrr_points(centre, phi)
            B: list[np.ndarray | None] = [None] * 3
            B[i] = A[i] + l1 * (np.array([math.cos(t), math.sin(t)]) if t is not None
                                else (C[i] - A[i]) / np.linalg.norm(C[i] - A[i]))
            for sides in ((0, 0), (0, 1), (1, 0), (1, 1)):
                try:
                    for j, s in zip(others, sides, strict=True):
                        B[j] = circle_intersections(A[j], l1, C[j], l2)[s]
                except ValueError:
                    continue  # another leg cannot reach
                expected.append(mech.q_from_values(three_rrr_q(centre, phi, B)))
    expected_q = np.array(expected)
    assert len(expected_q) > 200
    off = np.min([curve_distances(mech, expected_q, b.q, b.closed) for b in ee], axis=0)
    assert off.max() < 0.5 * h, f"{np.sum(off >= 0.5 * h)} of {len(off)} not traced"
    # and each branch sample is a stretched or folded leg (forward kinematics from the
    # joint values: |C_i - A_i| = |l1 u(a_i) + l2 u(a_i + b_i)|)
    names = mech.joint_names
    for b in ee:
        v = mech.coordinates(b.q)
        a = v[:, [names.index(f"a{k}") for k in (1, 2, 3)]]
        e = a + v[:, [names.index(f"b{k}") for k in (1, 2, 3)]]
        reach = np.hypot(l1 * np.cos(a) + l2 * np.cos(e), l1 * np.sin(a) + l2 * np.sin(e))
        gap = np.minimum(np.abs(reach - (l1 + l2)), reach).min(axis=1)
        assert gap.max() < 1e-6
