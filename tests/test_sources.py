"""Robot descriptions as they come (closedchain.sources, closedchain init): a URDF with a
Gepetto robot.yaml, xacro, loop frames with offsets; bad input names the file and entry."""

from __future__ import annotations

import json
import math
import shutil
import tomllib
from pathlib import Path

import numpy as np
import pytest
from conftest import MODELS

import closedchain as cc
from closedchain.cli import main
from closedchain.constraints import residual
from closedchain.mechanism import Mechanism
from closedchain.spec import load_spec, spec_from_dict

GEPETTO_5BAR = MODELS / "gepetto_5bar_linkage"
FIVE_BAR = MODELS / "five_bar"


def test_robot_yaml_loops_and_motors_load_with_the_urdf():
    spec = load_spec(GEPETTO_5BAR / "robot.urdf")
    assert spec.name == "gepetto_5bar_linkage" and spec.description_kind == "urdf+robot.yaml"
    assert [(lp.frames, lp.type) for lp in spec.loops] == [
        (("closedloop1_A", "closedloop1_B"), "weld")]
    assert spec.actuated == ("mot1", "mot2")


def test_init_info_scan_end_to_end(tmp_path, capsys):
    """A new user's path: init writes a spec, info and scan run on it (Gepetto's 5-bar)."""
    src = tmp_path / "g5"
    shutil.copytree(GEPETTO_5BAR, src)
    out = tmp_path / "g5.toml"
    assert main(["init", str(src / "robot.urdf"), "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "read: loop cut0: closedloop1_A - closedloop1_B (6d -> weld)" in text
    assert "spec: mobility 2, 1 idle freedom(s) quotiented out, 2 actuated DoF (exact)" in text
    data = tomllib.loads(out.read_text())
    assert data["urdf"] == "g5/robot.urdf" and data["actuation"]["joints"] == ["mot1", "mot2"]
    assert main(["init", str(src / "robot.urdf"), "-o", str(out)]) == 2
    assert "exists already; --force" in capsys.readouterr().err
    assert main(["info", "--json", str(out)]) == 0
    assert json.loads(capsys.readouterr().out)["mobility"] == 2
    assert main(["scan", str(out), "--out", str(tmp_path / "scan"), "--quiet",
                 "--resolution", "48"]) == 0
    scan = json.loads((tmp_path / "scan" / "scan.json").read_text())
    assert scan["mobility"] == 2 and scan["singular_branches"]


def _five_bar_with_tilted_tip(tmp_path: Path, cut: str) -> Path:
    """The five-bar URDF plus a frame at the right tip tilted 0.5 rad about x, and a
    robot.yaml cutting left_tip against it: planar links cannot match that tilt, so the
    weld cannot close; the tips' points can."""
    d = tmp_path / "tilted"
    d.mkdir()
    urdf = (FIVE_BAR / "five_bar.urdf").read_text().replace(
        "</robot>", '  <link name="right_tilted"/>\n  <joint name="tilt" type="fixed">\n'
        '    <parent link="right_tip"/>\n    <child link="right_tilted"/>\n'
        '    <origin xyz="0 0 0" rpy="0.5 0 0"/>\n  </joint>\n</robot>')
    (d / "robot.urdf").write_text(urdf)
    (d / "robot.yaml").write_text(f"closed_loop: [['left_tip', 'right_tilted']]\n"
                                  f"type: ['{cut}']\nname_mot: ['j1', 'j5']\n")
    return d / "robot.urdf"


def test_init_offers_point_for_a_weld_that_cannot_close(tmp_path, capsys):
    src = _five_bar_with_tilted_tip(tmp_path, "6d")
    out = tmp_path / "s.toml"
    assert main(["init", str(src), "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "loop cut0: weld -> point: the weld cannot close" in text
    assert "spec: mobility 2" in text
    spec = tomllib.loads(out.read_text())
    assert spec["loops"][0]["type"] == "point"
    assert "# the weld cannot close" in out.read_text()
    # printed to stdout without -o, the report on stderr
    assert main(["init", str(src), "--no-test"]) == 0
    o = capsys.readouterr()
    assert tomllib.loads(o.out)["loops"][0]["type"] == "weld" and "read:" in o.err


@pytest.mark.parametrize("yaml_text,needle", [
    ("closed_loop: [['closedloop1_A', 'nope']]\ntype: ['6d']\nname_mot: ['mot1', 'mot2']\n",
     "robot.yaml: closed_loop[0]: no link or frame named 'nope'"),
    ("closed_loop: [['closedloop1_A', 'closedloop1_B']]\ntype: ['6d']\nname_mot: ['mot9']\n",
     "robot.yaml: name_mot[0]: no joint named 'mot9'"),
    ("closed_loop: [['closedloop1_A']]\n", "robot.yaml: closed_loop: must be a list of frame"),
    ("closed_loop: [['closedloop1_A', 'closedloop1_B']]\ntype: ['5d']\n",
     "robot.yaml: type[0]: unknown cut type '5d'"),
    ("closed_loop: [[a, b]\n", "robot.yaml: not valid YAML"),
])
def test_bad_robot_yaml_names_the_file_and_entry(tmp_path, capsys, yaml_text, needle):
    d = tmp_path / "r"
    shutil.copytree(GEPETTO_5BAR, d)
    (d / "robot.yaml").write_text(yaml_text)
    assert main(["info", str(d / "robot.urdf")]) == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_xacro_expands_and_bad_xacro_is_refused(tmp_path, capsys, monkeypatch):
    """A xacro five-bar built with a macro per arm gives the shipped five-bar's kinematics."""
    monkeypatch.setenv("CLOSEDCHAIN_CACHE", str(tmp_path / "cache"))
    urdf = (FIVE_BAR / "five_bar.urdf").read_text()
    body = urdf[urdf.index("<robot"):]
    body = body.replace('<robot name="five_bar">',
                        '<robot name="five_bar" xmlns:xacro="http://www.ros.org/wiki/xacro">\n'
                        '  <xacro:property name="tip" value="1.0"/>')
    body = body.replace('<origin xyz="1.0 0 0" rpy="0 0 0"/>\n  </joint>\n  <joint name="j5"',
                        '<origin xyz="${tip} 0 0" rpy="0 0 0"/>\n  </joint>\n  <joint name="j5"')
    assert "${tip}" in body
    (tmp_path / "five_bar.urdf.xacro").write_text(body)
    toml = (FIVE_BAR / "five_bar.toml").read_text().replace('urdf = "five_bar.urdf"',
                                                            'urdf = "five_bar.urdf.xacro"')
    (tmp_path / "fb.toml").write_text(toml)
    a, b = cc.load(FIVE_BAR / "five_bar.toml"), cc.load(tmp_path / "fb.toml")
    assert b.spec.description_kind == "xacro"
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = a.random_configuration(rng)
        assert np.allclose(residual(a, q), residual(b, q), atol=1e-12)
    (tmp_path / "bad.xacro").write_text(
        '<robot name="x" xmlns:xacro="http://www.ros.org/wiki/xacro"><xacro:nope/></robot>')
    assert main(["info", str(tmp_path / "bad.xacro")]) == 2
    err = capsys.readouterr().err
    assert "bad.xacro: xacro does not expand: unknown macro name: xacro:nope" in err


def test_loop_frame_offset_is_the_frame_a_fixed_joint_would_add():
    """``{ frame = "l2", xyz = [1, 0, 0] }`` is where the URDF's fixed joint puts left_tip:
    the loop residual is the shipped spec's at every configuration; with a rotation the
    offset frame is turned by it (checked from Pinocchio's placements)."""
    d = tomllib.loads((FIVE_BAR / "five_bar.toml").read_text())
    a = cc.load(FIVE_BAR / "five_bar.toml")
    d["loops"][0]["frames"] = [{"frame": "l2", "xyz": [1.0, 0, 0], "rpy": [0, 0, 0.3]},
                               "right_tip"]
    b = Mechanism(spec_from_dict(d, "x.toml", FIVE_BAR))
    rng = np.random.default_rng(1)
    import pinocchio as pin
    for _ in range(5):
        q = a.random_configuration(rng)
        assert np.allclose(residual(a, q), residual(b, q), atol=1e-12)
        data = b.model.createData()
        pin.framesForwardKinematics(b.model, data, q)
        fid = b.loops[0].frame_ids[0]
        tip = data.oMf[b.model.getFrameId("left_tip")]
        M = data.oMf[fid]
        assert np.allclose(M.translation, tip.translation, atol=1e-12)
        ang = math.atan2(M.rotation[1, 0], M.rotation[0, 0]) - math.atan2(
            tip.rotation[1, 0], tip.rotation[0, 0])
        assert abs(math.remainder(ang - 0.3, 2 * math.pi)) < 1e-12


def test_init_from_mjcf_writes_offset_frames_that_load_the_same_mechanism(tmp_path, capsys):
    """MJCF -> init -> the written spec (point loops on offset frames, mimic, actuation)
    gives the loop residuals of the file loaded directly, at random joint values."""
    src = MODELS / "robotiq_2f85" / "2f85.xml"
    out = tmp_path / "g.toml"
    assert main(["init", str(src), "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "equality connect #0: point loop eq0" in text and "not resolved:" in text
    spec = tomllib.loads(out.read_text())
    assert isinstance(spec["loops"][0]["frames"][1], dict)
    a, b = cc.load(src), cc.load(out)
    assert a.joint_names == b.joint_names
    rng = np.random.default_rng(2)
    for _ in range(5):
        q = a.random_configuration(rng)
        assert np.allclose(residual(a, q), residual(b, q), atol=1e-12)
