"""The loop-type registry: the built-in sizes from geometry, and a new type added as one
class (here a planar point cut: x and y only) working end to end."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from conftest import MODELS
from test_constraints import fd_loop_jacobian

import closedchain as cc
from closedchain import loops
from closedchain.loops import base as loops_base
from closedchain.loops import loop_type
from closedchain.loops.base import FrameBatch


def test_builtin_types_and_their_equation_counts():
    # the number of independent equations of each cut, from the joint it replaces: a
    # spherical joint leaves 3 rotations (6 - 3), a hinge 1 (6 - 5), a weld none (6 - 6)
    assert {n: loops.loop_type(n).size for n in loops.names()} == {
        "point": 3, "weld": 6, "revolute": 5}
    for n in loops.names():
        assert loops.loop_type(n).length_rows == (0, 1, 2)  # positions (log6: its linear part)


def test_unknown_type_lists_the_valid_ones(tmp_path):
    with pytest.raises(loops.UnknownLoopType, match="valid: point, weld, revolute"):
        loops.loop_type("ball")
    spec = (MODELS / "five_bar" / "five_bar.toml").read_text().replace(
        'type = "point"', 'type = "ball"')
    (tmp_path / "s.toml").write_text(spec.replace('urdf = "five_bar.urdf"', 'urdf = "' + str(
        MODELS / "five_bar" / "five_bar.urdf") + '"'))
    with pytest.raises(cc.SpecError, match=r"loops\[0\]\.type: unknown loop type 'ball'; "
                                           "valid: point, weld, revolute"):
        cc.load(tmp_path / "s.toml")


class PlanarPoint(loops.LoopType):
    """The origins coincide in the world x–y plane (2 equations): a point cut of a planar
    linkage without the identically zero z row."""

    name = "planar_point"
    size = 2
    length_rows = (0, 1)
    summary = "origins coincide in x-y"

    def residual(self, model, data, a, b):
        oMa = pin.updateFramePlacement(model, data, a)
        oMb = pin.updateFramePlacement(model, data, b)
        return (oMa.translation - oMb.translation)[:2]

    def evaluate(self, model, data, a, b):
        r = self.residual(model, data, a, b)
        Ja = pin.getFrameJacobian(model, data, a, pin.LOCAL_WORLD_ALIGNED)
        Jb = pin.getFrameJacobian(model, data, b, pin.LOCAL_WORLD_ALIGNED)
        return r, (Ja - Jb)[:2]


@pytest.fixture
def planar_point():
    loops.register(PlanarPoint)
    yield
    del loops_base._REGISTRY["planar_point"]


def test_a_new_loop_type_is_one_class(planar_point, tmp_path):
    """Registered, it is accepted by specs, its rows are scaled, its Jacobian matches finite
    differences, and the five-bar classifies exactly as with the 3-row point cut."""
    src = (MODELS / "five_bar" / "five_bar.toml").read_text().replace(
        'urdf = "five_bar.urdf"', f'urdf = "{MODELS / "five_bar" / "five_bar.urdf"}"')
    (tmp_path / "planar.toml").write_text(src.replace('type = "point"', 'type = "planar_point"'))
    mech = cc.load(tmp_path / "planar.toml")
    ref = cc.load(MODELS / "five_bar" / "five_bar.toml")
    assert mech.nr == 2 and mech.loops[0].kind.name == "planar_point"
    np.testing.assert_allclose(mech.r_scale, 1 / mech.length_scale)
    rng = np.random.default_rng(0)
    for _ in range(3):
        q = mech.random_configuration(rng)
        np.testing.assert_allclose(cc.kinematics(mech, q).H, fd_loop_jacobian(mech, q),
                                   atol=1e-7)
    g, g_ref = cc.generic_ranks(mech), cc.generic_ranks(ref)
    assert (g.constraint, g.mobility, g.actuator, g.end_effector) == (
        g_ref.constraint, g_ref.mobility, g_ref.actuator, g_ref.end_effector)
    for pose in sorted((MODELS / "five_bar" / "poses").glob("*.json")):
        import json

        q = ref.q_from_values(json.loads(pose.read_text()))
        a, b = cc.classify(mech, q, g), cc.classify(ref, q, g_ref)
        assert a.types == b.types and a.actuator_singularity == b.actuator_singularity, pose
        assert a.sigma_min.actuator == pytest.approx(b.sigma_min.actuator, abs=1e-9)


def test_registering_a_name_twice_is_refused():
    class Again(PlanarPoint):
        name = "point"

    with pytest.raises(ValueError, match="registered twice"):
        loops.register(Again)


@pytest.mark.parametrize("angle", [None, 0.0, 1e-9, 1e-5, 0.05, 0.0999, 0.1001, 0.5, 2.0,
                                   math.pi - 0.06, math.pi - 0.01, math.pi - 1e-6])
def test_batched_weld_is_pinocchios_log6_and_jlog6(angle):
    """The weld's numpy log6 and Jlog6 against Pinocchio's at random placements with
    rotations of the given angle (``None``: random), through the series, the closed forms
    and the rows near a half turn that Pinocchio evaluates; and the batched Jacobian
    H = Jlog6 (J_B − Ad J_A) against Pinocchio's own formula on LOCAL Jacobians."""
    rng = np.random.default_rng(7)
    As, Bs = [], []
    for _ in range(20):
        A = pin.SE3.Random()
        if angle is None:
            D = pin.SE3.Random()
        else:
            ax = rng.normal(size=3)
            D = pin.SE3(pin.exp3(angle * ax / np.linalg.norm(ax)), rng.normal(size=3))
        As.append(A)
        Bs.append(A * D)
    nv = 5
    JA, JB = rng.normal(size=(20, 6, nv)), rng.normal(size=(20, 6, nv))  # LOCAL_WORLD_ALIGNED
    fa = FrameBatch(np.array([A.translation for A in As]), np.array([A.rotation for A in As]),
                    JA)
    fb = FrameBatch(np.array([B.translation for B in Bs]), np.array([B.rotation for B in Bs]),
                    JB)
    weld = loop_type("weld")
    r, H = weld.evaluate_batch(fa, fb)
    np.testing.assert_array_equal(weld.residual_batch(fa, fb), r)
    # near a half turn log6 amplifies A⁻¹B's round-off by 1/sin θ (numpy's product here,
    # Pinocchio's actInv in the reference)
    tol = 1e-12 if angle is None or angle < 3 else 1e-12 / max(math.sin(angle), 1e-6)
    for i, (A, B) in enumerate(zip(As, Bs, strict=True)):
        aMb = A.actInv(B)
        la = np.vstack([A.rotation.T @ JA[i, :3], A.rotation.T @ JA[i, 3:]])  # LOCAL
        lb = np.vstack([B.rotation.T @ JB[i, :3], B.rotation.T @ JB[i, 3:]])
        np.testing.assert_allclose(r[i], pin.log6(aMb).vector, rtol=0, atol=tol)
        ref = pin.Jlog6(aMb) @ (lb - aMb.toActionMatrixInverse() @ la)
        np.testing.assert_allclose(H[i], ref, rtol=0, atol=10 * tol)


def test_batched_weld_keeps_its_digits_where_pinocchios_closed_form_loses_them():
    """At a rotation of 10⁻³ rad Pinocchio's Jlog6 (closed form there, 1 − cos θ ≈ 5·10⁻⁷)
    is off by ≈ 2·10⁻⁷; the weld's series agrees with central differences of log6 to
    10⁻¹⁰."""
    rng = np.random.default_rng(3)
    weld = loop_type("weld")
    world = FrameBatch(np.zeros((1, 3)), np.eye(3)[None])
    for _ in range(5):
        ax = rng.normal(size=3)
        M = pin.SE3(pin.exp3(1e-3 * ax / np.linalg.norm(ax)), rng.normal(size=3))
        B = FrameBatch(M.translation[None], M.rotation[None], None)
        h, fd = 1e-5, np.zeros((6, 6))
        for k in range(6):
            e = np.zeros(6)
            e[k] = h
            Mp, Mm = M * pin.exp6(e), M * pin.exp6(-e)
            fd[:, k] = (weld.residual_batch(world, FrameBatch(Mp.translation[None],
                                                              Mp.rotation[None]))[0]
                        - weld.residual_batch(world, FrameBatch(Mm.translation[None],
                                                                Mm.rotation[None]))[0]) / (2 * h)
        # the weld's H with A the world frame and B's LOCAL Jacobian the identity: Jlog6
        JB = np.vstack([np.hstack([M.rotation, np.zeros((3, 3))]),
                        np.hstack([np.zeros((3, 3)), M.rotation])])  # LWA of identity LOCAL
        _, H = weld.evaluate_batch(FrameBatch(np.zeros((1, 3)), np.eye(3)[None],
                                              np.zeros((1, 6, 6))),
                                   FrameBatch(B.p, B.R, JB[None]))
        assert np.abs(H[0] - fd).max() < 1e-9
        assert np.abs(pin.Jlog6(M) - fd).max() > 1e-8  # what the series is for
