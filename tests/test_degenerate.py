"""Degenerate geometry: every branch, every bifurcation, and singular sets filling a whole
branch -- checked against closed forms of the linkages' geometry, not against the code.

Four-bar coordinates (models/four_bar/README.md): j1 = θ the crank's angle at the ground
pivot A = (0, 0), j2 the coupler's angle relative to the crank, j3 = ψ the rocker's angle at
D = (ground, 0).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import MODELS, no_held_guesses

import closedchain as cc
from closedchain.scan import scan
from closedchain.sweep import sweep

FOUR_BAR = MODELS / "four_bar"


def w(x: np.ndarray | float) -> np.ndarray:
    """Angles wrapped to (-π, π]."""
    return np.angle(np.exp(1j * np.asarray(x, dtype=float)))


def coords(mech: cc.Mechanism, Q: np.ndarray, names=("j1", "j2", "j3")) -> tuple[np.ndarray, ...]:
    """Joint values by name (columns of ``mech.coordinates`` follow Pinocchio's order)."""
    C = mech.coordinates(Q)
    return tuple(C[:, mech.joint_names.index(n)] for n in names)


@pytest.fixture(scope="module")
def rhombus():
    mech = cc.load(FOUR_BAR / "rhombus.toml")
    return mech, scan(mech)


def rhombus_branches(j1, j2, j3, tol=1e-6) -> dict[str, np.ndarray]:
    """Which of the rhombus's three branches each sample is on (from the geometry: the
    parallelogram; the crank tip on the rocker pivot; the rocker tip on the crank pivot)."""
    return {"parallelogram": (abs(w(j3 - j1)) < tol) & (abs(w(j2 + j1)) < tol),
            "crank_locked": (abs(w(j1)) < tol) & (abs(w(j2 - j3)) < tol),
            "rocker_locked": (abs(w(j3 - math.pi)) < tol) & (abs(w(j2 - math.pi)) < tol)}


def test_rhombus_cover_holds_all_three_branches(rhombus):
    mech, r = rhombus
    on = rhombus_branches(*coords(mech, r.cover.q))
    assert np.all(on["parallelogram"] | on["crank_locked"] | on["rocker_locked"])
    for name, mask in on.items():
        # each branch is covered all the way round: its free angle takes every value
        j1, j2, _ = coords(mech, r.cover.q[mask])
        free = np.sort(w(j1 if name != "crank_locked" else j2))
        assert len(free) > 100 and np.diff(np.concatenate([free, free[:1] + 2 * math.pi]))\
            .max() < 0.1, name


def test_rhombus_bifurcation_points(rhombus):
    _, r = rhombus
    cs = [p for p in r.singular_points if "configuration_space" in p.classification.types]
    got = sorted(tuple(round(abs(float(w(p.classification.q[j]))), 6) for j in ("j1", "j2", "j3"))
                 for p in cs)
    pi = round(math.pi, 6)
    assert got == [(0.0, 0.0, 0.0), (0.0, pi, pi), (pi, pi, pi)]
    assert [p.branches for p in cs] == [2, 2, 2]
    assert len(r.singular_points) == 3  # nothing else is a point


def test_rhombus_singular_branches(rhombus):
    """The locked crank is one degenerate actuator branch, the locked rocker one
    end-effector branch, each a whole closed curve: no strings of points."""
    mech, r = rhombus
    assert len(r.singular_branches) == 2
    act, = [b for b in r.singular_branches if "actuator" in b.types]
    ee, = [b for b in r.singular_branches if "end_effector" in b.types]
    assert act.types == ("actuator",) and act.actuator_singularity == "degenerate"
    assert act.gosselin_angeles == "II" and ee.types == ("end_effector",)
    assert ee.gosselin_angeles == "I"
    assert act.closed and ee.closed
    assert rhombus_branches(*coords(mech, act.q))["crank_locked"].all()
    assert rhombus_branches(*coords(mech, ee.q))["rocker_locked"].all()
    # the classifier agrees at every sample
    g = r.generic
    for b, kind in ((act, "actuator"), (ee, "end_effector")):
        assert all(kind in c.types for c in cc.classify_batch(mech, b.q, g, degeneracy=False))


def _rhombus_scan_with(monkeypatch, *, random_seeds: bool, held: bool, switching: bool):
    from closedchain.scan import cover, run

    if not random_seeds:  # only the nominal pose
        monkeypatch.setattr(run, "cover_curves", lambda *a, n_seeds, **k: cover.cover_curves(
            *a, n_seeds=0, **k))
    if not held:
        monkeypatch.setattr(cover, "held_joint_guesses", no_held_guesses)
    if not switching:
        monkeypatch.setattr(run, "add_bifurcation_branches", lambda *a, **k: 0)
    mech = cc.load(FOUR_BAR / "rhombus.toml")
    r = scan(mech)
    on = rhombus_branches(*coords(mech, r.cover.q))
    return {name: int(mask.sum()) for name, mask in on.items()}, r


@pytest.mark.parametrize("cone", [True, False], ids=["tangent-cone", "sphere-seeds-only"])
def test_every_branch_is_reached_through_the_bifurcations(monkeypatch, cone):
    """From the nominal pose alone (no random or held seeds), following the bifurcations
    reaches the other two branches: (0, 0, 0) leads to the locked crank, (π, π, π) to the
    locked rocker -- by the tangent cone's rays, and by the sphere seeds alone where the
    cone gives nothing (as at a higher-order point)."""
    if not cone:
        from closedchain.scan import cover

        monkeypatch.setattr(cover, "tangent_cone", lambda *a, **k: [])
    n, r = _rhombus_scan_with(monkeypatch, random_seeds=False, held=False, switching=True)
    assert all(v > 100 for v in n.values()), n
    # and the singular sets on the branches reached last are found: the third bifurcation
    # (0, π, π) lies on the two new branches only
    assert r.counts() == {"configuration_space": {"points": 3, "branches": 0},
                          "actuator": {"points": 3, "branches": 1},
                          "end_effector": {"points": 0, "branches": 1}}


def test_held_joint_seeds_alone_find_the_locked_branches(monkeypatch):
    """Without random seeds or branch switching, seeds with the crank and the output held on
    a grid (0 and π among its values) land on the branches where they are locked."""
    n, _ = _rhombus_scan_with(monkeypatch, random_seeds=False, held=True, switching=False)
    assert all(v > 100 for v in n.values()), n
    n, _ = _rhombus_scan_with(monkeypatch, random_seeds=False, held=False, switching=False)
    assert n["crank_locked"] == 0 and n["rocker_locked"] == 0  # the nominal branch only


def test_kite_branches_and_limits():
    mech = cc.load(FOUR_BAR / "kite.toml")
    r = scan(mech)
    j1, j2, j3 = coords(mech, r.cover.q)
    locked = (abs(w(j1)) < 1e-6) & (abs(w(j2 - j3)) < 1e-6)
    limit = 2 * math.asin(0.6 / 1.0)  # |B − D| = coupler + rocker
    assert locked.sum() > 100 and np.all(np.abs(j1[~locked]) <= limit + 1e-9)
    cs = sorted(tuple(round(abs(float(w(p.classification.q[j]))), 6) for j in ("j1", "j2", "j3"))
                for p in r.singular_points if "configuration_space" in p.classification.types)
    assert cs == [(0.0, 0.0, 0.0), (0.0, round(math.pi, 6), round(math.pi, 6))]
    act = [p.classification for p in r.singular_points
           if p.classification.types == ("actuator",)]
    assert sorted(round(c.q["j1"], 9) for c in act) == [round(-limit, 9), round(limit, 9)]
    for c in act:  # coupler and rocker collinear, folded: opposite directions
        assert abs(w(c.q["j1"] + c.q["j2"] - c.q["j3"] - math.pi)) < 1e-7
        assert c.actuator_singularity == "nondegenerate"
    branch, = r.singular_branches
    assert branch.actuator_singularity == "degenerate" and branch.closed
    bj1, bj2, bj3 = coords(mech, branch.q)
    assert np.all(abs(w(bj1)) < 1e-6) and np.all(abs(w(bj2 - bj3)) < 1e-6)


@pytest.mark.parametrize("resolution", [48, 47])
def test_parallelogram_arm_configuration_space_curves(resolution):
    """Mobility 2: the C-space singular set is two closed curves (the four links collinear,
    the arm anywhere), traced as branches -- from the slice j1 = 0 when the grid holds it
    (48), by the extended system otherwise (47)."""
    mech = cc.load(MODELS / "parallelogram_arm" / "parallelogram_arm.toml")
    r = scan(mech, resolution=resolution)
    cs = [b for b in r.singular_branches if "configuration_space" in b.types]
    assert len(cs) == 2 and not any("configuration_space" in p.classification.types
                                    for p in r.singular_points)
    ends = []
    for b in cs:
        j1, j2, j3, j4 = coords(mech, b.q, ("j1", "j2", "j3", "j4"))
        assert b.closed
        assert np.all(np.abs(np.sin(j1)) < 1e-6) and np.all(np.abs(np.sin(j3)) < 1e-6)
        assert np.all(np.abs(np.sin(j2)) < 1e-6)
        assert np.all(abs(w(j3 - j1)) < 1e-6)  # collinear, rocker along the crank
        a = np.sort(w(j4))
        assert np.diff(np.concatenate([a, a[:1] + 2 * math.pi])).max() < 0.3  # a full turn
        ends.append(round(abs(float(w(j1[0]))), 6))
    assert sorted(ends) == [0.0, round(math.pi, 6)]
    # no C-space singularity away from those curves (σ of H along the cover)
    j1 = coords(mech, r.cover.q)[0]
    far = np.abs(np.sin(j1)) > 0.05
    assert np.all(r.cover.sigma["configuration_space"][far] > 1e-3)


def test_change_points_are_classified_change_points(tmp_path):
    """Every Grashof change point -- rhombus, kite, parallelogram and an unsymmetric one
    (s + l = p + q with four different lengths) -- is one for the sweep's C-space-derived
    class, whatever branch seeding finds first."""
    designs = [{"ground": 1.25, "crank": 1.25, "coupler": 1.25, "rocker": 1.25},
               {"ground": 1.0, "crank": 1.0, "coupler": 0.6, "rocker": 0.6},
               {"ground": 1.0, "crank": 0.5, "coupler": 1.0, "rocker": 0.5},
               {"ground": 1.0, "crank": 0.4, "coupler": 0.8, "rocker": 0.6}]
    res = sweep(FOUR_BAR / "crank_rocker.toml", designs=designs, out=tmp_path, workers=1,
                progress=False)
    assert [r["metrics"]["grashof"] for r in res.records] == ["change-point"] * 4


@pytest.mark.parametrize("spec,counts", [
    ("four_bar/crank_rocker.toml", {"end_effector": (4, 0)}),
    ("slider_crank/slider_crank.toml", {"end_effector": (4, 0)}),
    ("four_bar/parallelogram.toml", {"configuration_space": (2, 0), "actuator": (2, 0)}),
    ("five_bar/five_bar.toml", {"configuration_space": (1, 0), "actuator": (1, 3),
                                "end_effector": (1, 5)}),
], ids=lambda x: x if isinstance(x, str) else "")
def test_generic_linkages_keep_their_singular_sets(spec, counts):
    """Nothing invented: the shipped generic linkages keep exactly their singular sets
    (the counts before degenerate geometry was handled; the five-bar's sets are checked
    locus by locus against geometry in tests/test_scan.py)."""
    r = scan(cc.load(MODELS / spec))
    got = {k: (v["points"], v["branches"]) for k, v in r.counts().items()
           if v["points"] or v["branches"]}
    assert got == counts
