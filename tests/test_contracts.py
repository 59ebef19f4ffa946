"""Contracts the other tests took for granted, each checked against an independent answer
(geometry, closed forms, counting): the continuation solves the same loop equations as the
classifier, the tolerance means what it says, coarse scans still find every crossing and
never jump branches, branch switching works from one seed, unit scaling of floating and
planar bases, and the sweep's resume and failure handling."""

from __future__ import annotations

import math
import os
from pathlib import Path

import geometry as G
import numpy as np
import pinocchio as pin
import pytest
import urdf_edit
from conftest import MODELS, no_held_guesses
from test_sweep import grashof_by_inequality

import closedchain as cc
from closedchain.continuation import LoopSystem
from closedchain.scan import scan
from closedchain.sweep import sweep

FOUR_BAR = MODELS / "four_bar"
CRANK_ROCKER = FOUR_BAR / "crank_rocker.toml"


# ------------------------------------------------------------ the equations continuation solves
@pytest.mark.parametrize("loop_type", ["point", "weld", "revolute"])
def test_continuation_residual_is_the_scaled_kinematics_residual(spatial, loop_type):
    """The cheap residual the tracer's corrector uses (no Jacobian) equals the residual of
    ``kinematics()`` (whose Jacobian is checked against finite differences) times the
    residual scaling, off the loops where every row is nonzero."""
    mech = spatial(loop_type, seed=3)
    sysm = LoopSystem(mech)
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = mech.random_configuration(rng)
        ref = cc.kinematics(mech, q).residual * mech.r_scale
        assert np.abs(ref).min() > 1e-6  # a generic point: no row is zero by chance
        np.testing.assert_allclose(sysm.residual(q), ref, rtol=0, atol=1e-13)
        np.testing.assert_allclose(sysm.evaluate(q)[0], ref, rtol=0, atol=1e-13)


def revolute_crank_rocker(tmp_path: Path) -> Path:
    """The crank-rocker closed by a hinge cut (5 equations) instead of a point cut: planar,
    so the frames' z axes are the joint axes and the hinge closes where the point does."""
    (tmp_path / "crank_rocker.urdf").write_text((FOUR_BAR / "crank_rocker.urdf").read_text())
    text = CRANK_ROCKER.read_text()
    assert 'type = "point"' in text
    (tmp_path / "hinge.toml").write_text(text.replace('type = "point"', 'type = "revolute"'))
    return tmp_path / "hinge.toml"


def test_scan_of_a_revolute_cut_closes_every_sample(tmp_path):
    """Every cover sample of a scan through a revolute cut closes the hinge: the two frames'
    origins coincide and their z axes are parallel, read from Pinocchio's placements
    directly; and the limit positions are the crank-coupler alignments of the geometry."""
    mech = cc.load(revolute_crank_rocker(tmp_path))
    r = scan(mech)
    model, data = mech.model, model_data(mech)
    a, b = (model.getFrameId(n) for n in ("coupler_tip", "rocker_tip"))
    worst = 0.0
    for q in r.cover.q:
        pin.framesForwardKinematics(model, data, q)
        A, B = data.oMf[a], data.oMf[b]
        worst = max(worst, float(np.linalg.norm(A.translation - B.translation)),
                    float(np.linalg.norm(np.cross(A.rotation[:, 2], B.rotation[:, 2]))))
    assert len(r.cover.q) > 100 and worst < 1e-9, worst
    d = G.CRANK_ROCKER
    got = [(p.classification.q["j1"], p.classification.q["j3"]) for p in r.singular_points]
    assert len(got) == 4
    for stretched in (True, False):
        th, ph = G.four_bar_crank_coupler_aligned(d["g"], d["a"], d["b"], d["c"], stretched)
        for t, p in ((th, ph), (-th, -ph)):
            assert min(abs(G.wrap(t - x)) + abs(G.wrap(p - y)) for x, y in got) < 1e-8


def model_data(mech: cc.Mechanism) -> pin.Data:
    return mech.model.createData()


# ------------------------------------------------------------ the tolerance contract
def near_singular_five_bar(mech: cc.Mechanism) -> np.ndarray:
    """Five-bar configurations along the analytic singular loci and a little off them (so
    that every σ spans several orders of magnitude)."""
    Q = []
    for pts in G.five_bar_loci(6).values():
        for v in pts:
            q = mech.q_from_values(v, "t")
            Q.append(q)
            for step in (1e-4, 1e-2, 0.1, 0.3):  # off the locus, back onto the loops
                held = {"j1": v["j1"] + step, "j5": v["j5"]}
                try:
                    Q.append(cc.assemble_request(mech, held, "t", guess=v).q)
                except cc.ClosedChainError:
                    pass
    return np.array(Q)


SIGMA_OF = {"configuration_space": "constraint", "actuator": "actuator",
            "end_effector": "end_effector"}


@pytest.mark.parametrize("tol", [1e-6, 1e-3, 0.05, 0.3])
def test_a_type_is_reported_exactly_when_its_sigma_is_below_tol(tol):
    """``X in types`` if and only if ``sigma_min.X < tol``, for each type, at several
    tolerances, on the five-bar near its singular loci and on the Delta's random poses."""
    checked = {"configuration_space": [0, 0], "actuator": [0, 0], "end_effector": [0, 0]}
    for spec in (MODELS / "five_bar" / "five_bar.toml", MODELS / "delta" / "delta.toml"):
        mech = cc.load(spec)
        g = cc.generic_ranks(mech, tol=tol)
        if spec.stem == "five_bar":
            Q = near_singular_five_bar(mech)
        else:
            rng = np.random.default_rng(1)
            Q = np.array([res.q for res in (cc.assemble(mech, mech.random_configuration(rng))
                                            for _ in range(40)) if res.is_closed()])
        assert len(Q) > 20
        for c in cc.classify_batch(mech, Q, g, tol=tol, degeneracy=False):
            for kind in checked:
                s = getattr(c.sigma_min, SIGMA_OF[kind])
                if s is None:
                    continue
                assert (kind in c.types) == (s < tol), (spec.stem, kind, s, c.types)
                checked[kind][kind in c.types] += 1
    # both sides of the threshold were met for the end effector and the actuators
    assert all(checked[k][0] and checked[k][1] for k in ("actuator", "end_effector")), checked


# ------------------------------------------------------------ coarse scans
def test_coarse_scan_finds_every_limit_position():
    """At 8 steps per turn the crank-rocker's limit positions are met between samples, as
    sign changes of det(J_e T), not as small σ: all four are found and refined onto the
    crank-coupler alignments."""
    mech = cc.load(CRANK_ROCKER)
    r = scan(mech, resolution=8)
    got = [(p.classification.q["j1"], p.classification.q["j3"]) for p in r.singular_points]
    d = G.CRANK_ROCKER
    expected = []
    for stretched in (True, False):
        th, ph = G.four_bar_crank_coupler_aligned(d["g"], d["a"], d["b"], d["c"], stretched)
        expected += [(th, ph), (-th, -ph)]
    for th, ph in expected:
        assert min(abs(G.wrap(th - a)) + abs(G.wrap(ph - b)) for a, b in got) < 1e-8, got


def test_nearest_singularity_to_the_nominal_pose():
    """The crank-rocker's distance from its nominal pose to the nearest end-effector
    singularity is the smallest of the joint-space distances to its four limit positions
    (closed form), and there is no other type."""
    mech = cc.load(CRANK_ROCKER)
    r = scan(mech)
    d = G.CRANK_ROCKER
    nominal = mech.q_to_values(r.nominal)
    dists = []
    for stretched in (True, False):
        th, ph = G.four_bar_crank_coupler_aligned(d["g"], d["a"], d["b"], d["c"], stretched)
        for t, p in ((th, ph), (-th, -ph)):
            v = G.four_bar_q(t, p, d["g"], d["a"])
            dists.append(math.sqrt(sum(G.wrap(v[n] - nominal[n]) ** 2 for n in v)))
    assert r.nearest["end_effector"] == pytest.approx(min(dists), abs=1e-7)
    assert r.nearest["actuator"] is None and r.nearest["configuration_space"] is None


@pytest.mark.parametrize("spec,resolution", [
    (MODELS / "five_bar" / "five_bar.toml", 12), (CRANK_ROCKER, 12),
    (FOUR_BAR / "parallelogram.toml", 12)], ids=["five_bar", "crank_rocker", "parallelogram"])
def test_no_jump_between_consecutive_cover_samples(spec, resolution):
    """Consecutive samples of a traced curve are at most 2.5 steps apart (nondimensional
    joint space): a longer step would be a jump to another branch."""
    mech = cc.load(spec)
    r = scan(mech, resolution=resolution)
    h = 2 * math.pi / resolution
    Q, ids = r.cover.q, r.cover.curve
    worst = max(mech.distance(Q[i], Q[i + 1]) for i in range(len(Q) - 1) if ids[i] == ids[i + 1])
    assert worst < 2.5 * h, (worst, h)


def test_branch_switching_from_the_nominal_pose_alone(monkeypatch):
    """Seeded only from the nominal pose (no random or held-joint seeds), the parallelogram
    four-bar's second branch (the anti-parallelogram) is reached through its bifurcation
    points; without branch switching it is not."""
    from closedchain.scan import cover, run

    monkeypatch.setattr(run, "cover_curves", lambda *a, n_seeds, **k: cover.cover_curves(
        *a, n_seeds=0, **k))
    monkeypatch.setattr(cover, "held_joint_guesses", no_held_guesses)
    mech = cc.load(FOUR_BAR / "parallelogram.toml")

    def branches() -> tuple[int, int]:
        Q = scan(mech).cover.q
        assert cut_gap(mech, Q) < 1e-9  # the branches' first points are closed too
        c = mech.coordinates(Q)
        d = np.abs(np.angle(np.exp(1j * (c[:, 2] - c[:, 0]))))  # φ − θ: 0 on the parallelogram
        return int((d < 1e-6).sum()), int((d > 0.1).sum())

    parallel, anti = branches()
    assert parallel > 100 and anti > 100, (parallel, anti)
    monkeypatch.setattr(run, "add_bifurcation_branches", lambda *a, **k: 0)
    assert branches()[1] == 0


def cut_gap(mech: cc.Mechanism, Q: np.ndarray) -> float:
    """The largest distance between the two frames of the (point) cut over ``Q``, read from
    Pinocchio's placements."""
    data = mech.model.createData()
    a, b = (mech.model.getFrameId(n) for n in mech.spec.loops[0].frames)
    gap = 0.0
    for q in Q:
        pin.framesForwardKinematics(mech.model, data, q)
        gap = max(gap, float(np.linalg.norm(data.oMf[a].translation - data.oMf[b].translation)))
    return gap


def test_generic_ranks_survive_a_singular_nominal_pose(tmp_path):
    """The parallelogram four-bar with its nominal pose at a bifurcation (all links
    collinear, H loses rank there): the generic ranks are those of the regular samples,
    mobility 1 as for every four-bar."""
    (tmp_path / "parallelogram.urdf").write_text((FOUR_BAR / "parallelogram.urdf").read_text())
    text = (FOUR_BAR / "parallelogram.toml").read_text()
    nominal = text.index("[nominal]")
    (tmp_path / "s.toml").write_text(text[:nominal] + "[nominal]\nj1 = 0.0\nj2 = 0.0\nj3 = 0.0\n")
    mech = cc.load(tmp_path / "s.toml")
    assert cc.classify(mech, mech.nominal(), cc.generic_ranks(mech)).types[0] == \
        "configuration_space"
    g = cc.generic_ranks(mech)
    assert (g.constraint, g.mobility) == (2, 1)


# ------------------------------------------------------------ floating and planar bases
FLOATING = """<robot name="floating">
  <link name="body"/>
  {legs}
</robot>"""
LEG = """<link name="{s}1"/><link name="{s}2"/><link name="{s}_foot"/>
  <joint name="{s}_hip" type="continuous"><parent link="body"/><child link="{s}1"/>
    <origin xyz="{x} {y} 0" rpy="0.3 0 {yaw}"/><axis xyz="0 1 0"/></joint>
  <joint name="{s}_knee" type="continuous"><parent link="{s}1"/><child link="{s}2"/>
    <origin xyz="0.1 0 -0.3" rpy="0 0.2 0"/><axis xyz="1 0 0"/></joint>
  <joint name="{s}_ankle" type="fixed"><parent link="{s}2"/><child link="{s}_foot"/>
    <origin xyz="0 0.05 -0.35" rpy="0 0 0"/></joint>"""
PLANAR = """<robot name="planar_platform">
  <link name="ground"/><link name="platform"/><link name="platform_pin"/>
  <link name="l1"/><link name="l2"/><link name="l2_tip"/>
  <joint name="plate" type="planar"><parent link="ground"/><child link="platform"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/></joint>
  <joint name="pin_fixed" type="fixed"><parent link="platform"/><child link="platform_pin"/>
    <origin xyz="0.3 0.1 0" rpy="0 0 0"/></joint>
  <joint name="a1" type="continuous"><parent link="ground"/><child link="l1"/>
    <origin xyz="1.0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/></joint>
  <joint name="a2" type="continuous"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.8 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/></joint>
  <joint name="tip_fixed" type="fixed"><parent link="l2"/><child link="l2_tip"/>
    <origin xyz="0.7 0 0" rpy="0 0 0"/></joint>
</robot>"""


def floating_urdf() -> str:
    legs = [LEG.format(s=s, x=x, y=y, yaw=yaw) for s, x, y, yaw in
            (("a", 0.2, 0.15, 0.4), ("b", -0.2, 0.15, -0.3), ("c", 0.0, -0.2, 2.0))]
    return FLOATING.format(legs="\n  ".join(legs))


def floating_spec(actuated: list[str]) -> str:
    loops = "".join(f'[[loops]]\nname = "{s}"\nframes = ["{s}_foot", "world"]\ntype = "point"\n'
                    for s in "abc")
    return (f'name = "floating"\nurdf = "floating.urdf"\nbase = "free"\n{loops}'
            f"[actuation]\njoints = {actuated!r}\n".replace("'", '"')
            + '[end_effector]\nframe = "body"\n'
            "[nominal]\nroot_joint = [0.0, 0.0, 0.6, 0.0, 0.0, 0.0, 1.0]\n"
            "a_knee = 0.4\nb_knee = -0.5\nc_knee = 0.3\n")


def planar_spec(actuated: list[str]) -> str:
    return ('name = "planar_platform"\nurdf = "planar.urdf"\n[[loops]]\nname = "pin"\n'
            'frames = ["l2_tip", "platform_pin"]\ntype = "point"\n'
            f"[actuation]\njoints = {actuated!r}\n".replace("'", '"')
            + '[end_effector]\nframe = "platform"\noutputs = ["x", "y", "rz"]\n'
            "[nominal]\nplate = [0.9, 1.1, 1.0, 0.0]\na1 = 1.2\na2 = 1.0\n")


def write_model(folder: Path, urdf_name: str, urdf: str, spec: str) -> cc.Mechanism:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / urdf_name).write_text(urdf)
    (folder / "s.toml").write_text(spec)
    return cc.load(folder / "s.toml")


FREE_CASES = {
    "floating-legs-actuated": ("floating.urdf", floating_urdf, floating_spec,
                               ["a_hip", "a_knee", "b_hip", "b_knee", "c_hip", "c_knee"]),
    "floating-root-actuated": ("floating.urdf", floating_urdf, floating_spec, ["root_joint"]),
    "planar-joint-actuated": ("planar.urdf", lambda: PLANAR, planar_spec, ["plate"]),
    "planar-leg-actuated": ("planar.urdf", lambda: PLANAR, planar_spec, ["a1", "a2", "plate"]),
}


def scaled_configuration(mech: cc.Mechanism, q: np.ndarray, s: float) -> np.ndarray:
    """``q`` with every translation coordinate (free-flyer / planar position) times ``s``."""
    q = q.copy()
    for j in mech.joints:
        if j.kind in ("free", "planar"):
            n = 3 if j.kind == "free" else 2
            q[j.idx_q:j.idx_q + n] *= s
    return q


@pytest.mark.parametrize("case", list(FREE_CASES))
def test_free_and_planar_bases_are_unit_invariant(tmp_path, case):
    """Metres to millimetres on mechanisms with a free-flyer or a planar joint (actuated or
    not): the same types and ranks and the same σ to 1e-7 relative, at random assembled
    configurations scaled with the model. Actuating the free-flyer alone gives the mobility
    as actuator rank (locking the body locks each two-joint leg with its foot held), as
    does the planar joint (the 2R leg reaching a held pin)."""
    urdf_name, urdf, spec, act = FREE_CASES[case]
    m = write_model(tmp_path / "m", urdf_name, urdf(), spec(act))
    mm = write_model(tmp_path / "mm", urdf_name, urdf_edit.scale_lengths(urdf(), 1000.0),
                     spec(act).replace("0.6, 0.0, 0.0, 0.0, 1.0", "600.0, 0.0, 0.0, 0.0, 1.0")
                     .replace("plate = [0.9, 1.1,", "plate = [900.0, 1100.0,"))
    assert mm.length_scale == pytest.approx(1000 * m.length_scale)
    gm, gmm = cc.generic_ranks(m), cc.generic_ranks(mm)
    assert (gm.constraint, gm.actuator, gm.end_effector) == (
        gmm.constraint, gmm.actuator, gmm.end_effector)
    if "root" in case or case == "planar-joint-actuated":
        assert gm.actuator == gm.mobility == len(m.actuated_v) - (
            6 - gm.mobility if "root" in case else 0)
    rng = np.random.default_rng(4)
    Q = [res.q for res in (cc.assemble(m, m.random_configuration(rng)) for _ in range(20))
         if res.is_closed()]
    assert len(Q) >= 5
    a = cc.classify_batch(m, np.array(Q), gm, degeneracy=False)
    b = cc.classify_batch(mm, np.array([scaled_configuration(m, q, 1000.0) for q in Q]), gmm,
                          degeneracy=False, closure_tol=1e-6)
    for x, y in zip(a, b, strict=True):
        assert x.types == y.types and x.ranks == y.ranks
        for f in ("constraint", "actuator", "end_effector"):
            sx, sy = getattr(x.sigma_min, f), getattr(y.sigma_min, f)
            assert sx == pytest.approx(sy, rel=1e-7, abs=1e-13), (f, sx, sy)


def test_solo12_with_its_root_joint_actuated_has_actuator_rank_six(tmp_path):
    """Actuating Solo-12's free-flyer alone (six velocities): locking the body locks each
    three-joint leg with its foot on the ground, so S_a T has rank 6 = the mobility."""
    text = (MODELS / "solo12_stance" / "solo12_stance.toml").read_text()
    start = text.index("[actuation]")
    end = text.index("[end_effector]")
    spec = tmp_path / "root_actuated.toml"  # the URDF comes from example-robot-data
    spec.write_text(text[:start] + '[actuation]\njoints = ["root_joint"]\n\n' + text[end:])
    mech = cc.load(spec)
    assert len(mech.actuated_v) == 6 and len(set(mech.actuated_v.tolist())) == 6
    g = cc.generic_ranks(mech, samples=4)
    assert g.mobility == 6 and g.actuator == 6


# ------------------------------------------------------------ sweep: resume, failures, classes
def counting_metric(mech, result):
    """A user metric that appends one line per call to $CLOSEDCHAIN_TEST_CALLS."""
    with open(os.environ["CLOSEDCHAIN_TEST_CALLS"], "a") as f:
        f.write(f"{mech.parameters['crank']!r}\n")
    return {"n": len(result.cover.q)}


def test_resume_runs_only_the_designs_not_stored(tmp_path, monkeypatch):
    """Counting the metric's calls: a finished sweep run again evaluates nothing; with one
    stored design removed (as if in flight when killed) it evaluates that one only."""
    import sqlite3

    calls = tmp_path / "calls.txt"
    monkeypatch.setenv("CLOSEDCHAIN_TEST_CALLS", str(calls))
    designs = [{"crank": c} for c in (0.3, 0.4, 0.5)]

    def run() -> list[str]:
        calls.write_text("")
        sweep(CRANK_ROCKER, designs=designs, metric_fn=counting_metric, out=tmp_path / "o",
              workers=2, progress=False)
        return calls.read_text().split()

    assert sorted(run()) == ["0.3", "0.4", "0.5"]
    assert run() == []
    with sqlite3.connect(tmp_path / "o" / "sweep.sqlite") as db:
        db.execute("DELETE FROM designs WHERE seq = 1")
    assert run() == ["0.4"]
    assert [r["params"] for r in cc.read_results(tmp_path / "o")] == designs


class OddError(Exception):
    """Not a standard exception type."""


def raising_metric(mech, result):
    """Raises the exception named by $CLOSEDCHAIN_TEST_RAISE on the design crank = 0.4."""
    if abs(mech.parameters["crank"] - 0.4) < 1e-12:
        kind = os.environ["CLOSEDCHAIN_TEST_RAISE"]
        exc = {"ValueError": ValueError, "KeyError": KeyError, "ZeroDivisionError":
               ZeroDivisionError, "RuntimeError": RuntimeError, "OddError": OddError,
               "ClosedChainError": cc.ClosedChainError}[kind]
        raise exc("metric broke")
    return {"n": 1}


@pytest.mark.parametrize("kind", ["ValueError", "KeyError", "ZeroDivisionError",
                                  "RuntimeError", "OddError", "ClosedChainError"])
def test_a_metric_that_raises_fails_its_design_only(tmp_path, monkeypatch, kind):
    monkeypatch.setenv("CLOSEDCHAIN_TEST_RAISE", kind)
    res = sweep(CRANK_ROCKER, designs=[{"crank": c} for c in (0.3, 0.4, 0.5)],
                metric_fn=raising_metric, out=tmp_path, workers=1, progress=False)
    status = [(r["status"], r["error"]) for r in res.records]
    assert status[0] == ("ok", None) and status[2] == ("ok", None), status
    assert status[1][0] == "failed" and "metric broke" in status[1][1], status
    if kind != "ClosedChainError":
        assert status[1][1].startswith(kind + ":")


def test_the_grashof_metric_returns_every_class(tmp_path):
    """One design of each of the six Grashof classes (the coupler and the rocker shortest
    included): the metric from the C-space agrees with the inequality on every one."""
    designs = [
        {"ground": 1.0, "crank": 0.4, "coupler": 1.0, "rocker": 0.8},  # crank shortest
        {"ground": 0.4, "crank": 0.9, "coupler": 1.0, "rocker": 0.8},  # ground shortest
        {"ground": 1.0, "crank": 0.8, "coupler": 1.0, "rocker": 0.4},  # rocker shortest
        {"ground": 1.0, "crank": 0.8, "coupler": 0.4, "rocker": 0.9},  # coupler shortest
        {"ground": 1.2, "crank": 0.6, "coupler": 1.0, "rocker": 0.5},  # s + l > p + q
        {"ground": 1.0, "crank": 0.5, "coupler": 1.0, "rocker": 0.5},  # s + l = p + q
    ]
    res = sweep(CRANK_ROCKER, designs=designs, out=tmp_path, workers=2, progress=False)
    got = [r["metrics"].get("grashof") for r in res.records]
    expect = [grashof_by_inequality(d["ground"], d["crank"], d["coupler"], d["rocker"])
              for d in designs]
    assert sorted(expect) == sorted({"crank-rocker", "double-crank", "rocker-crank",
                                     "double-rocker", "triple-rocker", "change-point"})
    assert got == expect


MIMIC = """<robot name="mimic">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="tip"/>
  <link name="l3"/><link name="l4"/><link name="tip2"/>
  <joint name="j1" type="continuous"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="1 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
    <mimic joint="j1" multiplier="2.0" offset="0.1"/></joint>
  <joint name="tip_fixed" type="fixed"><parent link="l2"/><child link="tip"/>
    <origin xyz="0.8 0 0" rpy="0 0 0"/></joint>
  <joint name="j3" type="continuous"><parent link="base"/><child link="l3"/>
    <origin xyz="1.5 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/></joint>
  <joint name="j4" type="continuous"><parent link="l3"/><child link="l4"/>
    <origin xyz="0.9 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/></joint>
  <joint name="tip2_fixed" type="fixed"><parent link="l4"/><child link="tip2"/>
    <origin xyz="0.7 0 0" rpy="0 0 0"/></joint>
</robot>"""


def test_a_locked_joint_locks_its_mimic_joint_with_the_multiplier(tmp_path):
    """Locking j1 at 0.3 locks j2, which mimics it with multiplier 2 and offset 0.1, at 0.7
    (URDF: q_mimic = multiplier · q + offset): the tip of the locked chain is where the
    planar chain's geometry puts it, (cos 0.3 + 0.8 cos 1.0, sin 0.3 + 0.8 sin 1.0)."""
    (tmp_path / "mimic.urdf").write_text(MIMIC)
    (tmp_path / "s.toml").write_text(
        'name = "mimic"\nurdf = "mimic.urdf"\n[[loops]]\nname = "cut"\n'
        'frames = ["tip", "tip2"]\ntype = "point"\n[locked]\nj1 = 0.3\n')
    mech = cc.load(tmp_path / "s.toml")
    assert mech.joint_names == ["j3", "j4"]
    data = mech.model.createData()
    pin.framesForwardKinematics(mech.model, data, pin.neutral(mech.model))
    tip = data.oMf[mech.model.getFrameId("tip")].translation
    expect = [math.cos(0.3) + 0.8 * math.cos(1.0), math.sin(0.3) + 0.8 * math.sin(1.0), 0.0]
    np.testing.assert_allclose(tip, expect, atol=1e-12)


def test_a_crank_rocker_is_free_of_actuator_singularities_all_round():
    """A Grashof crank-rocker's crank turns fully in each assembly mode and drives it
    everywhere (no actuator singularity): its whole actuated workspace is free."""
    from closedchain.metrics import design_metrics

    mech = cc.load(CRANK_ROCKER)
    g = cc.generic_ranks(mech)
    r = scan(mech)
    assert r.counts()["actuator"] == {"points": 0, "branches": 0}
    m = design_metrics(mech, g, r)
    assert m["free_fraction"] == 1.0 and m["region_cells"] > 0


@pytest.mark.parametrize("change", [{"resolution": 24}, {"seed": 1}])
def test_a_store_of_another_resolution_or_seed_is_refused(tmp_path, change):
    """The stored designs of a scan at another resolution (or seed) are other results:
    the sweep refuses the folder instead of mixing them in."""
    kw = {"designs": [{"crank": 0.4}], "out": tmp_path, "workers": 1, "progress": False,
          "resolution": 16}
    sweep(CRANK_ROCKER, **kw)
    with pytest.raises(cc.ClosedChainError, match="differs in " + next(iter(change))):
        sweep(CRANK_ROCKER, **{**kw, **change})


def test_mutation_script_mutants_still_apply():
    """Every hand-made mutant of scripts/mutation.py still matches the code exactly once
    and has tests mapped to its module (a refactor must update the mutant, not orphan it)."""
    import subprocess
    import sys
    from pathlib import Path

    script = Path(__file__).resolve().parent.parent / "scripts" / "mutation.py"
    p = subprocess.run([sys.executable, str(script), "--list"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr or p.stdout
    assert len(p.stdout.splitlines()) >= 40
