"""Dietmaier's 40-real-mode platform and the Gough–Stewart homotopy (closedchain/stewart_fk.py).

The checks do not trust the solver: leg lengths are recomputed from each pose and the
paper's numbers written out below (not the URDF), a plain real Newton written here finds
only poses in the solver's list, and on the shipped Gough–Stewart the 8 poses are checked
against the design's mirror symmetry.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from conftest import MODELS

import closedchain as cc
from closedchain import stewart_fk
from closedchain.cli import main
from closedchain.exceptions import ConfigurationError
from closedchain.holds import as_holds

#: Dietmaier (1998) via fkSGP's genSGP.py (models/dietmaier/README.md): leg i joins B[i] to
#: P[i] (platform frame) and has length L[i].
B = np.array([[0, 0, 0], [1.107915, 0, 0], [0.549094, 0.756063, 0],
              [0.735077, -0.223935, 0.525991], [0.514188, -0.526063, -0.368418],
              [0.590473, 0.094733, -0.205018]])
P = np.array([[0, 0, 0], [0.542805, 0, 0], [0.956919, -0.528915, 0],
              [0.665885, -0.353482, 1.402538], [0.478359, 1.158742, 0.107672],
              [-0.137087, -0.235121, 0.353913]])
L = np.array([1, 0.645275, 1.086284, 1.503439, 1.281933, 0.771071])
HOLD = {f"p{i + 1}": float(v) for i, v in enumerate(L)}
#: fkSGP's ground-truth pose, one of the 40.
R_GT = np.array([[-0.040450357031281, -0.932229494397471, 0.359599691867884],
                 [0.983337493748685, 0.026695523074364, 0.179818582009314],
                 [-0.177231887661606, 0.360881585597300, 0.915616371179918]])
T_GT = np.array([0.955868038233880, -0.046995628998516, -0.290013283037649])
SPEC = MODELS / "dietmaier" / "dietmaier.toml"


def platform_poses(mech: cc.Mechanism, Q: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """The end-effector frame's world placement at each row of ``Q`` (Pinocchio FK)."""
    data = mech.model.createData()
    out = []
    for q in Q:
        pin.forwardKinematics(mech.model, data, q)
        M = pin.updateFramePlacement(mech.model, data, mech.ee_frame_id)
        out.append((M.rotation.copy(), M.translation.copy()))
    return out


def pose_distance(a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray]) -> float:
    return float(np.abs(a[0] - b[0]).max() + np.abs(a[1] - b[1]).max())


@pytest.fixture(scope="module")
def dietmaier() -> tuple[cc.Mechanism, cc.ModesResult]:
    mech = cc.load(SPEC)
    return mech, cc.modes(mech, HOLD)


def test_ground_truth_closes_the_legs():
    """The data as transcribed: fkSGP's ground-truth pose closes all six legs."""
    d = np.linalg.norm(T_GT + P @ R_GT.T - B, axis=1)
    assert np.abs(d - L).max() < 1e-12


def test_forty_distinct_real_poses_closing_every_leg(dietmaier):
    mech, r = dietmaier
    assert r.method.startswith("gough-stewart-homotopy")
    assert r.complete
    assert r.count == 40 and r.distinct_outputs == 40
    poses = platform_poses(mech, r.configurations)
    for R, t in poses:
        assert np.abs(R.T @ R - np.eye(3)).max() < 1e-12 and np.linalg.det(R) > 0
        d = np.linalg.norm(t + P @ R.T - B, axis=1)
        assert np.abs(d - L).max() < 1e-9
    for i in range(40):
        for j in range(i):
            assert pose_distance(poses[i], poses[j]) > 1e-6, (i, j)
    assert min(pose_distance(p, (R_GT, T_GT)) for p in poses) < 1e-9
    for q, rec in zip(r.configurations, r.modes, strict=True):
        assert cc.closure_residual(mech, q)[1] < 1e-10
        for k, v in HOLD.items():
            assert rec.q[k] == pytest.approx(v, abs=1e-12)


def test_solver_alone_counts_forty_finite_and_eighty_eight_to_infinity():
    for seed in (0, 1):
        fk = stewart_fk.solve(B, P, L, seed=seed)
        assert (fk.paths, fk.finite, fk.at_infinity, fk.failed) == (128, 40, 88, 0)
        assert fk.complete and len(fk.poses) == 40


def _real_newton(start: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """Newton on the six leg lengths in (rotation vector, translation), from ``start``."""
    x = start.copy()
    for _ in range(60):
        def f(y: np.ndarray) -> np.ndarray:
            R = pin.exp3(y[:3])
            return np.sum((y[3:] + P @ R.T - B) ** 2, axis=1) - L ** 2
        r = f(x)
        if np.abs(r).max() < 1e-13:
            return pin.exp3(x[:3]), x[3:]
        J = np.array([(f(x + h) - f(x - h)) / 2e-7 for h in 1e-7 * np.eye(6)]).T
        try:
            x = x - np.linalg.lstsq(J, r, rcond=None)[0]
        except np.linalg.LinAlgError:
            return None
        if not np.isfinite(x).all() or np.abs(x).max() > 1e3:
            return None
    return None


def test_independent_real_newton_finds_only_listed_poses():
    fk = stewart_fk.solve(B, P, L)
    rng = np.random.default_rng(3)
    hits = 0
    for _ in range(150):
        sol = _real_newton(np.concatenate([rng.normal(size=3), rng.normal(size=3)]))
        if sol is None:
            continue
        hits += 1
        assert min(pose_distance(sol, p) for p in fk.poses) < 1e-7
    assert hits >= 10


def test_quadrics_vanish_on_random_poses():
    rng = np.random.default_rng(0)
    for _ in range(5):
        R, t = pin.exp3(rng.normal(size=3)), rng.normal(size=3)
        lengths = np.linalg.norm(t + P @ R.T - B, axis=1)
        x = stewart_fk.study_of(R, t)
        A = stewart_fk.quadrics(B, P, lengths)
        assert max(abs(x @ Ak @ x) for Ak in A) < 1e-12
        R2, t2 = stewart_fk.pose_of(-3 * x)
        assert np.abs(R2 - R).max() < 1e-12 and np.abs(t2 - t).max() < 1e-12


def test_stewart_gough_home_eight_poses_as_slice_continuation():
    """models/stewart_gough at its home leg lengths: the 8 distinct platform poses that
    slice-continuation's distinct_outputs gives (README), 4 above the base and their mirror
    images in the base plane (base and platform points are planar)."""
    mech = cc.load(MODELS / "stewart_gough" / "stewart_gough.toml")
    values = mech.q_to_values(cc.assemble_nominal(mech).q)
    r = cc.modes(mech, {n: values[n] for n in mech.actuated})
    assert r.method.startswith("gough-stewart-homotopy") and r.complete
    assert r.count == r.distinct_outputs == 8
    poses = platform_poses(mech, r.configurations)
    assert sum(t[2] > 0 for _, t in poses) == 4
    S = np.diag([1.0, 1.0, -1.0])
    for R, t in poses:
        mirror = (S @ R @ S, S @ t)
        assert min(pose_distance(mirror, p) for p in poses) < 1e-9
    home = (np.eye(3), np.array([0.0, 0.0, 0.9]))
    assert min(pose_distance(home, p) for p in poses) < 1e-5  # the spec's 6 decimals


def test_not_a_platform_or_not_its_legs_falls_back_or_exits_2(capsys):
    mech = cc.load(SPEC)
    generic = cc.generic_ranks(mech)
    pose = {"x": 0.478, "y": -0.781, "z": -0.402, "roll": 0.1, "pitch": 0.2, "yaw": 0.3}
    assert stewart_fk.modes(mech, as_holds(pose, mech), generic, tol=1e-8) is None
    with pytest.raises(ConfigurationError, match="six-leg platform"):
        cc.modes(mech, pose, generic, method="gough-stewart-homotopy")
    rpr = cc.load(MODELS / "three_rpr" / "three_rpr.toml")
    assert stewart_fk.recognise(rpr) is None
    args = ["modes", str(MODELS / "three_rpr" / "three_rpr.toml"), "--hold", "p1=2.0",
            "--hold", "p2=1.9", "--hold", "p3=1.7"]
    assert main([*args, "--method", "gough-stewart-homotopy"]) == 2
    assert "six-leg platform" in capsys.readouterr().err
    with pytest.raises(ConfigurationError, match="not one of"):
        cc.modes(rpr, {"p1": 2.0, "p2": 1.9, "p3": 1.7}, method="bogus")


def test_cli_json_says_method_and_complete(capsys):
    args = ["modes", str(SPEC), "--json"] + [a for k, v in HOLD.items()
                                              for a in ("--hold", f"{k}={v!r}")]
    assert main(args) == 0
    import json
    out = json.loads(capsys.readouterr().out)
    assert out["count"] == 40 and out["complete"] is True
    assert out["method"].startswith("gough-stewart-homotopy")
    assert math.isclose(out["modes"][0]["q"]["p4"], 1.503439)


def test_incomplete_homotopy_is_said_as_such():
    """The text of an incomplete result names what failed for the method that ran."""
    from dataclasses import replace

    import numpy as np

    import closedchain as cc
    from closedchain.report import modes_text

    mech = cc.load(MODELS / "five_bar" / "five_bar.toml")
    r = cc.modes(mech, {"j1": 1.9, "j5": 2.0})
    assert "traced curve" in modes_text(replace(r, complete=False), mech)
    hom = replace(r, complete=False, method="gough-stewart-homotopy: 128 paths, 1 failed",
                  configurations=np.array(r.configurations))
    assert "homotopy path neither converged" in modes_text(hom, mech)
