"""The command line: reports, JSON shape, and every bad input -> exit 2 with one message."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import MODELS

from closedchain.cli import main

FIVE_BAR = MODELS / "five_bar" / "five_bar.toml"
POSES = MODELS / "five_bar" / "poses"


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_info_text_and_json(capsys):
    code, out, _ = run(capsys, "info", FIVE_BAR)
    assert code == 0 and "mobility m = 2" in out and "exact" in out
    code, out, _ = run(capsys, "info", FIVE_BAR, "--json")
    info = json.loads(out)
    assert info["mobility"] == 2 and info["constraint_rank"] == 2 and info["equations"] == 3
    assert [j["name"] for j in info["joints"]] == ["j1", "j2", "j5", "j4"]
    assert [j["actuated"] for j in info["joints"]] == [True, False, True, False]
    assert info["actuation"] == "exact"
    assert info["end_effector"] == {"frame": "left_tip", "outputs": ["x", "y"],
                                    "rank_generic": 2}
    assert info["loops"][0]["equations"] == 3


@pytest.mark.parametrize("pose,types,kind,ga", [
    ("inner_collinear", ["actuator"], "nondegenerate", "II"),
    ("elbows_coincident", ["actuator"], "degenerate", "II"),
    ("left_leg_stretched", ["end_effector"], None, "I"),
    ("folded_and_inner_stretched", ["actuator", "end_effector"], "nondegenerate", "III"),
    ("all_collinear", ["configuration_space", "actuator", "end_effector"], None, None),
    ("regular", [], None, None),
])
def test_analyze_json(capsys, pose, types, kind, ga):
    code, out, _ = run(capsys, "analyze", FIVE_BAR, "--q", f"@{POSES / pose}.json", "--json")
    assert code == 0
    d = json.loads(out)
    for key in ("mechanism", "q", "residual", "mobility", "singular", "types",
                "actuator_singularity", "gosselin_angeles", "ranks", "sigma_min",
                "manipulability", "self_motion", "lost_output_directions"):
        assert key in d
    assert (d["types"], d["actuator_singularity"], d["gosselin_angeles"]) == (types, kind, ga)
    assert d["singular"] == bool(types)
    assert set(d["ranks"]) >= {"constraint", "constraint_generic", "actuator", "end_effector",
                               "end_effector_generic"}
    assert set(d["sigma_min"]) == {"constraint", "actuator", "end_effector"}
    assert set(d["manipulability"]) == {"condition_number", "volume"}
    # the values: the pose file's joint values, on the loops, the five-bar's mobility and
    # ranks (H: 2 of 2 generic, lost where all links are collinear), σ below the
    # tolerance exactly for the types reported
    pose_q = json.loads((POSES / f"{pose}.json").read_text())
    assert d["q"] == pytest.approx(pose_q, abs=1e-12) and d["residual"] < 1e-9
    assert d["mobility"] == 2 and d["ranks"]["constraint_generic"] == 2
    assert d["ranks"]["constraint"] == (1 if "configuration_space" in types else 2)
    assert d["ranks"]["end_effector_generic"] == 2
    for t, sig in (("configuration_space", "constraint"), ("actuator", "actuator"),
                   ("end_effector", "end_effector")):
        assert (d["sigma_min"][sig] < 1e-6) == (t in types), (t, d["sigma_min"])
    if types:
        assert d["manipulability"]["volume"] in (None, 0.0)
    else:
        assert d["manipulability"]["volume"] > 0 and d["manipulability"]["condition_number"] >= 1
    if kind is not None:  # the locked mechanism: two circles about the locked elbows B, D,
        # tangent at P (an isolated point, obstructed at second order) or the same circle
        # (B = D: a finite self-motion, second order unobstructed, traced the test's 0.05)
        assert d["degeneracy"]["second_order"] == (kind == "degenerate")
        traced = d["degeneracy"]["traced"]  # how far the locked motion was followed
        assert traced == (pytest.approx(0.05) if kind == "degenerate" else 0.0)
    if kind == "degenerate":
        assert set(d["self_motion"]) == {"j1", "j2", "j5", "j4"}
    else:
        assert d["self_motion"] is None


def test_analyze_text_and_assemble(capsys):
    code, out, _ = run(capsys, "analyze", FIVE_BAR, "--q", '{"j1": 1.7, "j5": 1.3}',
                       "--assemble")
    assert code == 0 and "regular" in out and "held: j1, j5" in out
    code, out, _ = run(capsys, "analyze", FIVE_BAR, "--q", f"@{POSES}/elbows_coincident.json")
    assert "SINGULAR: actuator (degenerate)" in out and "self-motion" in out


def test_assembly_mode_from_guess(capsys):
    """Same actuator values, two assembly modes chosen by --guess."""
    qs = []
    for guess in ('{"j2": -1.0, "j4": 1.9}', '{"j2": 1.5, "j4": -1.5}'):
        code, out, _ = run(capsys, "analyze", FIVE_BAR, "--q", '{"j1": 1.7, "j5": 1.3}',
                           "--assemble", "--guess", guess, "--json")
        assert code == 0
        qs.append(json.loads(out)["q"])
    assert qs[0]["j1"] == qs[1]["j1"] == 1.7
    assert abs(qs[0]["j2"] - qs[1]["j2"]) > 0.5


def write(tmp: Path, name: str, text: str) -> Path:
    p = tmp / name
    p.write_text(text)
    return p


def bad_spec(tmp_path: Path, text: str) -> Path:
    shutil.copy(MODELS / "five_bar" / "five_bar.urdf", tmp_path / "five_bar.urdf")
    return write(tmp_path, "bad.toml", text)


GOOD = FIVE_BAR.read_text()


@pytest.mark.parametrize("mutate,needle", [
    (lambda s: s.replace('urdf = "five_bar.urdf"', 'urdf = "nope.urdf"'),
     "urdf: URDF file not found"),
    (lambda s: s.replace('urdf = "five_bar.urdf"\n', ""), "urdf: missing"),
    (lambda s: "foo = 1\n" + s, "foo: unknown key"),
    (lambda s: s.replace("[[loops]]", "[[loops]\n"), "not valid TOML"),
    (lambda s: s.replace('"left_tip", "right_tip"', '"left_tipp", "right_tip"'),
     "loops[0].frames: no link or frame named 'left_tipp'"),
    (lambda s: s.replace('"left_tip", "right_tip"', '"left_tip", "l2"'),
     "same rigid body"),
    (lambda s: s.replace('type = "point"', 'type = "ball"'), "loops[0].type: unknown loop type"),
    (lambda s: s.replace('joints = ["j1", "j5"]', 'joints = ["j1", "j7"]'),
     "actuation.joints[1]: no joint named 'j7'"),
    (lambda s: s.replace('frame = "left_tip"', 'frame = "hand"'),
     "end_effector.frame: no link or frame named 'hand'"),
    (lambda s: s.replace('outputs = ["x", "y"]', 'outputs = ["x", "q"]'),
     "end_effector.outputs: unknown output 'q'"),
    (lambda s: s.replace("j1 = 1.7392", 'j1 = "a"'), "nominal.j1: must be a finite number"),
    (lambda s: s.replace("j1 = 1.7392", "j9 = 1.0"), "nominal: unknown joint 'j9'"),
])
def test_bad_spec(tmp_path, capsys, mutate, needle):
    spec = bad_spec(tmp_path, mutate(GOOD))
    code, out, err = run(capsys, "info", spec)
    assert code == 2 and out == ""
    assert needle in err and str(spec) in err, err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_missing_spec_and_bad_urdf(tmp_path, capsys):
    code, _, err = run(capsys, "info", tmp_path / "none.toml")
    assert code == 2 and "none.toml: spec file not found" in err
    for urdf, needle in (("<robot name='x'><link name='a'>", "not valid XML"),
                         ("<model/>", "expected <robot>"),
                         ("<robot name='x'><link name='a'/><link name='b'/><joint name='j' "
                          "type='revolute'><parent link='a'/><child link='b'/><mimic "
                          "joint='k'/></joint></robot>",
                          "joint 'j' mimics 'k', which is not a joint")):
        spec = bad_spec(tmp_path, GOOD)
        (tmp_path / "five_bar.urdf").write_text(urdf)
        code, _, err = run(capsys, "info", spec)
        assert code == 2 and needle in err and "five_bar.urdf" in err, err


def test_a_robot_yaml_given_as_the_spec_names_its_urdf(capsys):
    """A Gepetto robot.yaml is read beside its URDF: given in the spec's place, the error says
    which file to give instead (it said "not valid TOML")."""
    code, out, err = run(capsys, "info", MODELS / "gepetto_5bar_linkage" / "robot.yaml")
    assert code == 2 and not out
    assert "robot.yaml: a robot.yaml is read beside its URDF: give the URDF file (here: " \
        "robot.urdf)" in err, err


@pytest.mark.parametrize("q,needle", [
    ('{"j1": 1.0', "--q: not valid JSON"),
    ("[1, 2]", "--q: must be a JSON object"),
    ('{"j1": 1, "j2": 0, "j5": 1, "j4": 0, "j9": 0}', "--q: unknown joint 'j9'"),
    ('{"j1": 1.0, "j5": 1.0}', "--q: missing joints j2, j4"),
    ('{"j1": NaN, "j2": 0, "j5": 1, "j4": 0}', "joint 'j1': value must be finite"),
    ('{"j1": Infinity, "j2": 0, "j5": 1, "j4": 0}', "joint 'j1': value must be finite"),
    ('{"j1": "x", "j2": 0, "j5": 1, "j4": 0}', "joint 'j1': not a number"),
    ('{"j1": 1.0, "j2": 0.0, "j5": 1.0, "j4": 0.0}', "not on the loops: residual"),
    ("@/nonexistent/q.json", "cannot read file"),
])
def test_bad_configuration(capsys, q, needle):
    code, out, err = run(capsys, "analyze", FIVE_BAR, "--q", q)
    assert code == 2 and out == "" and needle in err, err
    assert err.count("\n") == 1


def test_off_loops_suggests_assemble(capsys):
    code, _, err = run(capsys, "analyze", FIVE_BAR, "--q",
                       '{"j1": 1.7, "j2": -1.0, "j5": 1.3, "j4": 1.9}')
    assert code == 2 and "--assemble" in err


def test_cannot_assemble_at_request(capsys):
    code, _, err = run(capsys, "analyze", FIVE_BAR, "--q", '{"j1": 2.0, "j5": 1.2}',
                       "--assemble")
    assert code == 2 and "cannot close with j1=2.0, j5=1.2 held" in err and "residual" in err


def test_bad_tolerance_is_an_argparse_error(capsys):
    with pytest.raises(SystemExit) as e:
        main(["analyze", str(FIVE_BAR), "--q", "{}", "--tol", "-1"])
    assert e.value.code == 2


def test_console_script_never_prints_a_traceback(tmp_path):
    exe = Path(sys.executable).with_name("closedchain")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "closedchain.cli"]
    p = subprocess.run([*cmd, "analyze", str(FIVE_BAR), "--q", "not json"],
                       capture_output=True, text=True)
    assert p.returncode == 2 and "Traceback" not in p.stderr and "--q" in p.stderr


BLAS_PROBE = """
import json
from closedchain.cli import main
from closedchain.pool import LocalPool
from threadpoolctl import threadpool_info

def blas():
    return sorted({i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"})

before = blas()
main(["info", SPEC])
with LocalPool(1) as pool:
    worker = pool.submit(blas).result()
import os
import subprocess
import sys
child = subprocess.run([sys.executable, "-c", "import numpy; from threadpoolctl import "
                        "threadpool_info; print(max(i['num_threads'] for i in "
                        "threadpool_info() if i['user_api'] == 'blas'))"],
                       capture_output=True, text=True, check=True).stdout.strip()
print(json.dumps({"before": before, "after": blas(), "worker": worker,
                  "child": int(child)}))
"""


@pytest.mark.parametrize("chosen", [None, "2"])
def test_the_command_runs_one_blas_thread_unless_the_user_chose(tmp_path, chosen):
    """numpy starts a BLAS thread a core; the command (its pool's workers, the processes
    it starts) run one, where the user set no thread count -- and the user's count where
    they did."""
    import os

    env = {k: v for k, v in os.environ.items()
           if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}
    if chosen:
        env["OPENBLAS_NUM_THREADS"] = chosen
    probe = BLAS_PROBE.replace("SPEC", repr(str(MODELS / "four_bar" / "crank_rocker.toml")))
    out = subprocess.run([sys.executable, "-c", probe], env=env, cwd=tmp_path,
        capture_output=True, text=True, check=True).stdout
    got = json.loads(out.splitlines()[-1])
    cores = os.cpu_count() or 1
    if chosen:
        assert got == {"before": [2], "after": [2], "worker": [2], "child": 2}
    else:  # a process it starts (a Dask worker, say) gets the variables
        assert got["before"] == [min(cores, 64)]
        assert got["after"] == [1] == got["worker"] and got["child"] == 1
