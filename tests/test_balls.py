"""Ball joints modelled as three revolutes: their distance from the lock, and ``info``'s
warning when the nominal pose is near it (closedchain/balls.py)."""

from __future__ import annotations

import math
import shutil

import numpy as np
import pytest
from conftest import MODELS

import closedchain as cc
from closedchain.balls import lock_margins
from closedchain.cli import main


def x_first_delta(tmp_path):
    """The Delta as it first shipped: its ball joint turning about the rod's x axis (along
    the rod) first, then y, then z; the nominal values moved with the axes, so the pose is
    the same (R = Rx(0) Ry(-1.518417) Rz(0))."""
    d = tmp_path / "delta"
    shutil.copytree(MODELS / "delta", d)
    urdf = (d / "delta.urdf").read_text()
    a = urdf.index('<joint name="s1y"')
    b = urdf.index('<joint name="s1x"')
    c = urdf.index('<joint name="s1z"')
    first, second = urdf[a:b], urdf[b:c]
    first = first.replace('<axis xyz="0 1 0"/>', '<axis xyz="1 0 0"/>')
    second = second.replace('<axis xyz="1 0 0"/>', '<axis xyz="0 1 0"/>')
    (d / "delta.urdf").write_text(urdf[:a] + first + second + urdf[c:])
    toml = (d / "delta.toml").read_text()
    toml = toml.replace("s1y = -1.518417", "s1y = 0.0").replace("s1x = -0.000000",
                                                                  "s1x = -1.518417")
    (d / "delta.toml").write_text(toml)
    return d / "delta.toml"


def test_lock_margin_is_the_rods_angle_to_the_vertical(tmp_path):
    """With the x axis first, the lock is the rod along the platform's normal: the margin at
    the nominal pose is the angle between rod 1+ and the vertical, from its arm and
    universal joint angles alone (rod direction Ry(a1 + r1p1)·x̂ in the arm's vertical
    plane: acos|sin(a1 + r1p1)|), 3.0°."""
    spec = x_first_delta(tmp_path)
    mech = cc.load(spec)
    q = mech.nominal()
    assert np.linalg.norm(cc.residual(mech, q)) < 1e-6  # the same, closed pose
    locks = lock_margins(mech, q)
    assert [b.joints for b in locks] == [("s1y", "s1x", "s1z")]
    v = dict(zip(mech.joint_names, mech.coordinates(q[None])[0], strict=True))
    expect = math.acos(abs(math.sin(v["a1"] + v["r1p1"])))
    assert locks[0].margin == pytest.approx(expect, abs=1e-6)  # the nominal: 6 decimals
    assert math.degrees(locks[0].margin) == pytest.approx(3.0, abs=0.05)
    # the shipped order, y first, is far from it: the middle angle is 0
    shipped = cc.load(MODELS / "delta" / "delta.toml")
    assert lock_margins(shipped, shipped.nominal())[0].margin == pytest.approx(math.pi / 2)


def test_info_warns_of_a_ball_joint_near_its_lock(tmp_path, capsys):
    assert main(["info", str(x_first_delta(tmp_path))]) == 0
    out = capsys.readouterr().out
    assert "joints s1y, s1x, s1z (a ball joint as three revolutes) are 3.0° from their " \
           "lock at the nominal pose" in out
    for spec in ("delta/delta.toml", "stewart_gough/stewart_gough.toml",
                 "talos_double_support/talos_double_support.toml"):
        assert main(["info", str(MODELS / spec)]) == 0
        assert "from their lock" not in capsys.readouterr().out
