"""Aspects and connections (issue #11, points 4 and 5), against geometry alone: the
four-bar's circuits and rocker extremes from its closed form, the five-bar's Type II
curve as the sign of cross(P − B, D − P) (zero exactly where the inner links are
collinear, the elbows coincident included)."""

from __future__ import annotations

import itertools
import json
import math

import geometry as G
import numpy as np
import pytest
from conftest import MODELS

import closedchain as cc
from closedchain.aspects import aspect_graph, aspect_of, connect

FIVE_BAR = MODELS / "five_bar" / "five_bar.toml"
CRANK_ROCKER = MODELS / "four_bar" / "crank_rocker.toml"


# ---------------------------------------------------------------------- four-bar
def _circuits_and_rocker_extremes(n: int = 20000) -> list[int]:
    """Per assembly branch of the crank-rocker, how many extreme positions the rocker has.

    The closed form gives two rocker angles φ± for every crank angle θ; the Grashof crank
    turns fully, so both exist for every θ and never meet (two disjoint closed curves, the
    circuits). θ is a coordinate along each: with the crank actuated no actuator
    singularity. With the rocker actuated the actuator singularities are the rocker's
    extremes dφ/dθ = 0 along each circuit.
    """
    theta = np.linspace(-math.pi, math.pi, n, endpoint=False)
    phis = np.array([G.four_bar_phi(t, **G.CRANK_ROCKER) for t in theta])
    assert np.all(np.isfinite(phis))
    gap = np.abs(np.angle(np.exp(1j * (phis[:, 0] - phis[:, 1]))))
    assert gap.min() > 0.1  # the two circuits never meet
    out = []
    for b in range(2):
        dphi = np.angle(np.exp(1j * (np.roll(phis[:, b], -1) - phis[:, b])))
        out.append(int(np.sum(np.sign(dphi) != np.sign(np.roll(dphi, -1)))))
    return out


def test_crank_rocker_aspects_are_its_circuits_with_the_crank_actuated():
    extremes = _circuits_and_rocker_extremes()
    assert extremes == [2, 2]  # the geometry: each circuit rocks between two extremes
    mech = cc.load(CRANK_ROCKER)
    r = cc.scan(mech)
    assert r.aspects == 2  # two circuits, no actuator singular point on either
    assert r.to_json(mech)["aspects"] == 2


def test_crank_rocker_with_the_rocker_actuated_is_cut_at_the_rocker_extremes(tmp_path):
    extremes = _circuits_and_rocker_extremes()
    spec = CRANK_ROCKER.read_text().replace('urdf = "crank_rocker.urdf"',
                                            f'urdf = "{CRANK_ROCKER.with_suffix(".urdf")}"')
    spec = spec.replace('joints = ["j1"]', 'joints = ["j3"]')
    (tmp_path / "rocker.toml").write_text(spec)
    mech = cc.load(tmp_path / "rocker.toml")
    r = cc.scan(mech)
    assert r.aspects == sum(extremes) == 4  # each circle cut at k points: k arcs


# ---------------------------------------------------------------------- five-bar
def _side(mech: cc.Mechanism, q: np.ndarray) -> float:
    """cross(P − B, D − P): its sign is the five-bar's aspect invariant (zero exactly at
    the Type II set: inner links collinear, or B = D)."""
    B, P, D = G.five_bar_positions(mech.q_to_values(q))
    a, b = P - B, D - P
    return float(a[0] * b[1] - a[1] * b[0])


def _five_bar_q(mech: cc.Mechanism, t1: float, t5: float, k: int) -> np.ndarray:
    B = G.A + G.L1 * np.array([math.cos(t1), math.sin(t1)])
    D = G.E + G.L4 * np.array([math.cos(t5), math.sin(t5)])
    P = G.circle_intersections(B, G.L2, D, G.L3)[k]
    return mech.q_from_values(G.five_bar_point_q(B, P, D), "test")


@pytest.fixture(scope="module")
def five_bar():
    mech = cc.load(FIVE_BAR)
    r = cc.scan(mech)
    return mech, r, aspect_graph(mech, r)


def test_five_bar_aspects_are_the_sides_of_its_type_ii_set(five_bar):
    """Every cover sample's aspect is fixed by the geometric side, and the two sides are
    the two aspects (each side is connected on the cover)."""
    mech, r, g = five_bar
    assert r.aspects == g.count == 2
    side = np.sign([_side(mech, q) for q in r.cover.q])
    for k in range(g.count):
        assert len(np.unique(side[g.labels == k])) == 1
    assert {float(side[g.labels == k][0]) for k in range(2)} == {-1.0, 1.0}


def test_five_bar_assembly_modes_on_opposite_sides_are_not_connectable(five_bar):
    mech, r, g = five_bar
    qa, qb = (_five_bar_q(mech, 1.9, 2.0, k) for k in (0, 1))
    assert _side(mech, qa) * _side(mech, qb) < 0  # the geometry: P mirrored across BD
    c = connect(mech, r, qa, qb, graph=g)
    assert not c.connected and c.from_aspect != c.to_aspect and not len(c.path)
    assert c.separated_by
    generic = r.generic
    for s in c.separated_by:
        assert "actuator" in s["types"]
        q = mech.q_from_values(s["q"], "test")
        assert "actuator" in cc.classify(mech, q, generic, closure_tol=1e-9).types
        assert abs(_side(mech, q)) < 1e-6  # on the geometric Type II set
    d = c.to_json(mech)
    assert isinstance(d, dict) and d["connected"] is False
    assert aspect_of(mech, r, g, qa) == c.from_aspect


def test_five_bar_pair_in_one_aspect_is_connected_by_a_regular_path(five_bar):
    mech, r, g = five_bar
    qa, qb = _five_bar_q(mech, 1.74, 1.32, 0), _five_bar_q(mech, 2.2, 1.6, 0)
    # one aspect, by construction: a geometric path (actuators interpolated, the same
    # circle intersection) on which the side never vanishes
    for t in np.linspace(0, 1, 200):
        q = _five_bar_q(mech, 1.74 + t * (2.2 - 1.74), 1.32 + t * (1.6 - 1.32), 0)
        assert _side(mech, q) * _side(mech, qa) > 1e-3
    c = connect(mech, r, qa, qb, graph=g)
    assert c.connected and c.from_aspect == c.to_aspect
    P = c.path
    assert mech.distance(P[0], qa) == 0 and mech.distance(P[-1], qb) == 0
    assert len(P) > 10
    steps = [mech.distance(a, b) for a, b in itertools.pairwise(P)]
    assert max(steps) < 0.5 * r.cover.step
    for q in P:  # every sample closes the loop and is regular, checked independently
        assert np.linalg.norm(cc.residual(mech, q)) < 1e-9
        assert _side(mech, q) * _side(mech, qa) > 0
    cls = cc.classify_batch(mech, P, r.generic, closure_tol=1e-9, degeneracy=False)
    assert all("actuator" not in x.types for x in cls)
    assert min(x.sigma_min.actuator for x in cls) > 1e-6
    out = c.to_json(mech)
    assert isinstance(out, list) and len(out) == len(P) and set(out[0]) == {"q",
                                                                            "sigma_actuator"}


def test_connect_refuses_a_singular_configuration(five_bar):
    mech, r, g = five_bar
    q = mech.q_from_values(G.five_bar_point_q(*G.five_bar_cases()["inner_collinear"][0]), "t")
    with pytest.raises(cc.ConfigurationError, match=r"^--from: is actuator-singular"):
        connect(mech, r, q, _five_bar_q(mech, 1.74, 1.32, 0), graph=g)


# ---------------------------------------------------------------------- the command line
def test_connect_cli_json_and_text(capsys):
    from closedchain.cli import main

    base = ["connect", str(FIVE_BAR), "--resolution", "32", "--assemble"]
    assert main([*base, "--from", '{"j1": 1.74, "j5": 1.32}', "--to",
                 '{"j1": 2.2, "j5": 1.6}', "--json"]) == 0
    path = json.loads(capsys.readouterr().out)
    assert isinstance(path, list) and {"j1", "j2", "j4", "j5"} <= set(path[0]["q"])
    assert path[0]["q"]["j1"] == pytest.approx(1.74) and path[-1]["q"]["j5"] == pytest.approx(1.6)
    mech = cc.load(FIVE_BAR)
    for rec in path:
        q = mech.q_from_values(rec["q"], "t")
        assert np.linalg.norm(cc.residual(mech, q)) < 1e-9 and rec["sigma_actuator"] > 1e-6
    qa, qb = (mech.q_to_values(_five_bar_q(mech, 1.9, 2.0, k)) for k in (0, 1))
    assert main(["connect", str(FIVE_BAR), "--resolution", "32", "--from", json.dumps(qa),
                 "--to", json.dumps(qb)]) == 0
    out = capsys.readouterr().out
    assert "not connected" in out and "separated by branch" in out and "actuator" in out
    assert main(["connect", str(FIVE_BAR), "--resolution", "32", "--from", json.dumps(qa),
                 "--to", json.dumps(qb), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["connected"] is False and d["aspects"] == 2 and d["separated_by"]


@pytest.mark.parametrize("argv, message", [
    (["--from", '{"jx": 1}', "--to", "{}"], "--from: unknown joint 'jx'"),
    (["--from", '{"j1": 1.7, "j2": 0, "j5": 1.3, "j4": 0}', "--to", "{}"],
     "--from: does not close the loops"),
    (["--from", "[1, 2]", "--to", "{}"], "--from: must be a JSON object"),
    (["--from", "@/nonexistent.json", "--to", "{}"], "cannot read file"),
    (["--from", '{"j1": 1.74, "j5": 1.32}', "--to", '{"j1": 1.9, "j2": 0, "j5": 2.0, '
      '"j4": 0, "j3": 1}', "--assemble"], "--to: unknown joint 'j3'"),
])
def test_connect_cli_bad_input_exits_2_with_one_message(capsys, argv, message):
    from closedchain.cli import main

    assert main(["connect", str(FIVE_BAR), *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err


def test_connect_cli_mobility_3_needs_holds(capsys):
    from closedchain.cli import main

    assert main(["connect", str(MODELS / "three_rpr" / "three_rpr.toml"), "--from", "{}",
                 "--to", "{}"]) == 2
    assert "mobility 3" in capsys.readouterr().err


def test_modes_give_each_mode_its_aspect(capsys):
    """The five-bar's two assembly modes at (1.9, 2.0) lie in the two aspects (opposite
    sides of the Type II set); a mobility-3 robot's modes have none (null, said so)."""
    from closedchain.cli import main

    assert main(["modes", str(FIVE_BAR), "--hold", "j1=1.9", "--hold", "j5=2.0",
                 "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["aspect_count"] == 2 and sorted(m["aspect"] for m in d["modes"]) == [0, 1]
    mech = cc.load(FIVE_BAR)
    sides = {m["aspect"]: np.sign(_side(mech, mech.q_from_values(m["q"], "t")))
             for m in d["modes"]}
    assert sides[0] != sides[1]
    assert main(["modes", str(MODELS / "three_rpr" / "three_rpr.toml"), "--hold", "p1=2.0",
                 "--hold", "p2=1.9", "--hold", "p3=1.7", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["aspect_count"] is None and "mobility 3" in d["aspects_note"]
    assert all("aspect" not in m for m in d["modes"])


@pytest.mark.parametrize("spec, expected", [
    # two circles (parallelogram, anti-parallelogram) crossing at the two bifurcation
    # points (all links collinear): each circle cut twice, the crank turning fully on both
    ("parallelogram", 4),
    # the crank-locked branch is actuator-singular throughout (removed); the parallelogram
    # branch is cut at its two bifurcations (0,0,0), (π,π,π), the rocker-locked branch
    # (on which the crank turns) at (π,π,π) and (0,π,π): 2 + 2 arcs
    ("rhombus", 4),
    # the crank-locked branch removed; the ordinary branch cut where the crank rocks back
    # (±2·asin 0.6) and at its two crossings with the locked branch: 4 arcs
    ("kite", 4),
])
def test_four_bar_change_points_aspects_from_their_branches(spec, expected):
    mech = cc.load(MODELS / "four_bar" / f"{spec}.toml")
    assert cc.scan(mech).aspects == expected


@pytest.mark.parametrize("pair_block", [None, 37])
def test_numpy_pairs_and_components_match_scipy(pair_block, monkeypatch):
    """The numpy sweep-and-prune pairs and hook-and-compress components (no scipy import on
    the scan's path) against scipy's k-d tree and connected_components on random data (in
    12 dimensions: pruned on more principal coordinates than the grid's three)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    from closedchain import aspects

    if pair_block is not None:  # the candidates' distances in blocks of a few rows
        monkeypatch.setattr(aspects, "PAIR_BLOCK", pair_block)
    rng = np.random.default_rng(3)
    for n, dim, r in ((300, 2, 0.05), (800, 6, 0.4), (50, 3, 2.0), (600, 12, 0.9)):
        E = rng.random((n, dim))
        E[: n // 4, 0] = 0.5  # many equal sweep coordinates (as a slice's held joint)
        got = {tuple(p) for p in aspects.close_pairs(E, r, chunk=997).tolist()}
        want = {tuple(sorted(p)) for p in cKDTree(E).query_pairs(r)}
        assert got == want
        edges = np.array(sorted(want), dtype=int).reshape(-1, 2)
        lab = aspects._union_find(n, edges)
        g = coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
        k, ref = connected_components(g, directed=False)
        assert lab.max() + 1 == k
        # the same partition, numbered by first appearance
        assert all(len(set(ref[lab == c])) == 1 for c in range(k))
        firsts = [int(np.nonzero(lab == c)[0][0]) for c in range(k)]
        assert firsts == sorted(firsts)


@pytest.mark.parametrize("pairs", [None, 300 * 7])
def test_nearest_chord_is_the_brute_force_nearest(pairs, monkeypatch):
    """The matrix-product nearest rows (points far from the origin, close to each other, and
    more rows than one block; blocks of 1024 rows, or of 7 where the pairs a block may hold
    say so) against every difference formed: the same nearest distance, and the distance
    returned is the chosen pair's own."""
    from closedchain import aspects

    if pairs is not None:
        monkeypatch.setattr(aspects, "PAIR_BLOCK", pairs)
    rng = np.random.default_rng(8)
    EA = 30.0 + rng.random((2500, 6))
    EB = 30.0 + rng.random((300, 6))
    k, d2 = aspects._nearest_chord(EA, EB)
    D = ((EA[:, None, :] - EB[None, :, :]) ** 2).sum(axis=2)
    np.testing.assert_allclose(D[np.arange(len(EA)), k], D.min(axis=1), rtol=1e-9)
    np.testing.assert_allclose(d2, D[np.arange(len(EA)), k], rtol=1e-12)
    assert (k == D.argmin(axis=1)).mean() > 0.999


def test_aspects_of_the_parallelogram_arm_lie_each_on_one_sheet():
    """The parallelogram arm's C-space is two sheets -- the parallelogram (j3 = j1) and the
    anti-parallelogram, each times the arm's circle -- crossing along the curves where all
    four links are collinear. Samples of the two sheets come within a step of each other
    near the crossing; an aspect must not join them there (it did, through nearness: half
    of each large aspect on each sheet). The aspects are 4, for any seed: each on one
    sheet, each sheet holding two (its circle cut at the two crossings, times the arm's
    circle; near the crossing the anti-parallelogram sheet is steep in the slice joint and
    its slices lie 4 steps apart: a bridge joins them)."""
    mech = cc.load(MODELS / "parallelogram_arm" / "parallelogram_arm.toml")
    for seed in (0, 3):
        r = cc.scan(mech, seed=seed)
        g = aspect_graph(mech, r)
        X = mech.coordinates(np.asarray(r.cover.q))
        j1, j3 = X[:, mech.joint_names.index("j1")], X[:, mech.joint_names.index("j3")]
        sheet = np.abs(np.angle(np.exp(1j * (j3 - j1)))) < 1e-6  # the parallelogram's
        on = [bool(sheet[g.labels == k].all()) for k in range(g.count)
              if sheet[g.labels == k].all() or not sheet[g.labels == k].any()]
        assert g.count == r.aspects == 4 and len(on) == 4, seed  # each on one sheet
        assert sorted(on) == [False, False, True, True], seed


def test_thin_regions_do_not_make_the_aspect_count_depend_on_the_seed():
    """A 3-RRR at constant orientation: where a slice of the cover crosses a fold of the
    Type II curve twice, close together, the samples between the crossings connect to
    their region only through samples a few steps away (checked regular paths: bridges).
    Without them each such sliver was an aspect of its own, 14 to 17 of them with the
    seed; now the count is the same for every seed."""
    mech = cc.load(MODELS / "three_rrr" / "three_rrr.toml")
    counts = {cc.scan(mech, seed=s, hold={"yaw": 0.3}).aspects for s in (0, 1, 2)}
    assert len(counts) == 1 and counts.pop() <= 6


def test_curve_edges_join_consecutive_samples_and_close_rings():
    """aspects._curve_edges: each curve's consecutive samples in sample order, interleaved
    curve ids, and the closing edge of a closed curve of three or more samples only."""
    curve = np.array([0, 1, 0, 2, 0, 1, 3, 3, 3, 4, 4])
    from closedchain import aspects

    closed = {0: True, 1: True, 3: True, 4: False}
    got = {tuple(e) for e in aspects._curve_edges(curve, closed).tolist()}
    assert got == {(0, 2), (2, 4), (4, 0), (1, 5), (6, 7), (7, 8), (8, 6), (9, 10)}


def test_links_in_batches_equal_one_batch(five_bar, monkeypatch):
    """The bridges' paths are projected in batches of about PATH_BLOCK points (the Delta's
    slice asked for 350,000 at once): with batches of a few pairs, every pair is joined or
    not exactly as in one batch, and each batch stays within its bound."""
    from closedchain import aspects

    mech, result, _ = five_bar
    Q = np.asarray(result.cover.q)
    rng = np.random.default_rng(4)
    a = rng.integers(0, len(Q), size=60)
    b = np.array([int(np.argsort(mech.distances(Q[i], Q))[rng.integers(1, 40)]) for i in a])
    b[30:] = rng.integers(0, len(Q), size=30)  # far: many cross the singular set
    det, _ = aspects.actuator_values(mech, result.generic, result.row_space, Q)
    proj = aspects._Projector(mech, result, 1e-6)
    step = aspects.PATH_STEP * result.cover.step
    whole = proj.links(Q[a], Q[b], np.sign(det[a]), step)
    assert 5 <= whole.sum() <= len(a) - 5
    sizes: list[int] = []
    paths = proj._paths

    def spy(QA, *args, **kwargs):
        out = paths(QA, *args, **kwargs)
        sizes.append(len(out[0]))
        return out

    monkeypatch.setattr(proj, "_paths", spy)
    monkeypatch.setattr(aspects, "PATH_BLOCK", 40)
    assert np.array_equal(proj.links(Q[a], Q[b], np.sign(det[a]), step), whole)
    assert len(sizes) > 5 and max(sizes) <= 40 + max(aspects._path_points(
        mech.row_distances(Q[a], Q[b]), step))
