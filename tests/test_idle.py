"""Idle freedoms (closedchain.idle): found where a body spins without moving anything else,
not found where the joints merely sit at one point, and quotiented out so that mobility,
actuation and every classification are the mechanism's without them."""

from __future__ import annotations

import math
import sys
import tomllib
from dataclasses import replace
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from conftest import MODELS, shipped_specs

import closedchain as cc
from closedchain.assembly import assemble
from closedchain.cli import main
from closedchain.constraints import constraint_jacobian
from closedchain.mechanism import Mechanism
from closedchain.spec import load_spec, spec_from_dict

GEPETTO_5BAR = MODELS / "gepetto_5bar_linkage" / "robot.urdf"
GEPETTO_DELTA = MODELS / "gepetto_robot_delta" / "robot.urdf"
STEWART_SS = MODELS / "stewart_ss" / "stewart_ss.toml"
STEWART = MODELS / "stewart_gough" / "stewart_gough.toml"


def _keep(path: Path, **changes) -> Mechanism:
    """The mechanism with its idle freedoms kept (spec ``idle = "keep"``)."""
    return Mechanism(replace(load_spec(path), idle="keep", **changes))


def _assembled(mech: Mechanism, n: int, seed: int = 1) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        res = assemble(mech, mech.random_configuration(rng))
        if res.is_closed():
            out.append(res.q)
    return out


def test_gepetto_5bar_spin_is_the_one_idle_freedom_and_moves_nothing():
    """Gepetto's 5-bar: the cut joints closedloop1_A and closedloop1_B sit on one axis after
    the weld closes, so turning them against each other is a motion of the loops. Built here
    from H alone: the null vector of H's two columns of those joints; checked by finite
    differences to move no joint origin."""
    mech = _keep(GEPETTO_5BAR)
    assert mech.idle.count == 1 and set(mech.idle.joints) == {"closedloop1_A", "closedloop1_B"}
    assert not mech.idle.locked
    assert cc.generic_ranks(mech).mobility == 3  # the inflated figure of the issue
    a, b = (mech.joint(n).idx_v for n in ("closedloop1_A", "closedloop1_B"))
    for q in _assembled(mech, 3):
        H = constraint_jacobian(mech, q)
        _, s, vt = np.linalg.svd(H[:, [a, b]])
        assert s[-1] < 1e-9  # the two columns are dependent: a spin
        v = np.zeros(mech.nv)
        v[[a, b]] = vt[-1]
        assert np.abs(H @ v).max() < 1e-9
        eps = 1e-6
        d0, d1 = mech.model.createData(), mech.model.createData()
        pin.forwardKinematics(mech.model, d0, q)
        pin.forwardKinematics(mech.model, d1, pin.integrate(mech.model, q, eps * v))
        moved = max(np.linalg.norm(d1.oMi[j].translation - d0.oMi[j].translation)
                    for j in range(1, mech.model.njoints))
        assert moved < 1e-9


def test_gepetto_models_get_their_true_mobility():
    """The issue's figures: 5-bar 3 -> 2, planar delta 5 -> 2, both exactly actuated."""
    for path, idle, m in ((GEPETTO_5BAR, 1, 2), (GEPETTO_DELTA, 3, 2)):
        mech = cc.load(path)
        g = cc.generic_ranks(mech)
        assert (mech.idle.count, len(mech.idle.locked), g.mobility) == (idle, idle, m)
        assert g.actuation(mech.n_actuated) == "exact"


def test_spherical_6r_is_not_flagged_though_its_joints_sit_at_one_point():
    """All six axes through the origin: no motion moves a joint origin, but every motion of
    an under-actuated spherical 6R (two actuators, no end effector) turns joint axes."""
    spec = load_spec(MODELS / "spherical_6r" / "spherical_6r.toml")
    mech = Mechanism(replace(spec, actuated=("j1", "j3"), idle="keep"))
    assert mech.idle.count == 0
    assert cc.generic_ranks(mech).mobility == 3


@pytest.mark.parametrize("spec", [p for p in shipped_specs() if p != STEWART_SS],
                         ids=lambda p: p.stem)
def test_no_shipped_model_but_the_spinning_stewart_has_idle_freedoms(spec):
    assert cc.load(spec).idle.count == 0


def _stewart_pose_values(R: np.ndarray, t: np.ndarray) -> dict[str, float]:
    import geometry as G
    scripts = str(MODELS.parent / "scripts")
    if scripts not in sys.path:
        sys.path.insert(0, scripts)
    from make_models import stewart_points

    B, P, conn = stewart_points()
    return G.stewart_q(B, P, conn, R, t), G.stewart_line_det(B, P, conn, R, t)


def test_sps_stewart_has_six_spins_and_the_ups_classifications():
    """The S-P-S platform: mobility 12 with its legs' spins kept, 6 after the quotient, exact
    actuation, and at the same platform poses the classification (types, sub-type,
    Gosselin-Angeles type, σ_min) of the shipped U-P-S platform -- at regular poses and at
    Fichter's singular ones (platform turned ±90°, legs' Plücker lines dependent)."""
    import geometry as G

    kept = _keep(STEWART_SS)
    assert kept.idle.count == 6
    assert cc.generic_ranks(kept).mobility == 12
    ss, ups = cc.load(STEWART_SS), cc.load(STEWART)
    assert sorted(ss.idle.locked) == [f"b{k}z" for k in range(1, 7)]
    gs, gu = cc.generic_ranks(ss), cc.generic_ranks(ups)
    assert (gs.mobility, gs.actuation(ss.n_actuated)) == (6, "exact")
    for rot, tilt, z in ((0.0, 0.0, 0.9), (math.pi / 2, 0.0, 0.9), (-math.pi / 2, 0.0, 1.2),
                         (0.7, 0.2, 1.0), (0.3, -0.4, 0.8)):
        R = G._rz(rot) @ G._rx(tilt)
        vals, det = _stewart_pose_values(R, np.array([0.0, 0.0, z]))
        cu = cc.classify(ups, ups.q_from_values(vals, "t"), gu)
        vs = {k.replace("u", "b", 1) if k[0] == "u" else k: v for k, v in vals.items()}
        cs = cc.classify(ss, ss.q_from_values(vs, "t"), gs)
        assert cs.residual < 1e-9 and cu.residual < 1e-9
        assert (cs.types, cs.actuator_singularity, cs.gosselin_angeles) == \
            (cu.types, cu.actuator_singularity, cu.gosselin_angeles)
        assert ("actuator" in cs.types) == (abs(det) < 1e-12)
        for f in ("actuator", "end_effector", "constraint"):
            a, b = getattr(cs.sigma_min, f), getattr(cu.sigma_min, f)
            assert (a is None) == (b is None) and (a is None or abs(a - b) < 1e-9)


def test_info_reports_idle_and_keep_opts_out(tmp_path, capsys):
    import json

    assert main(["info", "--json", str(GEPETTO_5BAR)]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["mobility"] == 2 and d["idle"]["count"] == 1 and d["idle"]["quotient"]
    assert list(d["idle"]["locked"]) == ["closedloop1_A"]
    assert main(["info", str(GEPETTO_5BAR)]) == 0
    out = capsys.readouterr().out
    assert "idle freedoms: 1" in out and "quotiented out by locking closedloop1_A" in out
    data = tomllib.loads((MODELS / "stewart_ss" / "stewart_ss.toml").read_text())
    data["idle"] = "keep"
    m = Mechanism(spec_from_dict(data, "s.toml", MODELS / "stewart_ss"))
    assert m.idle.count == 6 and not m.idle.locked
    (tmp_path / "s.toml").write_text(
        (MODELS / "stewart_ss" / "stewart_ss.toml").read_text().replace(
            'urdf = "stewart_ss.urdf"',
            f'urdf = "{MODELS / "stewart_ss" / "stewart_ss.urdf"}"\nidle = "drop"'))
    assert main(["info", str(tmp_path / "s.toml")]) == 2
    err = capsys.readouterr().err
    assert "idle: must be one of quotient, keep" in err and "Traceback" not in err


def test_twins_inside_ball_joints_have_one_physical_signature():
    """A universal joint as two revolutes reaches one leg direction with (α, β) and
    (α + π, π − β) -- the leg turned half a turn about itself -- and a spherical joint as
    three revolutes one orientation with (a, b, c) and (a + π, π − b, c + π): the same bodies
    in the same places. Their signatures agree; an elbow flip of the 3-RRR (another place
    for a body) and a different leg length do not."""
    import geometry as G

    from closedchain.idle import physical_signature

    mech = cc.load(STEWART)
    vals, _ = _stewart_pose_values(G._rz(0.3) @ G._rx(0.2), np.array([0.05, -0.02, 1.0]))
    q = mech.q_from_values(vals, "t")
    twin = dict(vals)
    for k in (2, 5):
        twin[f"u{k}x"] += math.pi
        twin[f"u{k}y"] = math.pi - twin[f"u{k}y"]
    twin["s1x"] += math.pi
    twin["s1y"] = math.pi - twin["s1y"]
    twin["s1z"] += math.pi
    qt = mech.q_from_values(twin, "t")
    assert mech.distance(q, qt) > 1.0  # far apart in joint space
    assert cc.classify(mech, qt, cc.generic_ranks(mech)).residual < 1e-9
    S = physical_signature(mech, np.array([q, qt]))
    assert np.abs(S[0] - S[1]).max() < 1e-12
    other = dict(vals, p3=vals["p3"] + 0.01)
    assert np.abs(physical_signature(mech, mech.q_from_values(other, "t"))[0] - S[0]).max() > 1e-3
    rrr = cc.load(MODELS / "three_rrr" / "three_rrr.toml")
    centre, phi = (0.05, 0.02), 0.1
    qa, qb = (rrr.q_from_values(G.three_rrr_q(centre, phi, G.three_rrr_elbows(centre, phi, s)),
                                "t") for s in ((0, 0, 0), (1, 0, 0)))
    Sr = physical_signature(rrr, np.array([qa, qb]))
    assert np.abs(Sr[0] - Sr[1]).max() > 1e-3  # elbow 1 elsewhere: a different mode


WRIST_URDF = """<robot name="wrist">
  <link name="base"/>
  <link name="arm"/>
  <link name="tool"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <joint name="roll" type="revolute">
    <parent link="arm"/><child link="tool"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
</robot>
"""


def test_a_tool_turned_about_its_own_axis_is_another_physical_configuration(tmp_path):
    """A tool on a roll joint whose axis runs through the tool frame: turning it moves no
    joint origin, no joint axis and not the tool frame's origin -- only the tool frame's
    orientation, which the signature must therefore carry (by 2 sin(θ/2) in each of the two
    turned axes' columns: a rotation by θ about x moves y and z by that much)."""
    from closedchain.idle import physical_signature

    (tmp_path / "wrist.urdf").write_text(WRIST_URDF)
    (tmp_path / "wrist.toml").write_text('name = "wrist"\nurdf = "wrist.urdf"\n'
                                         '[actuation]\njoints = ["j1", "roll"]\n'
                                         '[end_effector]\nframe = "tool"\n')
    mech = cc.load(tmp_path / "wrist.toml")
    q = np.zeros(mech.nq)
    turned = q.copy()
    turned[mech.joint("roll").idx_q] = 0.7
    S = physical_signature(mech, np.array([q, turned]))
    R0 = np.eye(3)
    c, s = math.cos(0.7), math.sin(0.7)
    R1 = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    assert np.abs(S[1] - S[0]).max() == pytest.approx(np.abs(R1 - R0).max(), rel=1e-12)
