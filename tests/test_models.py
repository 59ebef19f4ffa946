"""The model library: each model's known singularities, from geometry built in this file."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from conftest import MODELS, shipped_specs
from scipy.optimize import least_squares

import closedchain as cc
from closedchain.cli import main
from closedchain.scan import scan


@pytest.mark.parametrize("spec", shipped_specs(), ids=lambda p: p.stem)
def test_info_runs_on_every_model(spec, capsys):
    """Walks models/: a new model cannot be added untested."""
    assert main(["info", str(spec), "--json"]) == 0
    assert "mobility" in capsys.readouterr().out


def test_every_model_folder_has_a_readme():
    for d in sorted(p for p in MODELS.iterdir() if p.is_dir()):
        assert (d / "README.md").is_file(), d


#: Models with a whole C-space branch that is singular (a crank locked while the mechanism
#: moves): a random assembled pose lands there with positive probability, not zero.
SINGULAR_BRANCHES = {"rhombus", "kite"}


def test_random_regular_configurations_are_regular():
    """A random assembled configuration of every model is regular (probability one), except
    on the models with singular branches, which still have regular ones."""
    rng = np.random.default_rng(5)
    for spec in shipped_specs():
        mech = cc.load(spec)
        g = cc.generic_ranks(mech)
        types = []
        for _ in range(20):
            res = cc.assemble(mech, mech.random_configuration(rng))
            if res.is_closed():
                types.append(cc.classify(mech, res.q, g).types)
                if spec.stem not in SINGULAR_BRANCHES or types[-1] == ():
                    break
        assert types, spec.stem
        assert types[-1] == (), (spec.stem, types)  # a random pose is regular


# ------------------------------------------------------------------ planar 6R (Fig. 12)
def planar_6r_q(angles_a: tuple[float, float, float]) -> dict[str, float]:
    """A closed 6R from the left chain's joint values: the right chain (two unit links from
    (1, 0)) reaches the cut point by a circle intersection."""
    a1, a2, a3 = angles_a
    th = np.cumsum([a1, a2, a3])
    P = sum(np.array([math.cos(t), math.sin(t)]) for t in th)
    F = np.array([1.0, 0.0])
    d = np.linalg.norm(P - F)
    h = math.sqrt(1 - (d / 2) ** 2)
    mid = (F + P) / 2
    n = np.array([-(P - F)[1], (P - F)[0]]) / d
    E = mid + h * n  # the elbow of the right chain
    b1 = math.atan2(E[1] - F[1], E[0] - F[0])
    b2 = math.atan2(P[1] - E[1], P[0] - E[0]) - b1
    return {"j1": a1, "j2": a2, "j3": a3, "j6": b1, "j5": b2}


def test_planar_6r_end_effector_singularity_moves_with_the_frame():
    """Fig. 12: with links a1 and a2 aligned (j2 = 0) the middle of a2 cannot move along a2
    (12a); the middle of the adjacent link a3 can move in every direction (12b)."""
    ee_a2 = cc.load(MODELS / "planar_6r" / "planar_6r_ee_a2.toml")
    ee_a3 = cc.load(MODELS / "planar_6r" / "planar_6r_ee_a3.toml")
    ga2, ga3 = cc.generic_ranks(ee_a2), cc.generic_ranks(ee_a3)
    for a1, a3 in ((1.2, -1.9), (2.0, -2.4), (1.6, -2.2)):
        v = planar_6r_q((a1, 0.0, a3))
        c = cc.classify(ee_a2, ee_a2.q_from_values(v, "t"), ga2)
        assert c.types == ("end_effector",)
        (d,) = c.lost_output_directions  # along the aligned links
        assert abs(abs(d["x"] * math.cos(a1) + d["y"] * math.sin(a1)) - 1) < 1e-9
        assert cc.classify(ee_a3, ee_a3.q_from_values(v, "t"), ga3).types == ()
    v = planar_6r_q((1.2, -0.7, -1.3))  # a generic pose: regular for both
    assert cc.classify(ee_a2, ee_a2.q_from_values(v, "t"), ga2).types == ()


# ------------------------------------------------------------------ spherical 6R (Figs 5, 7, 8)
TWIST = math.radians(60)


def rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def spherical_fk(q: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
    """End rotation and the six joint axes (world) of the spherical chain."""
    R = np.eye(3)
    axes = []
    for i, qi in enumerate(q):
        R = R @ (rx(TWIST) if i else np.eye(3))
        axes.append(R[:, 2].copy())
        R = R @ rz(qi)
    return R @ rx(TWIST), axes


def spherical_pose(coplanar: tuple[int, int, int], start: np.ndarray) -> np.ndarray:
    """A closed configuration whose axes ``coplanar`` (0-based) lie in one plane."""
    def f(q):
        R, ax = spherical_fk(q)
        return np.concatenate([(R - np.eye(3)).ravel(),
                               [np.linalg.det(np.column_stack([ax[i] for i in coplanar]))]])
    sol = least_squares(f, start, xtol=1e-15, ftol=1e-15, gtol=1e-15)
    assert np.abs(f(sol.x)).max() < 1e-12
    _, ax = spherical_fk(sol.x)
    assert abs(np.linalg.det(np.column_stack(ax[:3]))) > 1e-3  # not all axes coplanar
    return sol.x


def sph(name: str):
    mech = cc.load(MODELS / "spherical_6r" / f"{name}.toml")
    return mech, cc.generic_ranks(mech)


def q_of(mech, q):
    return mech.q_from_values({f"j{i + 1}": float(x) for i, x in enumerate(q)}, "t")


def test_spherical_6r_configuration_space_singularity():
    """Fig. 5: at q = 0 all six axes lie in the y-z plane: rank H = 2 < 3."""
    _, axes = spherical_fk(np.zeros(6))
    assert np.abs(np.array(axes)[:, 0]).max() < 1e-15
    mech, g = sph("spherical_6r")
    c = cc.classify(mech, q_of(mech, np.zeros(6)), g)
    assert "configuration_space" in c.types and c.ranks.constraint == 2


def test_spherical_6r_actuator_singularity_is_where_the_passive_axes_are_coplanar():
    """rank [H; S_a] < 6 ⇔ the passive columns of H (their axes) are dependent: with j1 j3 j5
    actuated the singularity is at coplanar *passive* axes (j2, j4, j6), not actuated ones
    (the paper's text says the actuated axes)."""
    mech, g = sph("spherical_6r")
    start = np.array([0.05, 1.8, -1.42, 1.79, -0.75, -0.31])  # far from q = 0
    q_passive = spherical_pose((1, 3, 5), start)
    q_active = spherical_pose((0, 2, 4), start)
    cp = cc.classify(mech, q_of(mech, q_passive), g)
    assert cp.types == ("actuator",)
    assert cc.classify(mech, q_of(mech, q_active), g).types == ()
    # Fig. 8a: moving the actuator from j5 to j4 makes the same pose regular
    mv, gm = sph("spherical_6r_moved")
    assert cc.classify(mv, q_of(mv, q_passive), gm).types == ()
    # Fig. 8b: a fourth actuator (redundant actuation) removes it too
    rd, gr = sph("spherical_6r_redundant")
    assert gr.actuation(rd.n_actuated) == "redundant"
    assert cc.classify(rd, q_of(rd, q_passive), gr).types == ()


# ------------------------------------------------------------------ example-robot-data
def test_panda_welded_self_motion_and_its_singularities():
    mech = cc.load(MODELS / "panda_welded" / "panda_welded.toml")
    g = cc.generic_ranks(mech)
    assert g.mobility == 1  # the fingers (and the mimic finger with them) are locked
    assert mech.locked == {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}
    r = scan(mech, g)  # within the joint limits: arcs ended by the limits
    for q in r.cover.q[::25]:
        assert np.linalg.norm(cc.residual(mech, q)) < 1e-9
        assert mech.in_limits(q)
    full = scan(mech, g, limits=False)  # the whole self-motion: closed curves
    assert full.cover.closed and all(full.cover.closed.values())
    # joint 1 is no coordinate where it turns back along the self-motion: find its turning
    # points on each traced curve (samples in order), then compare modulo 2π
    q1 = mech.coordinates(full.cover.q)[:, 0]
    turning = []
    for cid in np.unique(full.cover.curve):
        x = q1[full.cover.curve == cid]
        inc = (np.diff(np.concatenate([x, x[:1]])) + math.pi) % (2 * math.pi) - math.pi
        d = np.sign(inc)
        turning += [x[i] for i in np.nonzero(d != np.roll(d, 1))[0]]
    act = [p.classification.q["panda_joint1"] for p in full.singular_points
           if "actuator" in p.classification.types]
    assert len(turning) >= 2 and len(act) >= 2  # (8 components; joint 1 winds on most)
    def gap(a, b):
        return abs((a - b + math.pi) % (2 * math.pi) - math.pi)
    for a in act:  # every actuator singularity is a turning point of joint 1 ...
        assert min(gap(a, t) for t in turning) < 2e-2
    for t in turning:  # ... and every turning point was found
        assert min(gap(a, t) for a in act) < 2e-2


def test_solo12_straight_knee_is_a_body_end_effector_singularity():
    """With the front-left knee straight (FL_KFE = 0) the body cannot move along that leg:
    an end-effector singularity of the body. It is not an actuator singularity: with all 12
    joints locked and four feet fixed the body cannot move (rank [H; S_a] = nv always)."""
    mech = cc.load(MODELS / "solo12_stance" / "solo12_stance.toml")
    g = cc.generic_ranks(mech)
    assert (g.mobility, mech.n_actuated, g.actuation(mech.n_actuated)) == (6, 12, "redundant")
    res = cc.assemble_request(mech, {"FL_KFE": 0.0}, "t")
    c = cc.classify(mech, res.q, g)
    assert c.types == ("end_effector",)
    # geometry: hip (HFE), knee and foot aligned in the leg's plane (normal to the KFE axis)
    data = mech.model.createData()
    pin.forwardKinematics(mech.model, data, res.q)
    pin.updateFramePlacements(mech.model, data)
    kfe = mech.model.getJointId("FL_KFE")
    axis = data.oMi[kfe].rotation[:, 1]
    hip = data.oMi[mech.model.getJointId("FL_HFE")].translation
    knee = data.oMi[kfe].translation
    foot = data.oMf[mech.model.getFrameId("FL_FOOT")].translation
    assert abs(np.cross(knee - hip, foot - knee) @ axis) < 1e-9
    nominal = cc.classify(mech, cc.assemble(mech, mech.nominal()).q, g)
    assert nominal.types == ()


def test_talos_double_support_nominal_stance():
    mech = cc.load(MODELS / "talos_double_support" / "talos_double_support.toml")
    g = cc.generic_ranks(mech)
    assert g.constraint == 12 and mech.nv == 38 and g.mobility == 26
    res = cc.assemble(mech, mech.nominal())
    assert res.is_closed()
    c = cc.classify(mech, res.q, g)
    assert c.types == () and c.manipulability.volume > 0


# ------------------------------------------------------------------ planar 3-RRR
def test_three_rrr_type_one_and_type_two():
    import geometry as G

    mech = cc.load(MODELS / "three_rrr" / "three_rrr.toml")
    g = cc.generic_ranks(mech)
    assert (g.mobility, g.end_effector) == (3, 3)
    R = G.RRR
    # Type II: platform centred, turned so that every distal link points at the centre
    r = R["rp"] + R["l2"]
    phi = math.acos((R["rb"] ** 2 + r**2 - R["l1"] ** 2) / (2 * R["rb"] * r))
    A, C = G.three_rrr_points((0.0, 0.0), phi)
    B = [c / np.linalg.norm(c) * r for c in C]  # on the ray from the centre through C_i
    for a, b in zip(A, B, strict=True):
        assert abs(np.linalg.norm(b - a) - R["l1"]) < 1e-12
    c2 = cc.classify(mech, mech.q_from_values(G.three_rrr_q((0, 0), phi, B), "t"), g)
    assert c2.types == ("actuator",) and c2.gosselin_angeles == "II"
    assert c2.actuator_singularity == "nondegenerate"
    # Type I: leg 1 stretched (A1, B1, C1 collinear), the other legs generic
    for beta in np.linspace(-2.5, -0.5, 9):
        u = np.array([math.cos(beta), math.sin(beta)])
        C1 = A[0] + (R["l1"] + R["l2"]) * u
        center = C1 - R["rp"] * np.array([math.cos(math.radians(90) + 0.2),
                                          math.sin(math.radians(90) + 0.2)])
        try:
            Bs = G.three_rrr_elbows(center, 0.2)
        except ValueError:
            continue
        Bs[0] = A[0] + R["l1"] * u
        c1 = cc.classify(mech, mech.q_from_values(G.three_rrr_q(center, 0.2, Bs), "t"), g)
        assert c1.types == ("end_effector",) and c1.gosselin_angeles == "I"
        break
    else:
        pytest.fail("no Type I pose built")
    # a regular pose
    q = mech.q_from_values(G.three_rrr_q((0.05, -0.02), 0.35,
                                         G.three_rrr_elbows((0.05, -0.02), 0.35, (1, 1, 1))), "t")
    assert cc.classify(mech, q, g).types == ()


# ------------------------------------------------------------------ Gough-Stewart
@pytest.mark.parametrize("height", [0.6, 0.9, 1.4])
def test_stewart_fichter_singularity_at_plus_minus_90_degrees(height):
    import geometry as G
    sys_path = str(MODELS.parent / "scripts")
    import sys
    if sys_path not in sys.path:
        sys.path.insert(0, sys_path)
    from make_models import stewart_points

    B, P, conn = stewart_points()
    mech = cc.load(MODELS / "stewart_gough" / "stewart_gough.toml")
    g = cc.generic_ranks(mech)
    assert (g.constraint, g.mobility) == (15, 6)
    t = np.array([0.0, 0.0, height])
    for rot, singular in ((0.0, False), (math.pi / 2, True), (-math.pi / 2, True),
                          (0.7, False)):
        R = G._rz(rot)
        q = mech.q_from_values(G.stewart_q(B, P, conn, R, t), "t")
        c = cc.classify(mech, q, g)
        det = G.stewart_line_det(B, P, conn, R, t)  # independent: the legs' Plücker lines
        assert (abs(det) < 1e-12) == singular
        if singular:
            assert c.types == ("actuator",) and c.gosselin_angeles == "II"
        else:
            assert c.types == ()


def test_readme_models_table_is_current():
    import subprocess
    import sys

    p = subprocess.run([sys.executable, str(MODELS.parent / "scripts" / "models_table.py"),
                        "--check"], capture_output=True, text=True)
    assert p.returncode == 0, p.stdout


# ------------------------------------------------------------------ Delta
def test_delta_type_one_at_an_aligned_forearm():
    import geometry as G

    d = G.DELTA
    mech = cc.load(MODELS / "delta" / "delta.toml")
    g = cc.generic_ranks(mech)
    assert (g.constraint, g.mobility) == (15, 3)
    for th in (2.0, 2.2):
        ex = np.array([math.cos(th), 0.0, -math.sin(th)])  # arm 1's direction
        p = np.array([d["rb"] - d["rp"], 0.0, 0.0]) + (d["upper"] + d["fore"]) * ex
        c = cc.classify(mech, mech.q_from_values(G.delta_q(p, theta1=th), "t"), g)
        assert c.types == ("end_effector",) and c.gosselin_angeles == "I"
        (lost,) = c.lost_output_directions
        assert abs(abs(lost["x"] * ex[0] + lost["z"] * ex[2]) - 1) < 1e-9
    for p in ((0.0, 0.0, -0.35), (0.05, -0.03, -0.4), (-0.08, 0.06, -0.3)):
        c = cc.classify(mech, mech.q_from_values(G.delta_q(p), "t"), g)
        assert c.types == ()
        assert np.linalg.norm(cc.residual(mech, mech.q_from_values(G.delta_q(p), "t"))) < 1e-12


def test_delta_three_parallel_forearms():
    """Each elbow right above its arm's platform joint (cos θ = (rp − rb)/upper) puts the
    three forearms parallel, to p − E: with the arms locked the level platform translates
    on a sphere and can tilt (the parallelograms' planes all contain the forearms'
    direction). It happens on a circle at each height: at z = −0.3, radius √(fore² −
    (z − E_z)²) ≈ 0.125. There the C-space is singular (H loses a rank, four tangent
    directions) and S_a T keeps rank 1 (the arms move only together)."""
    import geometry as G

    d = G.DELTA
    mech = cc.load(MODELS / "delta" / "delta.toml")
    g = cc.generic_ranks(mech)
    ct = (d["rp"] - d["rb"]) / d["upper"]
    ez = d["upper"] * math.sqrt(1 - ct**2)  # the elbows' height (θ < 0: above the base)
    r = math.sqrt(d["fore"] ** 2 - (-0.3 - ez) ** 2)
    for ang in (0.0, 1.0, 2.5):
        v = G.delta_q((r * math.cos(ang), r * math.sin(ang), -0.3))
        assert all(abs(v[f"a{i}"] + math.acos(ct)) < 1e-9 for i in (1, 2, 3))
        q = mech.q_from_values(v, "t")
        assert np.linalg.norm(cc.residual(mech, q)) < 1e-12
        c = cc.classify(mech, q, g)
        assert c.types == ("configuration_space", "actuator")
        assert (c.ranks.constraint, c.ranks.tangent_dimension, c.ranks.actuator) == (14, 4, 1)
