"""URDF joint limits (issue #12 point 4): no command returns a configuration outside them,
``--ignore-limits`` lifts them, and angles leave the tool wrapped.

The test model is the five-bar with its joints made revolute and limited
(:func:`urdf_edit.limit_joints`): j4 ≤ 2.2 rad excludes one of the two assembly modes at the
nominal actuator values (j4 = 2.544 there) and the limits cut most of the singular curves.
Every check compares the values printed by the command with the limits written here, not
through closedchain's own limit test."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import urdf_edit
from conftest import MODELS

from closedchain.angles import wrap_angle
from closedchain.cli import main

LIMITS = {"j1": (1.0, 2.6), "j2": (-2.5, 0.3), "j5": (0.4, 2.0), "j4": (0.0, 2.2)}
#: The nominal actuator values and the assembly mode the limits exclude.
ACT = {"j1": 1.7392, "j5": 1.3191}
OTHER_MODE = {"j2": -1.6865, "j4": 2.5442}
SLACK = 1e-9


def limited_five_bar(tmp_path, limits=LIMITS):
    five = MODELS / "five_bar"
    (tmp_path / "fb.urdf").write_text(urdf_edit.limit_joints(
        (five / "five_bar.urdf").read_text(), limits))
    spec = tmp_path / "fb.toml"
    spec.write_text((five / "five_bar.toml").read_text().replace(
        'urdf = "five_bar.urdf"', 'urdf = "fb.urdf"'))
    return spec


def outside(values: dict[str, float], limits=LIMITS) -> list[str]:
    return [n for n, (lo, hi) in limits.items()
            if not (lo - SLACK <= values[n] <= hi + SLACK)]


def run_json(capsys, argv: list[str]) -> dict:
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("x,lo,hi,expected", [
    (-43.89, -math.inf, math.inf, -43.89 + 14 * math.pi),  # the issue's unwrapped angle
    (math.pi, -math.inf, math.inf, math.pi),
    (-math.pi, -math.inf, math.inf, math.pi),               # (−π, π]
    (3 * math.pi, -math.inf, math.inf, math.pi),
    (0.5 + 2 * math.pi, -1.0, 1.0, 0.5),                    # a turn into the limits
    (6.0, 0.0, 7.0, 6.0),                                   # inside: kept
    (-0.2, 0.0, 7.0, -0.2 + 2 * math.pi),                   # a turn up into the range
    (-3.06, -1.571, 1.571, -3.06),                          # no turn fits: (−π, π]
    (2.0 - 4 * math.pi, -1.0, 1.0, 2.0),
])
def test_wrap_angle(x, lo, hi, expected):
    assert wrap_angle(x, lo, hi) == pytest.approx(expected, abs=1e-12)


def test_scan_stays_within_limits_and_ignore_limits_lifts_them(tmp_path, capsys):
    spec = str(limited_five_bar(tmp_path))
    common = ["scan", spec, "--resolution", "32", "--quiet", "--json"]
    cut = run_json(capsys, [*common, "--out", str(tmp_path / "a")])
    configs = [p["q"] for p in cut["singular_points"]] + [
        c for b in cut["singular_branches"] for c in b["configurations"]]
    assert len(configs) > 10  # the limits leave parts of the singular curves
    assert [outside(c) for c in configs if outside(c)] == []
    free = run_json(capsys, [*common, "--ignore-limits", "--out", str(tmp_path / "b")])
    configs = [p["q"] for p in free["singular_points"]] + [
        c for b in free["singular_branches"] for c in b["configurations"]]
    assert sum(bool(outside(c)) for c in configs) > 100
    assert free["options"]["limits"] is False and cut["options"]["limits"] is True


def test_modes_within_limits_and_ignore_limits(tmp_path, capsys):
    spec = str(limited_five_bar(tmp_path))
    argv = ["modes", spec, "--hold", f"j1={ACT['j1']}", "--hold", f"j5={ACT['j5']}", "--json"]
    cut = run_json(capsys, argv)
    assert cut["count"] == 1 and outside(cut["modes"][0]["q"]) == []
    free = run_json(capsys, [*argv, "--ignore-limits"])
    assert free["count"] == 2
    assert sorted(outside(m["q"]) for m in free["modes"]) == [[], ["j4"]]


def test_analyze_assemble_stays_within_limits(tmp_path, capsys):
    spec = str(limited_five_bar(tmp_path))
    argv = ["analyze", spec, "--q", json.dumps(ACT), "--assemble", "--guess",
            json.dumps(OTHER_MODE), "--json"]
    got = run_json(capsys, argv)
    assert outside(got["q"]) == [] and got["outside_limits"] == []
    assert "breaks the limits of j4" in got["assembly"]["note"]
    assert main([*argv, "--ignore-limits"]) == 0  # the guessed mode, and it says so
    cap = capsys.readouterr()
    free = json.loads(cap.out)
    assert free["q"]["j4"] == pytest.approx(OTHER_MODE["j4"], abs=1e-3)
    assert [o["joint"] for o in free["outside_limits"]] == ["j4"]
    assert free["outside_limits"][0]["upper"] == 2.2
    assert "j4=2.544 is outside its URDF limits [0, 2.2]" in cap.err


def test_analyze_q_outside_limits_warns(tmp_path, capsys):
    spec = str(limited_five_bar(tmp_path))
    q = {**ACT, **OTHER_MODE}
    assert main(["analyze", spec, "--q", json.dumps(q), "--assemble", "--ignore-limits"]) == 0
    cap = capsys.readouterr()
    assert cap.err.count("warning:") == 1 and "j4=" in cap.err and "[0, 2.2]" in cap.err


def test_assembly_only_outside_limits_is_one_message(tmp_path, capsys):
    """With j4 ≤ 1.0 neither mode at the nominal actuator values is within the limits:
    analyze and view --assemble exit 2 naming the joint, --ignore-limits assembles."""
    spec = str(limited_five_bar(tmp_path, {**LIMITS, "j4": (0.0, 1.0)}))
    for cmd in (["analyze"], ["view", "--html", str(tmp_path / "v.html")]):
        argv = [cmd[0], spec, "--q", json.dumps(ACT), "--assemble", *cmd[1:]]
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "Traceback" not in err
        assert "--q: the loops close only outside the joint limits (j4=" in err
        assert "--ignore-limits" in err
    assert main(["analyze", spec, "--q", json.dumps(ACT), "--assemble", "--ignore-limits"]) == 0


def test_angles_leave_the_tool_wrapped(tmp_path, capsys):
    """A limited revolute angle one turn away from its range is reported in it (and is
    within the limits); a continuous one in (−π, π]; a revolute one with limits wider than
    a turn too."""
    nominal = {"j1": 1.7392, "j2": -1.0176, "j5": 1.3191, "j4": 1.8753}
    spec = str(limited_five_bar(tmp_path))
    turned = {**nominal, "j1": nominal["j1"] + 2 * math.pi, "j4": nominal["j4"] - 4 * math.pi}
    got = run_json(capsys, ["analyze", spec, "--q", json.dumps(turned), "--assemble",
                                  "--json"])
    assert got["q"]["j1"] == pytest.approx(nominal["j1"], abs=1e-3)
    assert got["q"]["j4"] == pytest.approx(nominal["j4"], abs=1e-3)
    assert got["outside_limits"] == []
    wide = tmp_path / "wide"
    wide.mkdir()
    spec = str(limited_five_bar(wide, {"j2": (-100.0, 100.0)}))  # j2 revolute, j1 continuous
    turned = {**nominal, "j1": nominal["j1"] + 4 * math.pi, "j2": nominal["j2"] - 14 * math.pi}
    got = run_json(capsys, ["analyze", spec, "--q", json.dumps(turned), "--assemble",
                                  "--json"])
    assert got["q"]["j1"] == pytest.approx(nominal["j1"], abs=1e-3)
    assert got["q"]["j2"] == pytest.approx(nominal["j2"], abs=1e-3)


def test_sweep_honours_limits(tmp_path, capsys):
    """A one-design sweep counts the singular sets within the limits; with --ignore-limits
    it counts those of the whole C-space (as scan and scan --ignore-limits do)."""
    spec = str(limited_five_bar(tmp_path))
    counts = {}
    for flag in ([], ["--ignore-limits"]):
        out = tmp_path / f"sw{len(flag)}"
        assert main(["sweep", spec, "--param", "L1=0.75", "--resolution", "32", "--workers",
                     "1", "--quiet", "--out", str(out), *flag]) == 0
        capsys.readouterr()
        rec = run_json(capsys, ["sweep-results", str(out), "--json"])[0]
        scanned = run_json(capsys, ["scan", spec, "--resolution", "32", "--quiet", "--json",
                                    "--out", str(tmp_path / f"s{len(flag)}"), *flag])
        sets = len(scanned["singular_points"]) + len(scanned["singular_branches"])
        assert rec["metrics"]["singular_sets"] == sets
        counts[bool(flag)] = sets
    assert counts[True] > counts[False]


def test_scan_writes_unlimited_revolute_angles_in_one_turn(tmp_path, capsys):
    """Traced curves wind an unlimited revolute angle round and round; scan.json has each
    value in (−π, π] (cover.csv too)."""
    spec = str(limited_five_bar(tmp_path, {"j2": (-100.0, 100.0), "j4": (-100.0, 100.0)}))
    got = run_json(capsys, ["scan", spec, "--resolution", "24", "--quiet", "--json",
                            "--ignore-limits", "--out", str(tmp_path / "o")])
    values = [c[n] for b in got["singular_branches"] for c in b["configurations"]
              for n in ("j2", "j4")] + [p["q"][n] for p in got["singular_points"]
                                        for n in ("j2", "j4")]
    assert values and all(-math.pi < v <= math.pi for v in values)
    rows = (tmp_path / "o" / "cover.csv").read_text().splitlines()
    col = rows[0].split(",").index("j2")
    assert all(-math.pi < float(r.split(",")[col]) <= math.pi for r in rows[1:])


def test_mimic_joint_limits_cut_the_c_space(tmp_path, capsys):
    """A flag on the left proximal link whose joint mimics j2 (multiplier −1, offset 0.5)
    within [−0.2, 1.6]: j2 must stay in [−1.1, 0.7], which keeps the nominal assembly mode
    (j2 = −1.018) and drops the other (j2 = −1.687). The mimic joint has no coordinate of
    its own; its limits count all the same (the issue's 2F-85 gripper)."""
    five = MODELS / "five_bar"
    urdf = urdf_edit.limit_joints((five / "five_bar.urdf").read_text(), {"j2": (-100, 100)})
    flag = ('<link name="flag"/><joint name="jm" type="revolute"><parent link="l1"/>'
            '<child link="flag"/><origin xyz="0.2 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>'
            '<limit lower="-0.2" upper="1.6" effort="1" velocity="1"/>'
            '<mimic joint="j2" multiplier="-1" offset="0.5"/></joint></robot>')
    (tmp_path / "fb.urdf").write_text(urdf.replace("</robot>", flag))
    spec = tmp_path / "fb.toml"
    spec.write_text((five / "five_bar.toml").read_text().replace(
        'urdf = "five_bar.urdf"', 'urdf = "fb.urdf"'))
    argv = ["modes", str(spec), "--hold", f"j1={ACT['j1']}", "--hold", f"j5={ACT['j5']}",
            "--json"]
    assert [round(m["q"]["j2"], 2) for m in run_json(capsys, argv)["modes"]] == [-1.02]
    assert len(run_json(capsys, [*argv, "--ignore-limits"])["modes"]) == 2
    got = run_json(capsys, ["scan", str(spec), "--resolution", "24", "--quiet", "--json",
                            "--out", str(tmp_path / "o")])
    j2 = [c["j2"] for b in got["singular_branches"] for c in b["configurations"]]
    assert j2 and all(-1.1 - SLACK <= x <= 0.7 + SLACK for x in j2)
    q = {**ACT, **OTHER_MODE}
    assert main(["analyze", str(spec), "--q", json.dumps(q), "--assemble", "--ignore-limits",
                 "--json"]) == 0
    cap = capsys.readouterr()
    assert [o["joint"] for o in json.loads(cap.out)["outside_limits"]] == ["jm"]
    assert "jm=2.187 is outside its URDF limits [-0.2, 1.6]" in cap.err


def test_curves_cut_by_the_limits_are_reported_as_cut_not_singular(tmp_path, capsys):
    """Where a traced curve meets a limit the scan says so (scan.json ``curve_ends``, a
    branch's ``ends``, the summary), and no singular point sits at a limit."""
    spec = str(limited_five_bar(tmp_path))
    assert main(["scan", spec, "--resolution", "32", "--out", str(tmp_path / "o")]) == 0
    text = capsys.readouterr().out
    doc = json.loads((tmp_path / "o" / "scan.json").read_text())
    n = doc["cover"]["curve_ends"]["limit"]
    assert n > 0 and f"  {n} traced curve ends at joint limits" in text
    cut = [b for b in doc["singular_branches"] if "limit" in b.get("ends", ())]
    assert cut and ", cut by the joint limits" in text
    for b in cut:  # a cut end (backward: first sample, forward: last) lies at a limit
        for end, c in zip(b["ends"], (b["configurations"][0], b["configurations"][-1]),
                          strict=True):
            gap = min(min(abs(c[j] - lo), abs(c[j] - hi)) for j, (lo, hi) in LIMITS.items())
            assert end != "limit" or gap < 0.05, (end, c)
    for p in doc["singular_points"]:
        assert all(min(abs(p["q"][j] - lo), abs(p["q"][j] - hi)) > 1e-6
                   for j, (lo, hi) in LIMITS.items())


def test_wrap_angle_of_one_value_equals_the_array_form():
    """The scalar fast path against the elementwise numpy form, limits or none, values
    many turns out and at the limits and ±π."""
    rng = np.random.default_rng(0)
    xs = np.concatenate([rng.uniform(-20, 20, 400), [np.pi, -np.pi, 0.0, 3 * np.pi, -1.0]])
    for lo, hi in [(-np.inf, np.inf), (-1.0, 2.0), (0.5, 0.9), (-np.pi, np.pi), (2.0, 7.0)]:
        arr = wrap_angle(xs, np.full(len(xs), lo), np.full(len(xs), hi))
        assert [wrap_angle(float(x), lo, hi) for x in xs] == arr.tolist()


@pytest.mark.parametrize("model", ["five_bar/five_bar.toml", "slider_crank/slider_crank.toml",
                                   "three_rpr/three_rpr.toml"])
def test_vectorised_joint_values_equal_the_one_row_forms(tmp_path, model):
    """``coordinates`` and ``set_values_batch`` (index arrays over rows) against
    ``q_to_values`` / ``q_from_values`` one row at a time, on limited revolute, continuous
    and prismatic joints."""
    import closedchain as cc

    spec = limited_five_bar(tmp_path) if model.startswith("five_bar") else MODELS / model
    mech = cc.load(spec)
    rng = np.random.default_rng(3)
    Q = np.array([mech.normalize(mech.random_configuration(rng) * 3) for _ in range(40)])
    for wrapped in (False, True):
        C = mech.coordinates(Q, wrapped=wrapped)
        for q, row in zip(Q, C, strict=True):
            ref = mech.q_to_values(q)
            for j, x in zip(mech.joints, row, strict=True):
                if wrapped or j.kind == "continuous":
                    assert x == pytest.approx(ref[j.name], abs=1e-12)
                else:  # as stored
                    assert x == q[j.idx_q]
    names = [j.name for j in mech.joints[:2]]
    V = rng.uniform(-3, 3, size=(len(Q), 2))
    got = mech.set_values_batch(Q, names, V)
    want = np.array([mech.q_from_values(dict(zip(names, v, strict=True)), require_all=False,
                                        base=q) for q, v in zip(Q, V.tolist(), strict=True)])
    np.testing.assert_allclose(got, want, atol=1e-15)


def test_limit_fraction_is_where_a_straight_move_meets_a_limit(tmp_path):
    """Mechanism.limit_fraction against the limits written here: at the fraction t the
    moved joint values touch a limit (or t = 1 and the end is inside), short of it they are
    all inside -- checked on the values, not through closedchain's own limit test."""
    import closedchain as cc

    mech = cc.load(limited_five_bar(tmp_path))
    rng = np.random.default_rng(4)
    names = list(LIMITS)
    cols = [mech.joint_names.index(n) for n in names]
    lo = np.array([LIMITS[n][0] for n in names])
    hi = np.array([LIMITS[n][1] for n in names])
    Q0 = np.array([mech.random_configuration(rng) for _ in range(400)])
    Q1 = mech.integrate_batch(Q0, rng.normal(scale=0.4, size=(len(Q0), mech.nv)))
    t = mech.limit_fraction(Q0, Q1)
    X0 = mech.coordinates(Q0)[:, cols]
    D = mech.wrapped_difference_batch(Q0, Q1)[:, [mech.joint(n).idx_v for n in names]]
    inside1 = np.all((X0 + D >= lo) & (X0 + D <= hi), axis=1)
    assert np.array_equal(t == 1.0, inside1) and (t < 1).sum() > 50
    at = X0 + t[:, None] * D
    assert np.all((at >= lo - 1e-12) & (at <= hi + 1e-12))
    touch = np.min(np.minimum(np.abs(at - lo), np.abs(at - hi)), axis=1)
    assert np.all(touch[~inside1] < 1e-12)


def test_a_traced_curve_ends_within_a_small_step_of_the_limit(tmp_path):
    """A curve ended at a limit has its last sample within h/64 of it (h = 2π/32 here):
    the end criterion, whether the tracer steps onto the limit or bisects towards it
    (that it steps, in fewer lock-steps, is test_continuation's circle cut by y ≤ 0.5)."""
    import closedchain as cc
    from closedchain.scan import scan

    mech = cc.load(limited_five_bar(tmp_path))
    r = scan(mech, resolution=32)
    names = list(LIMITS)
    cols = [mech.joint_names.index(n) for n in names]
    lo = np.array([LIMITS[n][0] for n in names])
    hi = np.array([LIMITS[n][1] for n in names])
    X = mech.coordinates(np.asarray(r.cover.q))[:, cols]
    curve = np.asarray(r.cover.curve)
    ended = [c for c, e in r.cover.ends.items() if "limit" in e.split("/")]
    assert ended
    for c in ended:
        idx = np.flatnonzero(curve == c)
        ends = [idx[0], idx[-1]] if "/" in r.cover.ends[c] else [idx[-1]]
        gap = min(float(np.min(np.minimum(np.abs(X[i] - lo), np.abs(X[i] - hi))))
                  for i in ends)
        assert gap < 2 * math.pi / 32 / 64, (c, r.cover.ends[c], gap)


@pytest.mark.parametrize("spec", [MODELS / "five_bar/five_bar.toml",
                                  MODELS / "three_rpr/three_rpr.toml",
                                  MODELS / "stewart_gough/stewart_gough.toml",
                                  MODELS / "talos_double_support/talos_double_support.toml"],
                         ids=lambda p: p.parent.name)
def test_random_configurations_are_the_row_by_row_draws(spec):
    """``random_configurations(rng, n)`` gives the rows n calls of ``random_configuration``
    give, leaves the stream where they leave it (the seeds of a scan do not change when it
    draws them in one call), and keeps limited joints within their limits."""
    import closedchain as cc

    mech = cc.load(spec)
    r1, r2 = np.random.default_rng(11), np.random.default_rng(11)
    rows = np.array([mech.random_configuration(r1) for _ in range(40)])
    batch = mech.random_configurations(r2, 40)
    assert np.array_equal(rows, batch)
    assert r1.random() == r2.random()
    for j in mech.joints:
        if j.limited and j.nq == 1:
            x = batch[:, j.idx_q]
            assert np.all((x >= j.lower) & (x <= j.upper)), j.name


def test_nearest_limit_names_the_joint_at_its_bound(tmp_path):
    """The joint nearest its limit, gaps compared in the joints' own scales (a length over
    the mechanism's length scale, an angle as it is, one turn of it wrapped), and that
    limit; none without limited joints."""
    import closedchain as cc

    rpr = cc.load(MODELS / "three_rpr" / "three_rpr.toml")  # strokes p1-p3 in [0.1, 3.0] m
    q = rpr.q_from_values({**rpr.q_to_values(rpr.nominal()), "p2": 0.1 + 1e-7, "p3": 2.99})
    assert rpr.nearest_limit(q) == ("p2", 0.1)
    q = rpr.q_from_values({**rpr.q_to_values(rpr.nominal()), "p3": 3.0 - 1e-7})
    assert rpr.nearest_limit(q) == ("p3", 3.0)
    five = cc.load(limited_five_bar(tmp_path))
    values = five.q_to_values(five.nominal())
    q = five.q_from_values({**values, "j4": 2.2 - 1e-6 + 2 * math.pi})  # a turn away
    assert five.nearest_limit(q) == ("j4", 2.2)
    rrr = cc.load(MODELS / "three_rrr" / "three_rrr.toml")
    assert rrr.nearest_limit(rrr.nominal()) is None


def test_spec_limits_replace_the_urdfs_and_leave_solo12_its_physical_modes(tmp_path):
    """Solo-12's URDF gives every joint ±10 rad, so each leg reaches its foot four ways
    (hip abduction two ways, knee two ways) and its body pose 4⁴ = 256 working modes.
    ``[limits]`` in the spec replaces the URDF's: the hips within ±0.5 rad leave each
    leg its knee's two ways, 2⁴ = 16 modes; the knees bent as in the nominal stance too
    (front legs KFE < 0, hind legs KFE > 0) leave one, the nominal's."""
    import closedchain as cc
    from closedchain.assembly import assemble_nominal

    legs = ("FL", "FR", "HL", "HR")
    base = (MODELS / "solo12_stance" / "solo12_stance.toml").read_text()
    hips = "".join(f"{leg}_HAA = [-0.5, 0.5]\n" for leg in legs)
    knees = "".join(f"{leg}_KFE = {[-3.0, -0.01] if leg[0] == 'F' else [0.01, 3.0]}\n"
                    for leg in legs)
    pose = {"x": 0.0, "y": 0.0, "z": 0.235, "roll": 0.0, "pitch": 0.0, "yaw": 0.0}
    counts = []
    for name, table in (("hips", hips), ("both", hips + knees)):
        spec = tmp_path / f"{name}.toml"
        spec.write_text(base + "\n[limits]\n" + table)
        mech = cc.load(spec)
        assert (mech.joint("FL_HAA").lower, mech.joint("FL_HAA").upper) == (-0.5, 0.5)
        assert mech.joint("FL_HFE").upper == 10.0  # the others keep the URDF's
        r = cc.modes(mech, pose, resolution=64)
        assert r.complete
        counts.append(len(r.configurations))
        if name == "both":
            assert mech.distance(r.configurations[0], assemble_nominal(mech).q) < 1e-6
    assert counts == [16, 1]
