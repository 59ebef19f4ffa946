"""The Park–Kim classification against analytic truth built from geometry."""

from __future__ import annotations

import json
import math

import geometry as G
import numpy as np
import pytest
from conftest import MODELS

import closedchain as cc

FIVE_BAR = MODELS / "five_bar" / "five_bar.toml"
FIVE_BAR_WELD = MODELS / "five_bar" / "five_bar_weld.toml"
FORMULATIONS = [(FIVE_BAR, G.five_bar_point_q), (FIVE_BAR_WELD, G.five_bar_weld_q)]


@pytest.fixture(scope="module")
def five_bars():
    out = {}
    for spec, fn in FORMULATIONS:
        mech = cc.load(spec)
        out[spec.stem] = (mech, cc.generic_ranks(mech), fn)
    return out


def test_generic_ranks_are_measured_not_counted(five_bars):
    mech, g, _ = five_bars["five_bar"]
    assert (mech.nr, g.constraint, g.mobility) == (3, 2, 2)  # z row identically zero
    mech, g, _ = five_bars["five_bar_weld"]
    assert (mech.nr, g.constraint, g.mobility) == (6, 3, 2)  # only x, y, rz rows count
    assert g.actuator == 2 and g.end_effector == 2


@pytest.mark.parametrize("case", list(G.five_bar_cases()))
@pytest.mark.parametrize("form", ["five_bar", "five_bar_weld"])
def test_five_bar_analytic_cases(five_bars, form, case):
    mech, g, to_q = five_bars[form]
    pos, types, kind, ga = G.five_bar_cases()[case]
    c = cc.classify(mech, mech.q_from_values(to_q(*pos), "test"), g)
    assert c.types == types
    assert c.actuator_singularity == kind
    assert c.gosselin_angeles == ga
    assert c.singular == bool(types)
    if "end_effector" in types and "configuration_space" not in types:
        assert len(c.lost_output_directions) == 1
        assert c.manipulability.volume == 0.0 or "actuator" in types


@pytest.mark.parametrize("bend", [1e-9, -1e-9])
def test_manipulability_volume_is_zero_where_the_tolerance_finds_an_end_effector_singularity(
        five_bars, bend):
    """The left leg 1e-9 rad short of stretched: singular by the tolerance, not exactly, so
    the proper values' product is small but not zero, and the volume must still be 0."""
    mech, g, to_q = five_bars["five_bar"]
    a = 1.2
    B = G.L1 * np.array([math.cos(a), math.sin(a)])
    P = B + G.L2 * np.array([math.cos(a + bend), math.sin(a + bend)])
    D = G.circle_intersections(G.E, G.L4, P, G.L3)[1]
    c = cc.classify(mech, mech.q_from_values(to_q(B, P, D), "test"), g)
    assert c.types == ("end_effector",)
    assert c.sigma_min.end_effector is not None and 0 < c.sigma_min.end_effector < 1e-6
    assert c.manipulability.volume == 0.0


def test_five_bar_self_motion_rotates_the_inner_links(five_bars):
    """With the elbows coincident the inner links spin about the common elbow: in the
    point-cut form the relative joints j2 and j4 move at equal rates, j1 and j5 stay."""
    mech, g, to_q = five_bars["five_bar"]
    pos, *_ = G.five_bar_cases()["elbows_coincident"]
    c = cc.classify(mech, mech.q_from_values(to_q(*pos), "t"), g)
    sm = c.self_motion
    assert abs(sm["j1"]) < 1e-9 and abs(sm["j5"]) < 1e-9
    assert abs(abs(sm["j2"]) - 1 / math.sqrt(2)) < 1e-9
    assert abs(abs(sm["j4"]) - 1 / math.sqrt(2)) < 1e-9
    assert c.degeneracy["traced"] >= 0.05 - 1e-9


def test_lost_direction_is_along_the_stretched_leg(five_bars):
    mech, g, to_q = five_bars["five_bar"]
    (B, P, D), *_ = G.five_bar_cases()["left_leg_stretched"]
    c = cc.classify(mech, mech.q_from_values(to_q(B, P, D), "t"), g)
    (d,) = c.lost_output_directions
    u = P / np.linalg.norm(P)  # the leg's direction from A: P cannot move along it
    assert abs(abs(d["x"] * u[0] + d["y"] * u[1]) - 1) < 1e-9


def test_random_regular_five_bar_configurations(five_bars):
    """Random assembled poses away from every analytic singular set are regular."""
    mech, g, to_q = five_bars["five_bar"]
    rng = np.random.default_rng(7)
    checked = 0
    while checked < 20:
        a, b = rng.uniform(-math.pi, math.pi, 2)
        B = G.L1 * np.array([math.cos(a), math.sin(a)])
        D = G.E + G.L4 * np.array([math.cos(b), math.sin(b)])
        try:
            P = G.circle_intersections(B, G.L2, D, G.L3)[rng.integers(2)]
        except ValueError:
            continue
        # distance from the analytic conditions: legs / inner links collinear
        def sin_angle(u, v):
            return abs(u[0] * v[1] - u[1] * v[0]) / (np.linalg.norm(u) * np.linalg.norm(v))
        if min(sin_angle(B - G.A, P - B), sin_angle(D - G.E, P - D),
               sin_angle(P - B, D - P)) < 0.05:
            continue
        c = cc.classify(mech, mech.q_from_values(to_q(B, P, D), "t"), g)
        assert c.types == ()
        assert c.manipulability.volume > 0 and c.manipulability.condition_number >= 1
        checked += 1


def test_manipulability_matches_independent_actuator_coordinates(five_bars):
    """Coordinate invariance (paper eqs. 3-4): with u = (θ1, θ5) as coordinates, G = I and
    the proper values are those of J_u J_uᵀ, J_u = ∂P/∂u computed here from the closed-form
    forward kinematics (circle intersection) by finite differences."""
    mech, g, to_q = five_bars["five_bar"]
    L = mech.length_scale

    def P_of(t1, t5, up=True):
        B = G.L1 * np.array([math.cos(t1), math.sin(t1)])
        D = G.E + G.L4 * np.array([math.cos(t5), math.sin(t5)])
        p1, p2 = G.circle_intersections(B, G.L2, D, G.L3)
        return (p1 if up else p2), B, D

    for t1, t5 in ((1.7392, 1.3191), (1.5, 1.8), (2.0, 2.4)):
        P, B, D = P_of(t1, t5)
        eps = 1e-6
        Ju = np.column_stack([(P_of(t1 + eps, t5)[0] - P_of(t1 - eps, t5)[0]) / (2 * eps),
                              (P_of(t1, t5 + eps)[0] - P_of(t1, t5 - eps)[0]) / (2 * eps)]) / L
        lam = np.sort(np.linalg.eigvalsh(Ju @ Ju.T))[::-1]
        c = cc.classify(mech, mech.q_from_values(to_q(B, P, D), "t"), g)
        assert c.manipulability.volume == pytest.approx(math.sqrt(lam.prod()), rel=1e-6)
        assert c.manipulability.condition_number == pytest.approx(lam[0] / lam[1], rel=1e-6)


def test_four_bar_assembly_matches_closed_form():
    """Lecture Exercise 2.25: φ = atan2(β, α) ± acos(γ/√(α²+β²)), both branches."""
    for spec, d in ((MODELS / "four_bar" / "crank_rocker.toml", G.CRANK_ROCKER),
                    (MODELS / "four_bar" / "parallelogram.toml", G.PARALLELOGRAM)):
        mech = cc.load(spec)
        for theta in np.linspace(-3.0, 3.0, 12):  # avoids θ = 0, a bifurcation point
            for phi in G.four_bar_phi(theta, d["g"], d["a"], d["b"], d["c"]):
                guess = G.four_bar_q(theta, phi + 0.05, d["g"], d["a"])
                res = cc.assemble_request(mech, {"j1": float(theta)}, "t",
                                          guess={k: v for k, v in guess.items() if k != "j1"})
                got = mech.q_to_values(res.q)
                assert got["j1"] == pytest.approx(theta, abs=1e-12)
                assert G.wrap(got["j3"] - phi) == pytest.approx(0.0, abs=1e-8)


@pytest.mark.parametrize("stretched", [True, False])
def test_crank_rocker_limit_positions_are_end_effector_singular(stretched):
    mech = cc.load(MODELS / "four_bar" / "crank_rocker.toml")
    g = cc.generic_ranks(mech)
    d = G.CRANK_ROCKER
    th, ph = G.four_bar_crank_coupler_aligned(d["g"], d["a"], d["b"], d["c"], stretched)
    c = cc.classify(mech, mech.q_from_values(G.four_bar_q(th, ph, d["g"], d["a"]), "t"), g)
    assert c.types == ("end_effector",) and c.gosselin_angeles == "I"
    # and nearby (crank moved by 0.05 rad) it is regular
    res = cc.assemble_request(mech, {"j1": th + 0.05}, "t",
                              guess={"j3": ph, "j2": mech.q_to_values(
                                  mech.q_from_values(G.four_bar_q(th, ph, d["g"], d["a"]),
                                                     "t"))["j2"]})
    assert cc.classify(mech, res.q, g).types == ()


@pytest.mark.parametrize("theta", [0.0, math.pi])
def test_parallelogram_bifurcation_points(theta):
    mech = cc.load(MODELS / "four_bar" / "parallelogram.toml")
    g = cc.generic_ranks(mech)
    d = G.PARALLELOGRAM
    c = cc.classify(mech, mech.q_from_values(G.four_bar_q(theta, theta, d["g"], d["a"]), "t"), g)
    assert c.types == ("configuration_space", "actuator")
    assert c.actuator_singularity is None and c.gosselin_angeles is None
    assert c.ranks.constraint == 1 and c.ranks.tangent_dimension == 2
    assert any("null(H)" in n for n in c.notes)


def test_slider_crank_dead_centres():
    mech = cc.load(MODELS / "slider_crank" / "slider_crank.toml")
    g = cc.generic_ranks(mech)
    for v in G.slider_dead_centres():
        c = cc.classify(mech, mech.q_from_values(v, "t"), g)
        assert c.types == ("end_effector",) and c.gosselin_angeles == "I"


def test_redundant_actuation_removes_the_actuator_singularity(tmp_path):
    """Actuating a third joint of the five-bar (redundant): the inner-links-collinear pose
    is no longer an actuator singularity; actuating only one is under-actuated."""
    text = FIVE_BAR.read_text()
    (tmp_path / "five_bar.urdf").write_text((MODELS / "five_bar" / "five_bar.urdf").read_text())
    pos, *_ = G.five_bar_cases()["inner_collinear"]
    for joints, expect_types, actuation in ((["j1", "j5", "j2"], (), "redundant"),
                                            (["j1"], None, "under-actuated")):
        spec = tmp_path / "s.toml"
        spec.write_text(text.replace('joints = ["j1", "j5"]', f"joints = {json.dumps(joints)}"))
        mech = cc.load(spec)
        g = cc.generic_ranks(mech)
        assert g.actuation(mech.n_actuated) == actuation
        c = cc.classify(mech, mech.q_from_values(G.five_bar_point_q(*pos), "t"), g)
        if expect_types is not None:
            assert c.types == expect_types and c.manipulability.volume > 0
        else:  # one actuator: it moves on its own as fast as the tangent space lets it
            assert "actuator" not in c.types and c.ranks.actuator == 1
            q = G.five_bar_point_q(*pos)
            assert c.sigma_min.actuator == pytest.approx(j1_speed(q, mech.joint_names),
                                                         rel=1e-6)


def j1_speed(q: dict[str, float], order: list[str]) -> float:
    """|dθ1| along the unit tangent of the five-bar's C-space at q, from the closed-form loop
    (left tip minus right tip, tests/geometry.py) by central differences: the norm of the
    j1 row of an orthonormal null-space basis."""
    def r(x: np.ndarray) -> np.ndarray:
        v = dict(zip(order, x, strict=True))
        _, P, D = G.five_bar_positions(v)
        right = D + G.L3 * np.array([math.cos(v["j5"] + v["j4"]), math.sin(v["j5"] + v["j4"])])
        return P - right

    x0 = np.array([q[n] for n in order])
    eps = 1e-6
    H = np.column_stack([(r(x0 + eps * e) - r(x0 - eps * e)) / (2 * eps) for e in np.eye(4)])
    T = np.linalg.svd(H)[2][2:].T
    return float(np.linalg.norm(T[order.index("j1")]))


def test_tangent_space_is_the_null_space_of_H(five_bars):
    mech, g, _ = five_bars["five_bar_weld"]
    res = cc.assemble_nominal(mech)
    T = cc.tangent_space(mech, res.q, g)
    assert T.shape == (5, 2)
    np.testing.assert_allclose(cc.constraint_jacobian(mech, res.q) @ T, 0, atol=1e-12)
    # a motion along T keeps the loops closed to second order
    v = T @ np.array([0.3, -0.4])
    for h in (1e-3, 1e-4):
        r = np.linalg.norm(cc.residual(mech, mech.integrate(res.q, h * v)))
        assert r < 10 * h**2


def test_batch_equals_single(five_bars):
    mech, g, to_q = five_bars["five_bar"]
    Q = np.array([mech.q_from_values(to_q(*pos), "t") for pos, *_ in
                  G.five_bar_cases().values()])
    batch = cc.classify_batch(mech, Q, g)
    for q, b in zip(Q, batch, strict=True):
        assert cc.classify(mech, q, g) == b


def test_pose_files_are_current():
    """The shipped poses are the geometry's (to round-off: libm's last digit varies)."""
    import json

    for name, text in G.pose_files().items():
        shipped = json.loads((MODELS / "five_bar" / "poses" / f"{name}.json").read_text())
        built = json.loads(text)
        assert shipped.keys() == built.keys(), "run: python tests/geometry.py"
        for k, v in built.items():
            assert shipped[k] == pytest.approx(v, rel=1e-12, abs=1e-12), (
                f"{name}.{k}: run: python tests/geometry.py")


def test_random_regular_four_bar_and_slider_crank():
    """Random assembled poses whose links are far from collinear are regular."""
    rng = np.random.default_rng(11)
    for spec in (MODELS / "four_bar" / "crank_rocker.toml",
                 MODELS / "slider_crank" / "slider_crank.toml"):
        mech = cc.load(spec)
        g = cc.generic_ranks(mech)
        checked = 0
        while checked < 15:
            res = cc.assemble(mech, mech.random_configuration(rng))
            if not res.is_closed():
                continue
            v = mech.q_to_values(res.q)
            # j2 is the crank–coupler (crank–rod) angle: collinear when sin j2 = 0
            if abs(math.sin(v["j2"])) < 0.1:
                continue
            c = cc.classify(mech, res.q, g)
            assert c.types == (), (spec.stem, v, c.types)
            checked += 1


def _finite_or_none(x):
    return float(x) if math.isfinite(x) else None


@pytest.mark.parametrize("tol", [cc.DEFAULT_TOL, 0.3])  # 0.3: every type, C-space too
@pytest.mark.parametrize("form", ["five_bar", "five_bar_weld", "panda_welded"])
def test_classify_arrays_are_the_records_fields(five_bars, form, tol):
    """``classify_arrays``'s columns are the records' fields, row by row; the records built
    in bulk equal records built by their constructors."""
    from closedchain.classify import GOSSELIN_ANGELES, TYPES, Manipulability, Ranks, SigmaMin

    if form == "panda_welded":  # no end effector
        mech = cc.load(MODELS / "panda_welded" / "panda_welded.toml")
        g = cc.generic_ranks(mech)
        q0 = cc.assemble_nominal(mech).q
        Q = np.array([cc.assemble(mech, mech.integrate(q0, v)).q for v in
                      np.random.default_rng(3).normal(scale=0.05, size=(6, mech.nv))])
    else:
        mech, g, to_q = five_bars[form]
        Q = np.array([mech.q_from_values(to_q(*pos), "t") for pos, *_ in
                      G.five_bar_cases().values()])
    recs = cc.classify_batch(mech, Q, g, tol=tol, degeneracy=False, closure_tol=None)
    a = cc.classify_arrays(mech, Q, g, tol=tol, closure_tol=None)
    assert isinstance(a, cc.ClassificationArrays) and len(a) == len(Q) == len(recs)
    assert a.mechanism == mech.name and a.generic == g
    for i, c in enumerate(recs):
        flags = (a.configuration_space[i], a.actuator[i], a.end_effector[i])
        assert c.types == tuple(t for t, on in zip(TYPES, flags, strict=True) if on)
        assert c.singular == bool(a.singular[i])
        assert c.residual == a.residual[i]
        assert c.ranks == Ranks(
            int(a.rank_constraint[i]), g.constraint, int(a.tangent_dimension[i]),
            int(a.rank_actuator[i]), int(a.rank_actuator_full[i]),
            None if a.rank_end_effector[i] < 0 else int(a.rank_end_effector[i]),
            g.end_effector)
        assert c.sigma_min == SigmaMin(*(_finite_or_none(x[i]) for x in (
            a.sigma_constraint, a.sigma_actuator, a.sigma_end_effector)))
        assert c.manipulability == Manipulability(_finite_or_none(a.condition_number[i]),
                                                  _finite_or_none(a.volume[i]))
        assert c.gosselin_angeles == GOSSELIN_ANGELES[a.gosselin_angeles[i]]
        # the bulk-built record is the constructor's, field for field (a field added to
        # Classification and not filled by classify._records fails here)
        rebuilt = cc.Classification.from_json(c.to_json(), mech.n_actuated)
        assert rebuilt == c and repr(rebuilt) == repr(c)
    if tol > 0.1 and form != "panda_welded":
        assert a.configuration_space.any() and (a.singular & ~a.configuration_space).any()
    assert (a.rank_end_effector < 0).all() == (form == "panda_welded")
    with pytest.raises(ValueError, match="read-only"):
        a.volume[0] = 1.0


def test_regular_records_are_the_constructors_records(five_bars):
    """classify_batch fills a regular configuration's records straight into their
    ``__dict__``: they equal the records the dataclasses' constructors build from the same
    values, with the fields' attribute order, and stay frozen."""
    import dataclasses

    from closedchain.classify import Classification, Manipulability, SigmaMin

    mech, g, _ = five_bars["five_bar"]
    rng = np.random.default_rng(8)
    Q = [cc.assemble(mech, mech.random_configuration(rng)).q for _ in range(12)]
    recs = [r for r in cc.classify_batch(mech, np.array(Q), g) if not r.singular]
    assert recs
    for r in recs:
        built = Classification(**{
            **{f.name: getattr(r, f.name) for f in dataclasses.fields(Classification)},
            "sigma_min": SigmaMin(**dataclasses.asdict(r.sigma_min)),
            "manipulability": Manipulability(**dataclasses.asdict(r.manipulability))})
        assert r == built and dataclasses.asdict(r) == dataclasses.asdict(built)
        for obj, cls in ((r, Classification), (r.sigma_min, SigmaMin),
                         (r.manipulability, Manipulability)):
            assert list(vars(obj)) == [f.name for f in dataclasses.fields(cls)]
        with pytest.raises(dataclasses.FrozenInstanceError):
            r.residual = 1.0  # type: ignore[misc]
