"""MJCF (MuJoCo) descriptions: the URDF written from MuJoCo's compiled model has MuJoCo's
kinematics, and its equalities and actuators become loops, mimics and actuation."""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import geometry as G
import numpy as np
import pinocchio as pin
import pytest
from conftest import MODELS

import closedchain as cc
from closedchain.cli import main
from closedchain.exceptions import SpecError
from closedchain.scan import scan
from closedchain.sources import read_description

mujoco = pytest.importorskip("mujoco")

GRIPPER = MODELS / "robotiq_2f85"
XML = GRIPPER / "2f85.xml"

# A default class that sets the joint position (what Pinocchio's MJCF parser ignores), an
# include, euler angles in degrees, a body with two joints, a ball, a slide, an unlimited
# hinge and a site.
PARTS = """<mujocoinclude>
  <body name="wrist" pos="0.1 0.2 0.3" euler="10 20 30">
    <joint name="w1" type="hinge" axis="0 1 0" pos="0.05 0 0.02" range="-90 90"/>
    <joint name="w2" type="slide" axis="1 1 0" range="-0.1 0.2"/>
    <geom type="box" size="0.02 0.03 0.04"/>
    <site name="tool" pos="0 0 0.1" euler="0 90 0"/>
    <body name="ball_link" pos="0 0 0.2">
      <joint name="b" type="ball" pos="0.01 0.02 0.03"/>
      <geom type="capsule" size="0.01 0.05"/>
    </body>
  </body>
</mujocoinclude>
"""
DEFAULTS_XML = """<mujoco model="defaults">
  <compiler angle="degree"/>
  <default>
    <default class="offset">
      <joint pos="0 -0.03 0.07" axis="1 0 0"/>
    </default>
  </default>
  <worldbody>
    <body name="upper" pos="0 0 0.5" quat="0.9 0.1 -0.2 0.3">
      <joint name="shoulder" class="offset" range="-120 120"/>
      <geom type="sphere" size="0.03"/>
      <body name="lower" pos="0.3 0.1 -0.2" childclass="offset">
        <joint name="elbow"/>
        <geom type="cylinder" size="0.02 0.1"/>
        <include file="parts.xml"/>
      </body>
    </body>
  </worldbody>
</mujoco>
"""

# The shipped crank-rocker (ground 1.0, crank 0.4, coupler 1.0, rocker 0.8), its cut given by
# two sites (so the reference pose need not be assembled), its crank actuated.
FOUR_BAR_XML = """<mujoco model="four_bar">
  <compiler boundmass="0.001" boundinertia="0.001"/>
  <default><joint type="hinge" axis="0 0 1"/></default>
  <worldbody>
    <body name="crank">
      <joint name="j1"/>
      <body name="coupler" pos="0.4 0 0">
        <joint name="j2"/>
        <site name="coupler_tip" pos="1.0 0 0"/>
      </body>
    </body>
    <body name="rocker" pos="1.0 0 0">
      <joint name="j3"/>
      <site name="rocker_tip" pos="0.8 0 0"/>
    </body>
  </worldbody>
  <equality><connect site1="coupler_tip" site2="rocker_tip"/></equality>
  <actuator><motor joint="j1"/></actuator>
  <keyframe><key name="home" qpos="1.0 -0.3 1.8"/></keyframe>
</mujoco>
"""


@pytest.fixture(autouse=True)
def _cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("CLOSEDCHAIN_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))


def write(tmp_path: Path, name: str, text: str, **files: str) -> Path:
    for fname, body in files.items():
        (tmp_path / fname.replace("_xml", ".xml")).write_text(body)
    (tmp_path / name).write_text(text)
    return tmp_path / name


def _quat(R: np.ndarray) -> np.ndarray:
    x, y, z, w = pin.Quaternion(R).coeffs()
    return np.array([w, x, y, z])


def random_pair(m, model: pin.Model, rng) -> tuple[np.ndarray, np.ndarray]:
    """A random MuJoCo ``qpos`` and the Pinocchio ``q`` of the same joint values (by the
    reader's naming: joint names, a ball as ``<name>_x, _y, _z``, a free body as the
    free-flyer)."""
    qpos = m.qpos0.copy()
    q = pin.neutral(model)

    def put(name: str, v: float) -> None:
        jm = model.joints[model.getJointId(name)]
        if jm.nq == 2:
            q[jm.idx_q:jm.idx_q + 2] = math.cos(v), math.sin(v)
        else:
            q[jm.idx_q] = v

    for j in range(m.njnt):
        name, a, t = m.joint(j).name, int(m.jnt_qposadr[j]), int(m.jnt_type[j])
        if t in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE):
            lo, hi = m.jnt_range[j] if m.jnt_limited[j] else (-3.0, 3.0)
            v = rng.uniform(lo, hi)
            qpos[a] = v
            put(name, v - m.qpos0[a])
        elif t == mujoco.mjtJoint.mjJNT_BALL:
            ang = rng.uniform(-1.5, 1.5, 3)
            R = pin.utils.rotate("x", ang[0]) @ pin.utils.rotate("y", ang[1]) \
                @ pin.utils.rotate("z", ang[2])
            qpos[a:a + 4] = _quat(R)
            for ax, v in zip("xyz", ang, strict=True):
                put(f"{name}_{ax}", v)
        else:  # free
            p, R = rng.normal(size=3), pin.utils.rotate("z", rng.normal()) @ pin.utils.rotate(
                "x", rng.normal())
            qpos[a:a + 3], qpos[a + 3:a + 7] = p, _quat(R)
            q[:3], q[3:7] = p, pin.Quaternion(R).coeffs()
    return qpos, q


def assert_same_kinematics(xml: Path, n: int = 6, free: bool = False) -> None:
    """MuJoCo's body poses (mj_kinematics) equal Pinocchio's link placements of the written
    URDF, to 1e-9, for random joint values (every joint its own, mimics ignored)."""
    m = mujoco.MjModel.from_xml_path(str(xml))
    d = mujoco.MjData(m)
    desc = read_description(xml)
    if free:
        model = pin.buildModelFromUrdf(str(desc.urdf_path), pin.JointModelFreeFlyer())
    else:
        model = pin.buildModelFromUrdf(str(desc.urdf_path))
    data = model.createData()
    rng = np.random.default_rng(1)
    for _ in range(n):
        qpos, q = random_pair(m, model, rng)
        d.qpos[:] = qpos
        mujoco.mj_kinematics(m, d)
        pin.framesForwardKinematics(model, data, q)
        for b in range(1, m.nbody):
            M = data.oMf[model.getFrameId(m.body(b).name)]
            np.testing.assert_allclose(M.translation, d.xpos[b], atol=1e-9, err_msg=m.body(b).name)
            np.testing.assert_allclose(M.rotation, d.xmat[b].reshape(3, 3), atol=1e-9,
                                       err_msg=m.body(b).name)
        for s in range(m.nsite):
            M = data.oMf[model.getFrameId(m.site(s).name)]
            np.testing.assert_allclose(M.translation, d.site_xpos[s], atol=1e-9)
            np.testing.assert_allclose(M.rotation, d.site_xmat[s].reshape(3, 3), atol=1e-9)


# ------------------------------------------------------------------ kinematics
def test_2f85_kinematics_equal_mujoco():
    assert_same_kinematics(XML)


def test_default_class_joint_pos_include_ball_slide_kinematics_equal_mujoco(tmp_path):
    xml = write(tmp_path, "arm.xml", DEFAULTS_XML, parts_xml=PARTS)
    assert_same_kinematics(xml)
    desc = read_description(xml)
    assert any("ball joint 'b'" in s for s in desc.inferred)
    urdf = desc.urdf_path.read_text()
    assert '<joint name="b_x" type="continuous">' in urdf and 'name="w2" type="prismatic"' in urdf
    assert '<joint name="elbow" type="continuous">' in urdf  # unlimited hinge


def test_free_root_body_is_base_free(tmp_path):
    xml = write(tmp_path, "free.xml", DEFAULTS_XML.replace(
        '<joint name="shoulder" class="offset" range="-120 120"/>',
        '<freejoint name="float"/>').replace('angle="degree"', 'angle="degree"'),
        parts_xml=PARTS)
    desc = read_description(xml)
    assert desc.tables["base"] == "free"
    assert_same_kinematics(xml, free=True)


def test_free_joint_on_a_child_body_is_refused(tmp_path):
    xml = write(tmp_path, "bad.xml", DEFAULTS_XML.replace(
        '<joint name="elbow"/>', '<freejoint/>'), parts_xml=PARTS)
    with pytest.raises(SpecError, match=r"free joint.*'lower'"):
        read_description(xml)


# ------------------------------------------------------------------ the 2F-85
def test_2f85_tables_from_the_file():
    desc = read_description(XML)
    assert desc.kind == "mjcf"
    t = desc.tables
    assert [lp["type"] for lp in t["loops"]] == ["point", "point"]
    assert t["loops"][0]["frames"][0] == "right_follower"
    assert t["loops"][0]["frames"][1]["frame"] == "right_coupler"
    assert t["actuation"] == {"joints": ["left_driver_joint"]}  # the tendon, through the mimic
    assert 'mimic joint="left_driver_joint" multiplier="1.0"' in desc.urdf_path.read_text()
    assert 'lower="-0.872664" upper="0.872664"' in desc.urdf_path.read_text()  # class range


def test_2f85_loops_close_at_qpos0_and_mujoco_agrees_after_assembly():
    """The connect anchors: closed at MuJoCo's qpos0; and a configuration closedchain
    assembles with the drivers moved closes MuJoCo's equalities too (efc_pos ≈ 0)."""
    mech = cc.load(GRIPPER / "robotiq_2f85.toml")
    q0 = mech.q_from_values(read_description(XML).tables["nominal"], "nominal")
    assert np.abs(cc.residual(mech, q0)).max() < 1e-12
    m = mujoco.MjModel.from_xml_path(str(XML))
    d = mujoco.MjData(m)
    for drive in (0.2, 0.5, 0.75):
        res = cc.assemble_request(mech, {"left_driver_joint": drive}, "t")
        assert res.is_closed() and mech.in_limits(res.q)
        vals = mech.q_to_values(res.q)
        for j in range(m.njnt):
            n = m.joint(j).name
            d.qpos[m.jnt_qposadr[j]] = drive if n == "right_driver_joint" else vals[n]
        mujoco.mj_forward(m, d)
        rows = d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        assert rows.sum() == 7  # two connects (3 rows each) and the joint equality
        assert np.abs(d.efc_pos[rows]).max() < 1e-9


def test_2f85_info_and_scan_end_to_end(tmp_path, capsys):
    assert main(["info", str(XML)]) == 0
    out = capsys.readouterr().out
    assert "mobility m = 3" in out and "left_driver_joint" in out and "actuated" in out
    assert main(["info", str(GRIPPER / "robotiq_2f85.toml"), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["mobility"] == 3
    t = time.perf_counter()
    assert main(["scan", str(GRIPPER / "robotiq_2f85.toml"), "--sample", "--quiet", "--out",
                 str(tmp_path / "s")]) == 0
    assert time.perf_counter() - t < 60
    res = json.loads((tmp_path / "s" / "scan.json").read_text())
    assert res["mobility"] == 3


# ------------------------------------------------------------------ four-bar
def test_mjcf_four_bar_matches_the_closed_form(tmp_path):
    xml = write(tmp_path, "four_bar.xml", FOUR_BAR_XML)
    spec = write(tmp_path, "four_bar.toml", 'name = "four_bar_mjcf"\nurdf = "four_bar.xml"\n'
                 '[end_effector]\nframe = "rocker"\noutputs = ["rz"]\n')
    mech = cc.load(spec)
    desc = read_description(xml)
    assert desc.tables["nominal"] == {"j1": 1.0, "j2": -0.3, "j3": 1.8}  # the keyframe
    g = cc.generic_ranks(mech)
    assert g.mobility == 1 and mech.actuated == ("j1",)
    r = scan(mech)
    d = G.CRANK_ROCKER
    expected = []
    for stretched in (True, False):
        th, ph = G.four_bar_crank_coupler_aligned(d["g"], d["a"], d["b"], d["c"], stretched)
        expected += [(th, ph), (-th, -ph)]
    got = [(p.classification.q["j1"], p.classification.q["j3"]) for p in r.singular_points]
    assert len(got) == 4
    assert all(p.classification.types == ("end_effector",) for p in r.singular_points)
    for th, ph in expected:
        assert min(abs(G.wrap(th - a)) + abs(G.wrap(ph - b)) for a, b in got) < 1e-8


def test_body_connect_anchor_in_body2_is_computed_at_qpos0(tmp_path):
    """A body ``connect`` gives only body1's anchor: body2's is where it is at qpos0."""
    th, ph = 1.0, G.four_bar_phi(1.0, 1.0, 0.4, 1.0, 0.8)[0]
    q = G.four_bar_q(th, ph, 1.0, 0.4)
    xml = FOUR_BAR_XML.replace('<joint name="j1"/>', f'<joint name="j1" ref="{th}"/>')
    xml = xml.replace('<body name="crank">', f'<body name="crank" euler="0 0 {th}">')
    xml = xml.replace('<body name="coupler" pos="0.4 0 0">',
                      f'<body name="coupler" pos="0.4 0 0" euler="0 0 {q["j2"]}">')
    xml = xml.replace('<body name="rocker" pos="1.0 0 0">',
                      f'<body name="rocker" pos="1.0 0 0" euler="0 0 {ph}">')
    xml = xml.replace('<connect site1="coupler_tip" site2="rocker_tip"/>',
                      '<connect body1="coupler" body2="rocker" anchor="1 0 0"/>')
    xml = xml.replace("<keyframe>", "<!--").replace("</keyframe>", "-->")
    xml = xml.replace("<compiler ", '<compiler angle="radian" ')
    path = write(tmp_path, "fb.xml", xml)
    desc = read_description(path)
    lp = desc.tables["loops"][0]
    assert lp["frames"][0] == {"frame": "coupler", "xyz": [1.0, 0.0, 0.0]}
    np.testing.assert_allclose(lp["frames"][1]["xyz"], [0.8, 0.0, 0.0], atol=1e-12)
    assert any("ref" in s for s in desc.inferred)  # j1's ref: values are qpos - ref


# ------------------------------------------------------------------ weld, mimic, bad input
WELD_XML = """<mujoco model="weld">
  <compiler boundmass="0.001" boundinertia="0.001"/>
  <worldbody>
    <body name="a"><joint name="ja" axis="0 0 1"/>
      <body name="a2" pos="1 0 0"><joint name="ja2" axis="0 0 1"/></body>
    </body>
    <body name="b" pos="1.2 0 0"><joint name="jb" axis="0 0 1"/></body>
    <body name="c" pos="0 -1 0"><joint name="jc" axis="0 0 1"/></body>
  </worldbody>
  <equality>
    <weld body1="a2" body2="b" relpose="0.5 0.2 0 0.8 0 0 0.6" anchor="0.1 0 0"/>
    <joint joint1="jc" joint2="ja" polycoef="0.1 -2 0 0 0"/>
    <joint joint1="ja2" polycoef="0.3 0 0 0 0" active="false"/>
  </equality>
</mujoco>
"""


def _weld_rows(d, e: int = 0):
    return (d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY) & (d.efc_id == e)


def test_weld_loop_and_joint_mimic_agree_with_mujoco(tmp_path):
    """A weld with an explicit relpose: at random joint values the loop frames' position
    difference is MuJoCo's weld position error; a configuration closedchain assembles
    closes MuJoCo's weld and its joint equality (``jc = 0.1 − 2·ja``, a URDF mimic)."""
    path = write(tmp_path, "weld.xml", WELD_XML)
    desc = read_description(path)
    (lp,) = desc.tables["loops"]
    assert lp["type"] == "weld"
    assert lp["frames"][0]["frame"] == "a2" and lp["frames"][1]["frame"] == "b"
    assert any("inactive" in s for s in desc.unresolved)
    urdf = desc.urdf_path.read_text()
    assert '<mimic joint="ja" multiplier="-2.0" offset="0.1"/>' in urdf
    spec = write(tmp_path, "w.toml", 'name = "w"\nurdf = "weld.xml"\n[actuation]\n'
                 'joints = ["ja"]\n')
    mech = cc.load(spec)
    assert mech.mimics == {"jc": "ja"}
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    data = mech.model.createData()
    f1, f2 = mech.loops[0].frame_ids
    rng = np.random.default_rng(0)
    for _ in range(4):
        ja, ja2, jb = rng.uniform(-3, 3, 3)
        d.qpos[:] = [ja, ja2, jb, 0.1 - 2 * ja]
        mujoco.mj_forward(m, d)
        pin.framesForwardKinematics(mech.model, data, mech.q_from_values(
            {"ja": ja, "ja2": ja2, "jb": jb}, "t"))
        np.testing.assert_allclose(data.oMf[f1].translation - data.oMf[f2].translation,
                                   d.efc_pos[_weld_rows(d)][:3], atol=1e-12)
    res = cc.assemble(mech, mech.q_from_values({"ja": 0.3, "ja2": 0.2, "jb": 0.1}, "t"))
    assert res.is_closed()
    v = mech.q_to_values(res.q)
    d.qpos[:] = [v["ja"], v["ja2"], v["jb"], 0.0]
    pin.framesForwardKinematics(mech.model, data, res.q)
    d.qpos[3] = float(pin.log3(data.oMf[mech.model.getFrameId("c")].rotation)[2])
    assert d.qpos[3] == pytest.approx(0.1 - 2 * v["ja"], abs=1e-12)  # the mimic
    mujoco.mj_forward(m, d)
    assert _weld_rows(d).sum() == 6
    assert np.abs(d.efc_pos[_weld_rows(d)]).max() < 1e-9
    assert np.abs(d.efc_pos[_weld_rows(d, 1)]).max() < 1e-12


def test_equality_on_a_missing_body_exits_2_naming_file_and_entry(tmp_path, capsys):
    bad = XML.read_text().replace('body1="right_follower"', 'body1="no_such_body"')
    path = write(tmp_path, "bad.xml", bad)
    assert main(["info", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert str(path) in err and "no_such_body" in err and "line" in err


def test_tendon_and_polynomial_equalities_are_reported(tmp_path):
    xml = WELD_XML.replace('polycoef="0.1 -2 0 0 0"', 'polycoef="0.1 -2 0.5 0 0"').replace(
        "</equality>", '</equality>\n  <tendon><fixed name="t"><joint joint="ja" coef="1"/>'
        '<joint joint="jb" coef="1"/></fixed></tendon>\n  <actuator><motor tendon="t"/>'
        "</actuator>")
    desc = read_description(write(tmp_path, "p.xml", xml))
    assert any("degree > 1" in s for s in desc.unresolved)
    assert any("fixed tendon t" in s and "by hand" in s for s in desc.unresolved)
    assert "actuation" not in desc.tables


def test_info_on_a_urdf_does_not_import_mujoco():
    """Nor what only other commands need (pictures, the viewer, Dask, scipy, the process
    pool's multiprocessing: ≈ 20 ms), nor xml.sax and urllib.request (≈ 35 ms of start-up,
    once pulled in by the MJCF reader's quoting)."""
    import subprocess
    import sys

    heavy = ("mujoco", "matplotlib", "meshcat", "dask", "distributed", "scipy", "xml.sax",
             "urllib.request", "multiprocessing", "concurrent.futures")
    code = ("import sys; from closedchain.cli import main; "
            "assert main(['info', 'models/four_bar/crank_rocker.toml']) == 0; "
            f"bad = [m for m in {heavy!r} if m in sys.modules]; "
            "assert not bad, f'imported: {bad}'")
    p = subprocess.run([sys.executable, "-c", code], cwd=MODELS.parent, capture_output=True,
                       text=True)
    assert p.returncode == 0, p.stderr


@pytest.mark.parametrize("value", ["plain", "a&b<c>d", 'say "hi"', "it's", """both ' and \"""",
                                   "tab\there\nnew\rline", "", "ünïcødé"])
def test_quoteattr_is_the_standard_librarys(value):
    """The generated URDF's attribute quoting, kept off xml.sax (start-up time), makes what
    xml.sax.saxutils.quoteattr makes."""
    from xml.sax.saxutils import quoteattr as reference

    from closedchain.sources.mjcf import quoteattr

    assert quoteattr(value) == reference(value)


REF_XML = """<mujoco model="ref">
  <worldbody>
    <body name="arm">
      <joint name="j" type="hinge" axis="0 0 1" range="-60 90" ref="30"/>
      <geom type="box" size="0.1 0.02 0.02"/>
    </body>
  </worldbody>
</mujoco>
"""


def test_a_hinges_range_is_shifted_by_its_reference_angle(tmp_path):
    """MuJoCo measures a hinge from its ``ref``: at the body pose as written its qpos is
    ``ref`` (30° here), and its range (−60° to 90°) bounds that qpos. The URDF's zero is
    the pose as written, so its limits are the range less ``ref``: −90° to 60°."""
    xml = write(tmp_path, "ref.xml", REF_XML)
    model = pin.buildModelFromUrdf(str(read_description(xml).urdf_path))
    i = model.idx_qs[model.getJointId("j")]
    lo, hi = model.lowerPositionLimit[i], model.upperPositionLimit[i]
    assert (lo, hi) == pytest.approx((-math.pi / 2, math.pi / 3), abs=1e-6)
    m = mujoco.MjModel.from_xml_path(str(xml))
    assert m.qpos0[0] == pytest.approx(math.pi / 6)
    assert (lo + m.qpos0[0], hi + m.qpos0[0]) == pytest.approx(tuple(m.jnt_range[0]), abs=1e-6)
