"""Loops that close on their own joints, and the products of their assembly modes
(closedchain.subchains), against the robots' own geometry."""

from __future__ import annotations

from pathlib import Path

import geometry as G
import numpy as np
import pinocchio as pin

import closedchain as cc
from closedchain.assembly import assemble_nominal
from closedchain.idle import physical_signature
from closedchain.scan.cover import JointLimits
from closedchain.subchains import mode_products, sub_chains

MODELS = Path(__file__).resolve().parent.parent / "models"
LEGS = ("FL", "FR", "HL", "HR")


def _solo() -> cc.Mechanism:
    return cc.load(MODELS / "solo12_stance" / "solo12_stance.toml")


def test_a_robots_legs_are_its_loops_private_joints_and_a_single_loop_has_none_to_multiply():
    """Solo-12's legs meet only at its free-flying body: each foot's loop closes on that
    leg's three joints (the joints the foot's frame hangs from in the kinematic tree, less
    the free flyer all four share). A held joint is nobody's; a single loop (the five-bar)
    leaves nothing to multiply."""
    mech = _solo()
    model = mech.model
    chains = sub_chains(mech)
    assert chains.loops == LEGS and chains.independent
    for leg, pv in zip(chains.loops, chains.private_v, strict=True):
        foot = model.frames[model.getFrameId(f"{leg}_FOOT")]
        tree = {model.names[j] for j in model.supports[foot.parentJoint]} - {"universe",
                                                                             "root_joint"}
        assert {j.name for j in mech.joints if j.idx_v in pv.tolist()} == tree
    held = sub_chains(mech, held=["FL_HAA"])
    assert mech.joint("FL_HAA").idx_v not in held.private_v[0].tolist()
    assert len(held.private_v[0]) == 2
    five = cc.load(MODELS / "five_bar" / "five_bar.toml")
    assert not sub_chains(five).independent
    q5 = assemble_nominal(five).q
    out = mode_products(five, q5[None], sub_chains(five), {}, [], None, None,
                        np.random.default_rng(0))
    assert len(out) == 1 and len(out[0]) == 1 and np.array_equal(out[0][0], q5)


def _leg_modes(mech: cc.Mechanism, Q: np.ndarray, leg: str) -> set[tuple[int, int]]:
    """The leg's solutions (:func:`geometry.solo_leg_sides`) that ``Q``'s rows are in."""
    side, knee = G.solo_leg_sides(mech, Q, leg)
    return set(zip(side.astype(int).tolist(), knee.astype(int).tolist(), strict=True))


def test_solo12s_assembly_modes_at_one_body_pose_are_four_a_leg_to_the_fourth():
    """With its body where the nominal stance puts it, each of Solo-12's legs reaches its
    foot four ways -- the hip abducted so that the leg's plane passes the foot on one side
    of the HAA axis or the other, the knee bent either way (a point at distance
    ρ > d from the HAA axis: two tangent planes; a two-link arm short of full stretch: two
    elbows) -- so the products are 4⁴ = 256 configurations, each closing all four loops
    with the body unmoved, no two alike, every leg's four modes in every combination."""
    mech = _solo()
    q0 = assemble_nominal(mech).q
    rows = mode_products(mech, q0[None], sub_chains(mech), {}, [], None, None,
                         np.random.default_rng(0))[0]
    Q = np.array(rows)
    assert len(Q) == 256 and np.array_equal(Q[0], q0)
    body = mech.joint("root_joint")
    assert np.abs(Q[:, body.idx_q:body.idx_q + body.nq] - q0[body.idx_q:body.idx_q + 7]
                  ).max() == 0
    res = np.array([np.linalg.norm(cc.residual(mech, q)) for q in Q])
    assert res.max() < 1e-9
    d = np.array([mech.distances(q, np.delete(Q, i, axis=0)).min() for i, q in enumerate(Q)])
    assert d.min() > 1e-3
    combos = {tuple(m for leg in LEGS for m in sorted(_leg_modes(mech, q[None], leg)))
              for q in Q}
    assert len(combos) == 256
    for leg in LEGS:
        assert len(_leg_modes(mech, Q, leg)) == 4
    # the feet stay where they are
    data = mech.model.createData()
    feet = []
    for q in Q[:: 37]:
        pin.framesForwardKinematics(mech.model, data, q)
        feet.append([data.oMf[mech.model.getFrameId(f"{leg}_FOOT")].translation.copy()
                     for leg in LEGS])
    assert np.abs(np.array(feet) - feet[0]).max() < 1e-9


def test_solo12s_working_modes_are_all_256():
    """``modes`` with Solo-12's whole body pose held at the nominal: the 4⁴ = 256
    solutions above (the released slice's curves alone reached 188 of them at the default
    resolution; at 64 steps a turn, to keep the test short, the products complete them
    all the same)."""
    mech = _solo()
    r = cc.modes(mech, {"x": 0.0, "y": 0.0, "z": 0.235, "roll": 0.0, "pitch": 0.0,
                        "yaw": 0.0}, resolution=64)
    assert len(r.configurations) == 256
    combos = {tuple(m for leg in LEGS for m in sorted(_leg_modes(mech, q[None], leg)))
              for q in np.asarray(r.configurations)}
    assert len(combos) == 256


def test_a_gough_stewart_legs_twin_angles_are_one_mode_not_a_product():
    """A Gough–Stewart leg (universal joint as two revolutes, prismatic, ball) is fixed by
    the platform pose up to its universal joint's twin angles (a, b) and (a + π, π − b):
    one leg line, the leg turned half a turn about itself, every body in the same place
    (``closedchain modes`` reports such twins once). The legs' products at the nominal are
    then the seed alone, where 2⁵ combinations of twins would otherwise be multiplied in
    (the prismatic strokes 0.1–3 m leave no reversed leg)."""
    mech = cc.load(MODELS / "stewart_gough" / "stewart_gough.toml")
    chains = sub_chains(mech)
    assert len(chains.loops) == 5
    q0 = assemble_nominal(mech).q
    values = mech.q_to_values(q0)
    for leg in range(2, 7):
        a, b = values[f"u{leg}x"], values[f"u{leg}y"]
        values[f"u{leg}x"], values[f"u{leg}y"] = a + np.pi, np.pi - b
    twin = mech.q_from_values(values)
    assert mech.distance(q0, twin) > 1.0  # another joint configuration ...
    assert np.linalg.norm(cc.residual(mech, twin)) < 1e-9  # ... that closes the loops,
    S = physical_signature(mech, np.array([q0, twin]))  # every body where it was
    assert np.abs(S[0] - S[1]).max() < 1e-9
    rows = mode_products(mech, q0[None], chains, {}, [], JointLimits(mech), None,
                         np.random.default_rng(0))[0]
    assert len(rows) == 1 and np.array_equal(rows[0], q0)
    # without the limits each leg also reaches its point reversed, p < 0: 2⁵ products
    assert len(mode_products(mech, q0[None], chains, {}, [], None, None,
                             np.random.default_rng(0))[0]) == 32
