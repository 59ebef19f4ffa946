"""``scan`` against analytic truth: every singular locus found, no false singularities."""

from __future__ import annotations

import itertools
import json
import math

import geometry as G
import numpy as np
import pytest
from conftest import MODELS
from held_assemblies import far_assemblies

import closedchain as cc
from closedchain.holds import parse_holds
from closedchain.scan import nearest_on_branch, scan, write_results


@pytest.fixture(scope="module")
def five_bar_scan():
    mech = cc.load(MODELS / "five_bar" / "five_bar.toml")
    return mech, scan(mech)


def test_four_bar_parallelogram_bifurcations():
    """Lecture Fig. 7.5: both branches traced, exactly the two bifurcation points (all links
    collinear: θ = φ = 0 and θ = φ = π), nothing else."""
    mech = cc.load(MODELS / "four_bar" / "parallelogram.toml")
    r = scan(mech)
    assert r.cover.branches == 2 and r.cover.method == "continuation"
    assert r.singular_branches == ()
    got = sorted(round(abs(p.classification.q["j1"]), 9) for p in r.singular_points)
    assert got == [0.0, round(math.pi, 9)]
    for p in r.singular_points:
        c = p.classification
        assert c.types == ("configuration_space", "actuator")
        assert abs(math.sin(c.q["j1"])) < 1e-9 and abs(math.sin(c.q["j3"])) < 1e-9
    # both branches: the parallelogram (φ = θ) and the anti-parallelogram
    coords = mech.coordinates(r.cover.q)
    phi_minus_theta = np.abs(np.angle(np.exp(1j * (coords[:, 2] - coords[:, 0]))))
    assert (phi_minus_theta < 1e-6).sum() > 100 and (phi_minus_theta > 0.1).sum() > 100


def test_four_bar_crank_rocker_limit_positions():
    mech = cc.load(MODELS / "four_bar" / "crank_rocker.toml")
    r = scan(mech)
    assert r.cover.branches == 2  # the two assembly modes
    d = G.CRANK_ROCKER
    expected = []
    for stretched in (True, False):
        th, ph = G.four_bar_crank_coupler_aligned(d["g"], d["a"], d["b"], d["c"], stretched)
        expected += [(th, ph), (-th, -ph)]  # and the mirror assembly mode
    got = [(p.classification.q["j1"], p.classification.q["j3"]) for p in r.singular_points]
    assert all(p.classification.types == ("end_effector",) for p in r.singular_points)
    assert len(got) == 4
    for th, ph in expected:
        assert min(abs(G.wrap(th - a)) + abs(G.wrap(ph - b)) for a, b in got) < 1e-8


def test_slider_crank_dead_centres():
    mech = cc.load(MODELS / "slider_crank" / "slider_crank.toml")
    r = scan(mech)
    xs = sorted(round(p.classification.q["slider"], 9) for p in r.singular_points)
    e, rr, rod = G.SLIDER["e"], G.SLIDER["r"], G.SLIDER["l"]
    xe = [math.sqrt((rod + rr) ** 2 - e**2), math.sqrt((rod - rr) ** 2 - e**2)]
    assert xs == sorted(round(x, 9) for x in (*xe, *(-x for x in xe)))
    assert all(p.classification.types == ("end_effector",) for p in r.singular_points)


CONDITION_OF = {"actuator": ("inner_collinear",), "end_effector": ("left_leg", "right_leg"),
                "configuration_space": ("all_collinear",)}


def test_five_bar_no_false_singularities(five_bar_scan):
    """Every scan point and branch sample satisfies an analytic condition of its type."""
    _mech, r = five_bar_scan
    samples = [(p.classification.types, p.classification.q) for p in r.singular_points]
    samples += [((b.traced,), q) for b in r.singular_branches for q in b.configurations]
    assert len(samples) > 200
    for types, q in samples:
        cond = G.five_bar_conditions(q)
        for t in types:
            assert min(cond[c] for c in CONDITION_OF[t]) < 1e-8, (t, q, cond)


@pytest.mark.parametrize("locus,kind", [
    ("inner_stretched", "actuator"), ("elbows_coincident", "actuator"),
    ("left_stretched", "end_effector"), ("left_folded", "end_effector"),
    ("right_stretched", "end_effector"), ("right_folded", "end_effector"),
])
def test_five_bar_every_locus_found(five_bar_scan, locus, kind):
    """Each analytic locus, sampled at ≥ 20 points: the scan's singular curve of that type
    passes within 1e-6 of every sample (foot of the perpendicular on the traced curve)."""
    mech, r = five_bar_scan
    pts = G.five_bar_loci()[locus]
    assert len(pts) >= 20
    branches = [b for b in r.singular_branches if b.traced == kind]
    for v in pts[:: max(1, len(pts) // 24)]:
        q = mech.q_from_values(v, "analytic")
        b = min(branches, key=lambda b: mech.distances(q, b.q).min())
        assert mech.distances(q, b.q).min() < 2 * r.cover.step  # sampled near it
        foot = nearest_on_branch(mech, r, b, q)
        assert mech.distance(q, foot) < 1e-6


def test_five_bar_configuration_space_point(five_bar_scan):
    _mech, r = five_bar_scan
    cs = [p for p in r.singular_points if "configuration_space" in p.classification.types]
    assert len(cs) == 1  # the only all-collinear arrangement these lengths allow
    assert G.five_bar_conditions(cs[0].classification.q)["all_collinear"] < 1e-9


def test_five_bar_branch_subtypes(five_bar_scan):
    _mech, r = five_bar_scan
    subs = sorted(b.actuator_singularity for b in r.singular_branches if b.traced == "actuator")
    assert subs.count("degenerate") == 2  # the two self-motion circles
    assert "nondegenerate" in subs


def test_point_and_weld_cut_agree(five_bar_scan):
    """The weld formulation finds the same singular sets (compared through positions)."""
    _mech, r = five_bar_scan
    weld = cc.load(MODELS / "five_bar" / "five_bar_weld.toml")
    rw = scan(weld)
    def sig(res):
        return sorted((b.traced, b.actuator_singularity, b.closed) for b in res.singular_branches)
    assert sig(r) == sig(rw)
    assert sorted(p.classification.types for p in r.singular_points) == sorted(
        p.classification.types for p in rw.singular_points)


def test_same_seed_same_json(tmp_path):
    mech = cc.load(MODELS / "four_bar" / "crank_rocker.toml")
    a = write_results(scan(mech, seed=3), mech, tmp_path / "a")[-1].read_text()
    b = write_results(scan(mech, seed=3), mech, tmp_path / "b")[-1].read_text()
    assert a == b
    d = json.loads(a)
    assert d["mechanism"] == "four_bar_crank_rocker" and d["mobility"] == 1
    assert d["cover"]["method"] == "continuation" and d["cover"]["branches"] == 2
    for p in d["singular_points"]:
        assert {"q", "types", "actuator_singularity", "gosselin_angeles"} <= set(p)


def limited_four_bar(tmp_path):
    """The crank-rocker with its crank limited to [-1, 1] rad (a revolute joint)."""
    urdf = (MODELS / "four_bar" / "crank_rocker.urdf").read_text().replace(
        '<joint name="j1" type="continuous">', '<joint name="j1" type="revolute">', 1)
    urdf = urdf.replace('<child link="crank"/>\n    <origin xyz="0 0 0" rpy="0 0 0"/>\n'
                        '    <axis xyz="0 0 1"/>',
                        '<child link="crank"/>\n    <origin xyz="0 0 0" rpy="0 0 0"/>\n'
                        '    <axis xyz="0 0 1"/>\n    <limit lower="-1.0" upper="1.0" '
                        'effort="1" velocity="1"/>')
    assert 'lower="-1.0"' in urdf
    (tmp_path / "crank_rocker.urdf").write_text(urdf)
    (tmp_path / "s.toml").write_text((MODELS / "four_bar" / "crank_rocker.toml").read_text())
    return cc.load(tmp_path / "s.toml")


def test_joint_limits_are_respected_or_ignored(tmp_path):
    mech = limited_four_bar(tmp_path)
    assert mech.joint("j1").limited
    r = scan(mech)
    j1 = mech.coordinates(r.cover.q)[:, 0]
    assert j1.min() >= -1.0 - 1e-9 and j1.max() <= 1.0 + 1e-9
    assert j1.min() < -0.9 and j1.max() > 0.9  # traced up to the limits
    # of the four limit positions (j1 = ±0.594, ±2.214) the two at ±0.594 are inside
    assert sorted(round(p.classification.q["j1"], 3) for p in r.singular_points) == \
        [-0.594, 0.594]
    free = scan(mech, limits=False)
    assert np.abs(mech.coordinates(free.cover.q)[:, 0]).max() > 3.0
    assert len(free.singular_points) == 4  # all four limit positions, as for the continuous j1


def test_mobility_three_is_sampled_and_says_so(tmp_path):
    """A closed planar 6R (mobility 3): the cover is sampled and labelled as such."""
    u = MODELS / "five_bar" / "five_bar.urdf"
    text = u.read_text()
    # insert an extra revolute joint in the right leg: j4 -> j4b -> tip
    text = text.replace('<joint name="right_tip_fixed" type="fixed">\n    <parent link="r2"/>',
                        '<joint name="j6" type="continuous">\n    <parent link="r2"/>\n'
                        '    <child link="r3"/>\n    <origin xyz="0.5 0 0" rpy="0 0 0"/>\n'
                        '    <axis xyz="0 0 1"/>\n  </joint>\n'
                        '  <joint name="right_tip_fixed" type="fixed">\n    <parent link="r3"/>')
    text = text.replace('<link name="right_tip"/>', '<link name="right_tip"/>\n  '
                        '<link name="r3"/>')
    text = text.replace('<origin xyz="1.0 0 0" rpy="0 0 0"/>\n  </joint>\n</robot>',
                        '<origin xyz="0.5 0 0" rpy="0 0 0"/>\n  </joint>\n</robot>')
    (tmp_path / "five_bar.urdf").write_text(text)
    spec = (MODELS / "five_bar" / "five_bar.toml").read_text()
    (tmp_path / "s.toml").write_text(spec.replace('joints = ["j1", "j5"]',
                                                  'joints = ["j1", "j5", "j6"]'))
    mech = cc.load(tmp_path / "s.toml")
    r = scan(mech, resolution=16)
    assert r.mobility == 3 and r.cover.method == "sampling"
    assert "sampled" in r.cover.to_json()["note"] and len(r.cover.q) > 50
    # every sample is on the loops and they spread over the C-space (j1 and j6 cover
    # most of a turn)
    assert max(float(np.abs(cc.kinematics(mech, q).residual).max()) for q in r.cover.q) < 1e-9
    C = mech.coordinates(r.cover.q)
    for name in ("j1", "j6"):
        col = C[:, mech.joint_names.index(name)]
        assert np.ptp(np.angle(np.exp(1j * col))) > 4.0, name


def test_aligned_null_spaces_equal_step_by_step_procrustes():
    """The stacked form (one SVD of all consecutive overlaps, a running product) against
    rotating each raw null-space basis onto the previous aligned one, step by step."""
    from closedchain import linalg
    from closedchain.scan.cover import aligned_null_spaces

    H = np.cumsum(np.random.default_rng(0).normal(size=(200, 4, 7)) * 0.05, axis=0)
    T = linalg.null_space(np.linalg.svd(H, full_matrices=True)[2], 4).copy()
    for i in range(1, len(T)):
        U, _, Vt = np.linalg.svd(T[i].T @ T[i - 1])
        T[i] = T[i] @ (U @ Vt)
    np.testing.assert_allclose(aligned_null_spaces(H, 4), T, atol=1e-12)
    # several curves one after the other: each starts afresh (its first basis as it is)
    starts = [0, 37, 38, 120, 199]
    for a, b in zip(starts, [*starts[1:], len(H)], strict=True):
        T[a] = linalg.null_space(np.linalg.svd(H[a:a + 1], full_matrices=True)[2], 4)[0]
        for i in range(a + 1, b):
            U, _, Vt = np.linalg.svd(T[i].T @ T[i - 1])
            T[i] = T[i] @ (U @ Vt)
    np.testing.assert_allclose(aligned_null_spaces(H, 4, starts), T, atol=1e-12)


@pytest.mark.parametrize("spec", ["five_bar/five_bar.toml", "five_bar/five_bar_weld.toml"])
def test_slice_tangent_frames_span_the_slice_and_the_sheet(spec):
    """A mobility-2 cover's frame at a sample, from any tracer tangent near the slice: its
    first vector t lies in null(H) with the slice joint fixed (the slice's tangent), of
    unit length and on the tangent's side; the second u completes null(H), orthonormal,
    with the slice joint increasing along it -- checked against H itself."""
    from closedchain.constraints import kinematics_batch
    from closedchain.continuation import LoopSystem
    from closedchain.scan.cover import tangent_frames

    mech = cc.load(MODELS / spec)
    generic = cc.generic_ranks(mech)
    r = scan(mech, generic, resolution=16)
    Q = np.asarray(r.cover.q)[::7]
    H = kinematics_batch(mech, Q, scaled=True).H
    held = np.array([mech.joint(r.cover.slice_joint).idx_v])
    rng = np.random.default_rng(3)
    raw = rng.normal(size=(len(Q), mech.nv))
    T = tangent_frames(mech, LoopSystem(mech), raw, held, H, generic.constraint)
    t, u = T[:, :, 0], T[:, :, 1]
    scale = np.linalg.norm(H, axis=(1, 2))[:, None]
    assert np.abs(np.einsum("nrv,nv->nr", H, t)).max() < 1e-9 * scale.max()
    assert np.abs(np.einsum("nrv,nv->nr", H, u)).max() < 1e-9 * scale.max()
    assert np.abs(t[:, held[0]]).max() < 1e-12  # in the slice
    assert u[:, held[0]].min() > 0  # across it, the slice joint increasing
    np.testing.assert_allclose(np.einsum("nv,nv->n", t, t), 1, atol=1e-12)
    np.testing.assert_allclose(np.einsum("nv,nv->n", u, u), 1, atol=1e-12)
    assert np.abs(np.einsum("nv,nv->n", t, u)).max() < 1e-12
    assert (np.einsum("nv,nv->n", t, raw) >= 0).all()  # oriented as the tracer went


@pytest.mark.parametrize("spec, holds, resolution", [
    ("five_bar/five_bar.toml", [], None),
    ("five_bar/five_bar_weld.toml", [], None),
    ("parallelogram_arm/parallelogram_arm.toml", [], None),
    ("three_rpr/three_rpr.toml", ["yaw=0.5"], None),
    ("three_rrr/three_rrr.toml", ["yaw=-0.5"], 24),
    ("spherical_6r/spherical_6r.toml", ["j1=0.2"], 24),
    ("planar_6r/planar_6r_ee_a2.toml", ["yaw=0"], 24),
], ids=["five-bar", "five-bar-weld", "arm", "3-RPR", "3-RRR", "spherical-6R",
        "planar-6R-folded"])
def test_every_assembly_at_a_held_value_lies_on_the_cover(spec, holds, resolution):
    """Completeness of a mobility-2 cover (of a mechanism, or of a slice), from outside it:
    4,000 random guesses, each with the slice joint set to one of its held values, closed
    on the loops with it and the holds kept; each inside the limits lies within 1.5 h of a
    cover sample at its held value (tests/held_assemblies.py; the Delta's own in
    tests/test_delta_slice.py). The equal-link planar 6R held at yaw = 0 has a second sheet
    that no random seed reached (7 of these assemblies lay 1.8-5.4 h away): the cover
    switches onto it where the two cross (test_a_folded_sheet_is_covered_where_it_crosses)."""
    mech = cc.load(MODELS / spec)
    r = scan(mech, hold=parse_holds(holds, mech), resolution=resolution)
    closed, far = far_assemblies(mech, r)
    assert closed > 1000
    assert not far, far


@pytest.mark.parametrize("yaw", [0.3, -1.2])
def test_a_folded_circle_at_one_held_value_is_in_the_cover(yaw):
    """The equal-link planar 6R (links of 1 m, j1 at the origin, j6 at (1, 0)) at any yaw:
    with j1 = 0, a1's tip lies on j6's pivot, so with a3 folded back onto a2 (j3 = π) and
    a5 onto a4 (j5 = π) the loop closes for every j6 -- plain plane geometry: a circle of
    the slice along which the slice joint j1 stays 0, a held value. No neighbouring held
    value carries a curve into it and few random seeds reach it (at yaw = 0.3, 1 of 12,000
    held assemblies, 4.8 h from the cover before). The singular-curve tracer reaches it
    as an actuator branch; the cover seeds it from those refined points
    (closedchain.scan.cover.cover_sheets_at): every point of the circle lies within h/2 of
    a cover sample at j1 = 0."""
    mech = cc.load(MODELS / "planar_6r" / "planar_6r_ee_a2.toml")
    r = scan(mech, hold=parse_holds([f"yaw={yaw}"], mech), resolution=24)
    assert r.cover.slice_joint == "j1"
    Q = np.asarray(r.cover.q)
    at = np.abs(mech.coordinates(Q)[:, mech.joint_names.index("j1")]) < 1e-9
    circle = np.array([mech.q_from_values({"j1": 0.0, "j2": yaw, "j3": math.pi, "j6": t,
                                           "j5": math.pi}, "test")
                       for t in np.linspace(-math.pi, math.pi, 48, endpoint=False)])
    d = np.array([mech.distances(q, Q[at]).min() for q in circle]) / r.cover.step
    assert d.max() < 0.5, d.max()


def test_a_folded_sheet_is_covered_where_it_crosses():
    """The equal-link planar 6R (links of 1 m, j1 at the origin, j6 at (1, 0)) held at
    yaw = 0, link a2 level: besides its generic sheet the slice holds a folded one, where
    ground-a1-a2-a3 is a parallelogram (a3 antiparallel to a1: j2 = -j1, j3 = j1 + π) and
    the two links at j5 lie folded onto each other (j5 = ±π), free to turn about j6. With
    j1, j2, j3 locked j6 still turns: actuator singular all over. The two sheets cross
    along a curve, where the loops' and holds' Jacobian loses rank; the cover switches
    sheets there (closedchain.scan.cover.cover_sheets_at). At every held value of j1 the
    cover holds the folded sheet's whole circle of j6, and actuator branches run along it;
    and the C-space singular points the first detection found -- the six poses with every
    link on the ground line -- are all still there after the switch.
    """
    mech = cc.load(MODELS / "planar_6r" / "planar_6r_ee_a2.toml")
    r = scan(mech, hold=parse_holds(["yaw=0"], mech), resolution=24)
    assert r.cover.slice_joint == "j1"
    X = mech.coordinates(np.asarray(r.cover.q))
    j1, j2, j3, j6, j5 = (X[:, mech.joint_names.index(n)] for n in ("j1", "j2", "j3", "j6",
                                                                      "j5"))

    def wrapped(a):
        return np.abs(np.angle(np.exp(1j * a)))

    folded = (wrapped(j2 + j1) < 1e-6) & (wrapped(j3 - j1 - math.pi) < 1e-6) \
        & (wrapped(j5 - math.pi) < 1e-6)
    for c in np.linspace(-math.pi, math.pi, 24, endpoint=False):
        at = folded & (wrapped(j1 - c) < 1e-9)
        turn = np.sort(np.mod(j6[at], 2 * math.pi))
        assert len(turn) > 10, c
        gaps = np.diff(np.concatenate([turn, turn[:1] + 2 * math.pi]))
        assert gaps.max() < 0.5, (c, gaps.max())  # the whole circle
    assert np.all(r.cover.sigma["actuator"][folded] < 1e-6)
    on = [b for b in r.singular_branches if "actuator" in b.types
          and np.all(wrapped(mech.coordinates(b.q)[:, mech.joint_names.index("j5")]
                             - math.pi) < 1e-6)]
    assert len(on) >= 24
    # and the generic sheet keeps what it had: every configuration with all six links on
    # the ground line (each joint at 0 or π, the loop closed, a2 level) is a C-space
    # singular point of the slice (plain plane geometry, not the model)
    names = ("j1", "j2", "j3", "j6", "j5")
    flat = []
    for a in itertools.product((0.0, math.pi), repeat=5):
        t1 = np.cumsum(a[:3])
        t2 = np.cumsum(a[3:])
        tip1 = np.array([np.cos(t1).sum(), np.sin(t1).sum()])
        tip2 = np.array([1.0 + np.cos(t2).sum(), np.sin(t2).sum()])
        if np.allclose(tip1, tip2, atol=1e-9) and wrapped(a[0] + a[1]) < 1e-9:
            flat.append(a)
    cs = [np.array([p.classification.q[n] for n in names]) for p in r.singular_points
          if "configuration_space" in p.classification.types]
    assert len(flat) == 6
    for a in flat:
        assert min(wrapped(c - np.array(a)).max() for c in cs) < 1e-6, a


def test_cover_configs_are_its_samples_after_every_curve():
    """CoverBuilder.configs(): every sample as one read-only array, in order -- the same as
    the list of rows after each curve added (it is kept between curves, rebuilt after an
    add), and what near_many measures against."""
    from closedchain.scan.cover import CoverBuilder

    mech = cc.load(MODELS / "five_bar" / "five_bar.toml")
    rng = np.random.default_rng(5)
    cov = CoverBuilder(mech)
    assert cov.configs().shape == (0, mech.nq)
    for n in (3, 1, 4):
        Q = np.array([mech.random_configuration(rng) for _ in range(n)])
        cov.add(Q, np.zeros((n, mech.nv, 2)), closed=False)
        C = cov.configs()
        assert np.array_equal(C, np.array(cov.q)) and cov.configs() is C
        with pytest.raises(ValueError):
            C[0, 0] = 0.0
        assert cov.near_many(Q + 1e-6, 1e-3).all()
        assert not cov.near_many(Q[:1] + 3.0, 1e-3).any()
