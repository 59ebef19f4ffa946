"""``closedchain modes``: every assembly and working mode, against counts and poses built
from geometry alone (circle intersections, the four-bar's closed form, the 3-RPR's
univariate forward kinematics, the 3-RRR's elbow choices)."""

from __future__ import annotations

import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest

import closedchain as cc
from closedchain.cli import main
from closedchain.holds import ee_poses

MODELS = Path(__file__).resolve().parent.parent / "models"


def _matched(found: np.ndarray, expected: np.ndarray, tol: float) -> bool:
    """Whether the rows of ``found`` and ``expected`` pair off one to one within ``tol``."""
    if len(found) != len(expected):
        return False
    left = list(range(len(found)))
    for e in expected:
        d = [float(np.linalg.norm(found[i] - e)) for i in left]
        if not d or min(d) > tol:
            return False
        left.pop(int(np.argmin(d)))
    return True


def _angles(x: np.ndarray) -> np.ndarray:
    """Angles wrapped into (−π, π] (so poses compare modulo 2π)."""
    return np.angle(np.exp(1j * np.asarray(x)))


# ---------------------------------------------------------------------- five-bar
def test_five_bar_assembly_modes_are_the_two_circle_intersections():
    import geometry as G

    mech = cc.load(MODELS / "five_bar" / "five_bar.toml")
    t1, t5 = 1.9, 2.0
    B = G.A + G.L1 * np.array([math.cos(t1), math.sin(t1)])
    D = G.E + G.L4 * np.array([math.cos(t5), math.sin(t5)])
    P = np.array(G.circle_intersections(B, G.L2, D, G.L3))
    r = cc.modes(mech, {"j1": t1, "j5": t5})
    assert r.count == 2 and r.complete
    assert _matched(ee_poses(mech, r.configurations)[:, :2], P, 1e-8)
    for c in r.modes:
        assert c.q["j1"] == pytest.approx(t1, abs=1e-12)
        assert c.q["j5"] == pytest.approx(t5, abs=1e-12)


# ---------------------------------------------------------------------- four-bar
@pytest.mark.parametrize("theta", [0.3, 2.0, -2.6])
def test_crank_rocker_assembly_modes_are_the_closed_form_rocker_angles(theta):
    import geometry as G

    mech = cc.load(MODELS / "four_bar" / "crank_rocker.toml")
    phis = np.array(G.four_bar_phi(theta, **G.CRANK_ROCKER))
    r = cc.modes(mech, {"j1": theta})
    assert r.count == 2 and r.complete
    got = _angles([c.q["j3"] for c in r.modes])
    assert _matched(got[:, None], phis[:, None], 1e-8)


# ---------------------------------------------------------------------- 3-RPR
A_RPR = np.array([(0.0, 0.0), (1.591, 0.0), (0.0, 1.0)])
_TH = 0.882603
B2 = np.array([1.704, 0.0])
B3 = 2.084 * np.array([math.cos(_TH), math.sin(_TH)])


def rpr_forward(rho: np.ndarray, n: int = 200_000) -> np.ndarray:
    """Every platform pose (x, y, yaw) of the 3-RPR with leg lengths ``rho`` [m].

    For a yaw φ, legs 1 and 2 put B1 on the circle (A1, ρ1) and on the circle
    (A2 − R(φ)b2, ρ2): two branches of B1(φ); leg 3's residual |B1 + R(φ)b3 − A3|² − ρ3²
    vanishes at the assembly modes. Its roots on a fine grid of φ, refined by bisection.
    """
    def branch(phi: np.ndarray, sign: int) -> tuple[np.ndarray, np.ndarray]:
        c, s = np.cos(phi), np.sin(phi)
        C2 = A_RPR[1] - np.stack([c * B2[0] - s * B2[1], s * B2[0] + c * B2[1]], -1)
        d = np.linalg.norm(C2, axis=-1)
        a = (rho[0] ** 2 - rho[1] ** 2 + d ** 2) / (2 * d)
        h2 = rho[0] ** 2 - a ** 2
        u = C2 / d[:, None]
        nrm = np.stack([-u[:, 1], u[:, 0]], -1)
        P = a[:, None] * u + sign * np.sqrt(np.clip(h2, 0, None))[:, None] * nrm
        B3w = P + np.stack([c * B3[0] - s * B3[1], s * B3[0] + c * B3[1]], -1)
        f = np.sum((B3w - A_RPR[2]) ** 2, -1) - rho[2] ** 2
        return np.where(h2 >= 0, f, np.nan), P

    phi = np.linspace(-math.pi, math.pi, n, endpoint=False)
    poses = []
    for sign in (1, -1):
        f, _ = branch(phi, sign)
        g = np.roll(f, -1)
        for i in np.nonzero(np.isfinite(f) & np.isfinite(g) & (np.sign(f) != np.sign(g)))[0]:
            lo, hi = phi[i], phi[i] + 2 * math.pi / n
            flo = f[i]
            for _ in range(60):
                mid = 0.5 * (lo + hi)
                fm = branch(np.array([mid]), sign)[0][0]
                if np.sign(fm) == np.sign(flo):
                    lo, flo = mid, fm
                else:
                    hi = mid
            p = branch(np.array([lo]), sign)[1][0]
            poses.append((p[0], p[1], float(_angles(lo))))
    return np.array(poses)


@pytest.mark.parametrize("rho, expected", [((2.0, 1.9, 1.7), 6),
                                           ((1.081665, 1.148203, 2.445299), 2)])
def test_three_rpr_assembly_modes_are_the_roots_of_the_univariate_function(rho, expected):
    """(2.0, 1.9, 1.7) m: six real assembly modes (found by a search over leg lengths with
    the function above); the nominal leg lengths: two."""
    truth = rpr_forward(np.array(rho))
    assert len(truth) == expected  # guards the geometry itself
    mech = cc.load(MODELS / "three_rpr" / "three_rpr.toml")
    r = cc.modes(mech, {"p1": rho[0], "p2": rho[1], "p3": rho[2]})
    assert r.count == expected and r.complete
    pose = ee_poses(mech, r.configurations)[:, [0, 1, 5]]
    scale = np.array([1.0, 1.0, 1.0])
    assert _matched(pose * scale, truth * scale, 1e-7)


def test_three_rpr_working_modes_are_the_leg_sign_choices_without_limits():
    """At a platform pose each leg is (r_i, p_i) or (r_i + π, −p_i): eight joint
    configurations, one pose. The strokes (0.1 to 3 m) keep only the positive one; the 8
    lie on 8 components of the released slice, each of which must be seeded."""
    mech = cc.load(MODELS / "three_rpr" / "three_rpr.toml")
    pose = {"x": 0.6, "y": 0.9, "yaw": 0.0}
    d = float(np.linalg.norm(np.array([0.6, 0.9]) - A_RPR[0]))  # |B1 − A1| [m]
    limited = cc.modes(mech, pose)
    assert limited.count == 1 and limited.modes[0].q["p1"] == pytest.approx(d, abs=1e-9)
    free = cc.modes(mech, pose, limits=False)
    assert free.count == 8 and free.distinct_outputs == 1
    signs = {tuple(np.sign([c.q[f"p{i}"] for i in (1, 2, 3)]).astype(int)) for c in free.modes}
    assert signs == set(itertools.product((-1, 1), repeat=3))


# ---------------------------------------------------------------------- 3-RRR
def test_three_rrr_eight_working_modes_are_the_elbow_choices():
    import geometry as G

    centre, phi = (0.05, -0.04), 0.3
    combos = []
    for sides in itertools.product((0, 1), repeat=3):
        q = G.three_rrr_q(centre, phi, G.three_rrr_elbows(centre, phi, sides))
        combos.append([q["a1"], q["a2"], q["a3"]])
    mech = cc.load(MODELS / "three_rrr" / "three_rrr.toml")
    r = cc.modes(mech, {"x": centre[0], "y": centre[1], "yaw": phi})
    assert r.count == 8 and r.complete
    got = np.array([[c.q["a1"], c.q["a2"], c.q["a3"]] for c in r.modes])
    # compare on the unit circle: angles modulo 2π
    assert _matched(np.exp(1j * got).view(float), np.exp(1j * np.array(combos)).view(float),
                    1e-7)
    assert np.allclose(ee_poses(mech, r.configurations)[:, [0, 1, 5]], [*centre, phi],
                       atol=1e-9)
    assert r.distinct_outputs == 1  # one pose, eight elbow choices


def test_twins_inside_ball_joints_are_one_mode():
    """Of a Gough-Stewart pose's joint-space solutions, the ones that differ only inside
    its universal and spherical joints (modelled as revolutes: legs 2 and 5 turned half a
    turn about themselves, leg 1's spherical joint on its other Euler angles) are one
    mode; a leg 1 cm longer is another."""
    import geometry as G
    from test_idle import STEWART, _stewart_pose_values

    from closedchain.idle import without_twins
    from closedchain.modes import SAME_MODE

    mech = cc.load(STEWART)
    vals, _ = _stewart_pose_values(G._rz(0.3) @ G._rx(0.2), np.array([0.05, -0.02, 1.0]))
    twin = dict(vals)
    for k in (2, 5):
        twin[f"u{k}x"] += math.pi
        twin[f"u{k}y"] = math.pi - twin[f"u{k}y"]
    twin["s1x"], twin["s1y"], twin["s1z"] = (twin["s1x"] + math.pi, math.pi - twin["s1y"],
                                             twin["s1z"] + math.pi)
    q, qt = mech.q_from_values(vals, "t"), mech.q_from_values(twin, "t")
    other = mech.q_from_values(dict(vals, p3=vals["p3"] + 0.01), "t")
    assert mech.distance(q, qt) > 1.0
    kept = without_twins(mech, [q, qt, other], SAME_MODE)
    assert len(kept) == 2 and kept[0] is q and kept[1] is other


# ---------------------------------------------------------------------- command line
def test_modes_json_and_text(capsys):
    spec = str(MODELS / "three_rpr" / "three_rpr.toml")
    assert main(["modes", spec, "--hold", "p1=2.0", "--hold", "p2=1.9", "--hold", "p3=1.7",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["count"] == 6 == len(out["modes"]) and out["complete"] is True
    assert out["distinct_outputs"] == 6  # six platform poses
    assert out["hold"] == {"p1": 2.0, "p2": 1.9, "p3": 1.7}
    assert out["method"].startswith("slice-continuation")
    for m in out["modes"]:
        assert set(m["q"]) == {"r1", "p1", "s1", "r2", "p2", "r3", "p3"}
        assert m["q"]["p3"] == pytest.approx(1.7, abs=1e-12)
    assert 0 <= out["nearest"] < 6
    assert main(["modes", spec, "--hold", "p1=2.0", "--hold", "p2=1.9", "--hold",
                 "p3=1.7"]) == 0
    text = capsys.readouterr().out
    assert "6 modes" in text and text.count("regular") == 6 and "← nearest" in text


def test_holds_with_no_solution_are_an_empty_answer(capsys):
    spec = str(MODELS / "five_bar" / "five_bar.toml")
    assert main(["modes", spec, "--hold", "j1=3.14159", "--hold", "j5=0", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["count"] == 0 and out["modes"] == []


@pytest.mark.parametrize("argv, message", [
    (["--hold", "p1=2.0", "--hold", "p2=1.9"], "slice mobility 1"),
    (["--hold", "p1=2.0", "--hold", "p2=1.9", "--hold", "p3=5"], "outside the joint's limits"),
    (["--hold", "p9=1"], "unknown name 'p9'"),
    ([], "give the coordinates to hold"),
])
def test_bad_holds_exit_2_with_one_message(capsys, argv, message):
    rc = main(["modes", str(MODELS / "three_rpr" / "three_rpr.toml"), *argv])
    err = capsys.readouterr().err
    assert rc == 2 and message in err and len(err.strip().splitlines()) == 1


def test_modes_result_is_frozen_and_refuses_stale_ranks():
    mech = cc.load(MODELS / "five_bar" / "five_bar.toml")
    generic = cc.generic_ranks(mech)
    r = cc.modes(mech, {"j1": 1.9, "j5": 2.0}, generic)
    with pytest.raises(ValueError):
        r.configurations[0, 0] = 1.0
    mech.set_parameters({"L2": 1.05})
    with pytest.raises(cc.StaleError):
        cc.modes(mech, {"j1": 1.9, "j5": 2.0}, generic)


# ---------------------------------------------------------------------- crossings
def test_crossings_on_sampled_residuals():
    """The crossing detector on residuals with known roots (no mechanism)."""
    from closedchain.modes import crossings

    n = 64
    t = 2 * math.pi * np.arange(n) / n
    # a closed curve whose root near t = 0 falls between the last and the first sample
    g = np.sin(t + 0.5 * (2 * math.pi / n))
    assert len(crossings(g, closed=True, angle=False, touch=0.0)) == 2
    assert len(crossings(g, closed=False, angle=False, touch=0.0)) == 1
    # a wrapped angle jumping through ±π is not a crossing; through 0 it is
    w = np.angle(np.exp(1j * (t - 1.0)))
    assert len(crossings(w, closed=True, angle=True, touch=0.0)) == 1
    assert len(crossings(w, closed=True, angle=False, touch=0.0)) == 2
    # a curve that comes within 1e-4 of the value without crossing it (a double root
    # between samples): refined as a candidate
    d = (t - t[10]) ** 2 + 1e-4
    assert crossings(d, closed=False, angle=False, touch=0.1) == [10]
    assert crossings(d + 1.0, closed=False, angle=False, touch=0.1) == []
