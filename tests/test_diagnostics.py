"""Diagnostics (issue #12 point 5): what a user reads when something cannot be done.

Each case is built from geometry stated here (link lengths that cannot reach, a weld frame
tilted out of the plane), not from closedchain's own computations."""

from __future__ import annotations

import json

import pytest
from conftest import MODELS

import closedchain as cc
from closedchain.cli import main

FIVE = MODELS / "five_bar"


def five_bar(tmp_path, urdf_edit=None, spec_edit=None, name="s.toml"):
    urdf = (FIVE / "five_bar.urdf").read_text()
    spec = (FIVE / "five_bar.toml").read_text()
    (tmp_path / "five_bar.urdf").write_text(urdf_edit(urdf) if urdf_edit else urdf)
    (tmp_path / name).write_text(spec_edit(spec) if spec_edit else spec)
    return tmp_path / name


def one_error_line(capsys, argv) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err


# ---------------------------------------------------------------------- assembly failure
def long_right_distal(urdf: str) -> str:
    """The right distal link 5 m instead of 1 m: the right leg (1.5 m, then 5 m) keeps its
    tip at least 3.5 m from j5, the left tip is within 1.75 m of j1 and j1–j5 is 1.25 m, so
    the tips stay at least 3.5 − 3.0 = 0.5 m apart."""
    old = ('<child link="right_tip"/>\n    <origin xyz="1.0 0 0" rpy="0 0 0"/>')
    assert old in urdf
    return urdf.replace(old, old.replace("1.0 0 0", "5.0 0 0"))


def test_a_loop_that_cannot_close_is_named_with_its_residual(tmp_path, capsys):
    spec = five_bar(tmp_path, long_right_distal)
    err = one_error_line(capsys, ["info", str(spec)])
    assert "cannot be assembled: loop closure (point) does not close: best residual 0.5 " in err
    with pytest.raises(cc.CannotAssemble) as info:
        cc.generic_ranks(cc.load(spec))
    (lp,) = info.value.loops
    assert lp.name == "closure" and lp.alone == pytest.approx(0.5, abs=1e-6)
    assert lp.as_point is None  # a point loop already


def weld_spec(text: str, frame: str) -> str:
    old = 'frames = ["ground_end", "base"]'
    assert old in text
    return text.replace(old, f"frames = [{frame}, \"base\"]")


def test_a_weld_that_closes_as_a_point_says_so(tmp_path, capsys):
    """A planar chain cannot tilt its end frame 0.3 rad about x: the weld cannot close, but
    the frames' origins meet (the five-bar assembles as a point loop)."""
    (tmp_path / "five_bar_weld.urdf").write_text((FIVE / "five_bar_weld.urdf").read_text())
    spec = tmp_path / "w.toml"
    spec.write_text(weld_spec((FIVE / "five_bar_weld.toml").read_text(),
                              '{ frame = "ground_end", rpy = [0.3, 0, 0] }'))
    err = one_error_line(capsys, ["scan", str(spec), "--quiet", "--out", str(tmp_path / "o")])
    assert "loop ground (weld) does not close: best residual 0.3 [m, rad]" in err
    assert 'as a point loop it closes — use type = "point"' in err
    # moved 3 m out of the plane as well: the origins cannot meet either
    spec.write_text(weld_spec((FIVE / "five_bar_weld.toml").read_text(),
                              '{ frame = "ground_end", xyz = [0, 0, 3], rpy = [0.3, 0, 0] }'))
    err = one_error_line(capsys, ["info", str(spec)])
    assert "loop ground (weld) does not close" in err
    assert "its frames' origins do not meet either (as a point loop)" in err


def test_loops_that_close_alone_but_not_together(tmp_path, capsys):
    """The left tip anchored at (−1.7, 0): the left leg reaches it (1.75 m), the closure
    alone closes, but the right leg cannot reach it (2.95 m from j5, 2.5 m of leg)."""
    def add_anchor(text: str) -> str:
        return text.replace('[actuation]', '[[loops]]\nname = "anchor"\nframes = ["left_tip", '
                            '"world"]\ntype = "point"\nat = [-1.7, 0, 0]\n\n[actuation]', 1)
    spec = five_bar(tmp_path, spec_edit=add_anchor)
    err = one_error_line(capsys, ["info", str(spec)])
    assert "each loop closes on its own but not together with the others" in err
    assert "loop closure (point) residual" in err and "loop anchor (point) residual" in err


# ---------------------------------------------------------------------- under-actuation
@pytest.mark.parametrize("pose", sorted((FIVE / "poses").glob("*.json")), ids=lambda p: p.stem)
def test_under_actuated_report_compares_rank_with_the_actuators(tmp_path, capsys, pose):
    """The five-bar with j1 alone actuated (mobility 2): S_a·T is a 1 × 2 row, of rank 1
    unless j1 cannot move at all; the report compares it with 1 actuator and never prints
    "regular" beside a lost rank."""
    spec = five_bar(tmp_path, spec_edit=lambda t: t.replace('joints = ["j1", "j5"]',
                                                            'joints = ["j1"]'))
    assert main(["analyze", str(spec), "--q", f"@{pose}"]) == 0
    text = capsys.readouterr().out
    row = next(line for line in text.splitlines() if "actuator S_a·T" in line).split()
    assert row[2:4] == ["1", "1"]  # rank 1, expected 1 (the number of actuators)
    assert not ("regular" in text and "lost rank" in text)
    assert "under-actuated: 1 actuator for mobility 2" in text


# ---------------------------------------------------------------------- URDF mistakes
J2 = '<joint name="j2" type="continuous">'
TIP_CHILD = '<child link="right_tip"/>'
URDF_MISTAKES = [
    (lambda u: u.replace(J2, J2 + '\n    <mimic joint="nope"/>'),
     "joint 'j2' mimics 'nope', which is not a joint of this URDF"),
    (lambda u: u.replace(J2, J2 + '\n    <mimic joint="left_tip_fixed"/>'),
     "joint 'j2' mimics 'left_tip_fixed', a fixed joint; a mimic joint must follow a "
     "revolute, continuous or prismatic joint"),
    (lambda u: u.replace(J2, J2 + '\n    <mimic joint="j2"/>'), "joint 'j2' mimics itself"),
    (lambda u: u.replace(J2, J2 + '\n    <mimic joint="j4"/>'),
     "Pinocchio cannot place the mimic joints ('j2' mimics 'j4'): it builds the tree depth "
     "first, and a mimic joint must come after the joint it follows"),
    (lambda u: u.replace(TIP_CHILD, '<child link="l1"/>'),
     "link 'l1' is the child of two joints ('j1' and 'right_tip_fixed'): a URDF is a tree, "
     "so cut the closed chain there"),
    (lambda u: u.replace(TIP_CHILD, '<child link="ghost"/>'),
     "joint 'right_tip_fixed': child link 'ghost' is not defined; add <link name=\"ghost\"/>"),
    (lambda u: u.replace(J2, '<joint name="j2" type="hinge">'),
     "joint 'j2' has type 'hinge'; use one of revolute, continuous, prismatic"),
    (lambda u: u.replace('xyz="0 0 1"', 'xyz="0 0 a"', 1),
     "joint 'j1': <axis xyz=\"0 0 a\"> must be 3 numbers"),
    (lambda u: u.replace('<joint name="j4"', '<joint name="j2"'),
     "joint 'j2' is defined twice"),
    (lambda u: u.replace('<link name="right_tip"/>', '<link name="right_tip"/>'
                         '<link name="right_tip"/>'), "link 'right_tip' is defined twice"),
    (lambda u: u.replace('<link name="right_tip"/>', '<link name="right_tip"/>'
                         '<link name="stray"/>'),
     "2 root links ('base', 'stray'): every link but one must be a joint's child; connect "
     "'stray' to the tree with a joint"),
]


@pytest.mark.parametrize("edit,needle", URDF_MISTAKES, ids=lambda x: x[:40] if
                         isinstance(x, str) else "")
def test_urdf_mistakes_say_what_to_change(tmp_path, capfd, edit, needle):
    """Nothing of Pinocchio's or urdfdom's own output reaches the terminal (capfd reads the
    file descriptors): one line, naming the URDF and the joint or link."""
    spec = five_bar(tmp_path, edit)
    assert main(["info", str(spec)]) == 2
    out, err = capfd.readouterr()
    assert out == "" and err.count("\n") == 1, err
    assert str(tmp_path / "five_bar.urdf") in err and needle in err


# ---------------------------------------------------------------------- scan summary
def test_scan_summary_prints_counts_and_a_few_examples_per_set(tmp_path, capsys):
    """The five-bar has five end-effector branches (legs stretched or folded): three are
    printed and the other two counted; scan.json has them all. --quiet: the counts only."""
    from closedchain.report import EXAMPLES

    spec = str(FIVE / "five_bar.toml")
    assert main(["scan", spec, "--resolution", "24", "--out", str(tmp_path / "o")]) == 0
    lines = capsys.readouterr().out.splitlines()
    doc = json.loads((tmp_path / "o" / "scan.json").read_text())
    sets: dict[tuple, int] = {}
    for b in doc["singular_branches"]:
        key = (", ".join(b["types"]), b["actuator_singularity"])
        sets[key] = sets.get(key, 0) + 1
    assert max(sets.values()) > EXAMPLES  # the case this test is about
    for (kind, sub), n in sets.items():
        label = f"  branch: {kind}" + (f" ({sub})" if sub else "") + ","
        assert sum(line.startswith(label) for line in lines) == min(n, EXAMPLES)
        if n > EXAMPLES:
            rest = n - EXAMPLES
            assert (f"  ... and {rest} more {'branches' if rest > 1 else 'branch'}: {kind}"
                    + (f" ({sub})" if sub else "") + " (all in scan.json)") in lines
    assert lines[-1].startswith("wrote ")
    assert main(["scan", spec, "--resolution", "24", "--out", str(tmp_path / "q"),
                 "--quiet"]) == 0
    quiet = capsys.readouterr().out.splitlines()
    # the header lines and one count line per type, then nothing: no examples, no files
    assert quiet == lines[:len(quiet)] and quiet[-1].startswith("  end-effector ")
    assert not any(ln.startswith(("  branch:", "  point:", "wrote ")) for ln in quiet)


# ---------------------------------------------------------------------- view --from
def test_view_shows_every_kind_of_singular_set_and_says_what_it_drops(tmp_path, capsys):
    """A scan.json with 30 singular points of one kind in front of its branches (as the
    issue's 315 points of a C-space curve): the 24 poses shown hold a branch of every kind,
    and the command says how many poses it left out and how to see them."""
    spec = str(FIVE / "five_bar.toml")
    assert main(["scan", spec, "--resolution", "24", "--out", str(tmp_path / "o"),
                 "--quiet"]) == 0
    capsys.readouterr()
    pose = FIVE / "poses" / "elbows_coincident.json"
    assert main(["analyze", spec, "--q", f"@{pose}", "--json"]) == 0
    point = json.loads(capsys.readouterr().out)
    path = tmp_path / "o" / "scan.json"
    doc = json.loads(path.read_text())
    kinds = {(", ".join(b["types"]), b["actuator_singularity"]) for b in doc["singular_branches"]}
    assert len(kinds) >= 2
    doc["singular_points"] = [point] * 30 + doc["singular_points"]
    path.write_text(json.dumps(doc))
    total = len(doc["singular_points"]) + len(doc["singular_branches"])
    assert main(["view", spec, "--from", str(path), "--html", str(tmp_path / "v.html")]) == 0
    out = capsys.readouterr().out.splitlines()
    assert (f"  showing 24 of {total} flagged poses (one per kind of singular set first); "
            f"{total - 24} not shown: --max-poses {total} shows them all") in out
    branches = [line for line in out if line.endswith("[branch]")]
    for types, sub in kinds:
        label = " + ".join(t.replace("_", "-") + (f" ({sub})" if t == "actuator" and sub
                                                  else "") for t in types.split(", "))
        assert any(line.endswith(f" {label} [branch]") for line in branches), (label, out)
    assert main(["view", spec, "--from", str(path), "--max-poses", "0", "--html",
                 str(tmp_path / "all.html")]) == 0
    assert "not shown" not in capsys.readouterr().out


def test_view_without_nominal_gives_advice_that_works(tmp_path, capsys):
    """The five-bar without [nominal]: its neutral pose (all joints 0: the tips 1.75 m and
    1.25 + 2.5 m along x) does not close; the advice names [nominal] and --q ... --assemble,
    and following it works."""
    def drop_nominal(text: str) -> str:
        return text[:text.index("[nominal]")]
    spec = five_bar(tmp_path, spec_edit=drop_nominal)
    out = tmp_path / "v.html"
    err = one_error_line(capsys, ["view", str(spec), "--html", str(out)])
    assert "has no [nominal] table" in err and "add a [nominal] table" in err
    advice = err.split("--q '", 1)[1].split("'", 1)[0]
    assert json.loads(advice) == {"j1": 0.5, "j5": 0.5}
    assert main(["view", str(spec), "--q", advice, "--assemble", "--html", str(out)]) == 0


# ---------------------------------------------------------------------- C-space curves
def test_a_detection_on_a_c_space_curve_of_a_mobility_2_mechanism_is_traced_as_a_branch():
    """The parallelogram arm is C-space singular along j1 = j2 = j3 = 0 (the four-bar's
    links collinear), j4 free (models/parallelogram_arm/README.md). An *actuator*
    detection there (every C-space singularity is one) is traced as that C-space curve --
    one branch round the whole turn of j4 -- not kept as a point (robot_delta's flat
    parallelogram printed hundreds of them)."""
    import math

    import numpy as np

    from closedchain.classify import DEFAULT_TOL
    from closedchain.constraints import kinematics_batch
    from closedchain.linalg import row_space
    from closedchain.scan.detect import singular_sets

    mech = cc.load(MODELS / "parallelogram_arm" / "parallelogram_arm.toml")
    g = cc.generic_ranks(mech)
    nominal = cc.assemble_nominal(mech).q
    P = row_space(kinematics_batch(mech, nominal[None], scaled=True).H[0], g.constraint)
    q = mech.q_from_values({"j1": 0.0, "j2": 0.0, "j3": 0.0, "j4": 0.7})
    points, branches = singular_sets(mech, g, [("actuator", q)], P, 2 * math.pi / 24, None,
                                     DEFAULT_TOL, dimension=2)
    assert points == [] and len(branches) == 1
    b = branches[0]
    assert b.traced == "configuration_space" and "configuration_space" in b.types
    C = mech.coordinates(b.q)
    cols = [mech.joint_names.index(n) for n in ("j1", "j2", "j3")]
    assert np.abs(np.angle(np.exp(1j * C[:, cols]))).max() < 1e-6
    j4 = np.sort(np.angle(np.exp(1j * C[:, mech.joint_names.index("j4")])))
    assert b.closed and np.diff(np.concatenate([j4, j4[:1] + 2 * math.pi])).max() < 0.5
