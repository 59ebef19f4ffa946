"""Lofting a stack's singular curves into surfaces (closedchain.viz.loft), against geometry
computed here: circles and arcs whose lofts are frustums, cones and strips of known area
and orientation, and a real 3-RPR stack whose surfaces must lie on its traced curves."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import MODELS, THREE_RPR_YAWS

import closedchain as cc
from closedchain.cli import main
from closedchain.scan.io import read_stack
from closedchain.viz.loft import Curve, _pieces, loft, loft_curves, resample

SPEC = MODELS / "three_rpr" / "three_rpr.toml"
YAWS = THREE_RPR_YAWS


def circle(c, r: float, n: int, start: float = 0.0, clockwise: bool = False) -> Curve:
    t = start + np.linspace(0, 2 * math.pi, n, endpoint=False) * (-1 if clockwise else 1)
    return Curve(np.column_stack([c[0] + r * np.cos(t), c[1] + r * np.sin(t)]), True)


def _on_polyline(p: np.ndarray, P: np.ndarray, closed: bool) -> float:
    """Distance from p to the polyline P (with its closing segment when closed)."""
    if closed:
        P = np.vstack([P, P[:1]])
    if len(P) == 1:
        return float(np.linalg.norm(p - P[0]))
    a, b = P[:-1], P[1:]
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab),
                                                              1e-300), 0, 1)
    return float(np.linalg.norm(a + t[:, None] * ab - p, axis=1).min())


def normals(mesh) -> np.ndarray:
    T = mesh.vertices[mesh.faces]
    return np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0])


def area(mesh) -> float:
    return float(np.linalg.norm(normals(mesh), axis=1).sum() / 2)


def frustum_area(r1: float, r2: float, h: float) -> float:
    return math.pi * (r1 + r2) * math.hypot(r2 - r1, h)


def check_frustum(mesh, layers, c, radii, heights) -> None:
    """Every vertex on its layer's polygon (so within its sagitta of the circle), every
    triangle joining two consecutive layers, the normals all pointing outwards (or all
    inwards), the area that of the frustums."""
    V = mesh.vertices
    layer = np.array([heights.index(z) for z in V[:, 2]])  # raises if off the layers
    for v, k in zip(V, layer, strict=True):
        assert _on_polyline(v[:2], layers[k][0].points, True) < 1e-12
    rad = np.hypot(V[:, 0] - c[0], V[:, 1] - c[1])
    np.testing.assert_allclose(rad, np.array(radii)[layer], rtol=1e-3)
    L = layer[mesh.faces]
    assert np.all(L.max(axis=1) - L.min(axis=1) == 1)  # joins two consecutive layers
    N = normals(mesh)
    mid = mesh.vertices[mesh.faces].mean(axis=1)
    out = (N[:, 0] * (mid[:, 0] - c[0]) + N[:, 1] * (mid[:, 1] - c[1]))
    assert np.all(out > 0) or np.all(out < 0), "triangles flip: a twisted strip"
    want = sum(frustum_area(radii[k], radii[k + 1], heights[k + 1] - heights[k])
               for k in range(len(radii) - 1))
    assert area(mesh) == pytest.approx(want, rel=0.01)


def test_resample_by_arclength():
    # an L of lengths 1 and 3: 5 points at every unit of its length
    P = resample(np.array([[0.0, 0], [1, 0], [1, 3]]), False, 5)
    np.testing.assert_allclose(P, [[0, 0], [1, 0], [1, 1], [1, 2], [1, 3]], atol=1e-12)
    # a closed unit square: 8 points, half a side apart, the first not repeated
    Q = resample(np.array([[0.0, 0], [1, 0], [1, 1], [0, 1]]), True, 8)
    np.testing.assert_allclose(np.linalg.norm(np.diff(np.vstack([Q, Q[:1]]), axis=0), axis=1),
                               0.5, atol=1e-12)
    assert resample(np.array([[2.0, 3.0]]), True, 4).tolist() == [[2, 3]] * 4


def test_a_curve_is_cut_where_its_angle_wraps_round():
    """A free output that is an angle (a slice's yaw) jumps by 2π where it wraps round in
    (−π, π]: the curve is cut there, so that no strip crosses the whole turn; a length that
    jumps as far is kept in one piece."""
    X = np.array([[0.0, 3.0], [0.1, 3.1], [0.2, -3.1], [0.3, -3.0]])
    cut = _pieces(X, (False, True))
    assert [p.tolist() for p in cut] == [X[:2].tolist(), X[2:].tolist()]
    assert len(_pieces(X, (False, False))) == 1
    assert len(_pieces(X[:, ::-1], (True, False))) == 2


def test_two_concentric_circles_make_a_frustum():
    c = (2.0, -1.0)
    # different sample counts and starting angles: resampling and the cyclic search align them
    layers = [[circle(c, 1.0, 97, 0.3)], [circle(c, 1.5, 131, 2.0)]]
    mesh = loft_curves(layers, [0.0, 1.0], "end_effector", samples=64)
    assert mesh.kind == "end_effector" and mesh.strips == 1
    assert mesh.faces.shape == (2 * 64, 3) and mesh.vertices.shape == (2 * 64, 3)
    check_frustum(mesh, layers, c, [1.0, 1.5], [0.0, 1.0])


def test_reversed_orientation_is_not_a_twisted_strip():
    """The upper circle traced clockwise, the lower counter-clockwise, the next again
    counter-clockwise: the strips keep one orientation (a strip joined without reversing
    would cross itself, its area far from the frustum's)."""
    c = (0.0, 0.0)
    layers = [[circle(c, 1.0, 90)], [circle(c, 1.1, 90, 1.0, clockwise=True)],
              [circle(c, 1.2, 90, 4.0)]]
    mesh = loft_curves(layers, [0.0, 0.5, 1.0], "actuator/nondegenerate", samples=48)
    assert mesh.strips == 2
    check_frustum(mesh, layers, c, [1.0, 1.1, 1.2], [0.0, 0.5, 1.0])


def test_reversed_open_arc():
    """An open arc and the same arc traced backwards one unit up: a cylinder patch, every
    normal pointing the same way, the area of the patch."""
    t = np.linspace(0, math.pi / 2, 30)
    arc = np.column_stack([np.cos(t), np.sin(t)])
    mesh = loft_curves([[Curve(arc)], [Curve(arc[::-1])]], [0.0, 1.0], "end_effector",
                       samples=40)
    N = normals(mesh)
    mid = mesh.vertices[mesh.faces].mean(axis=1)
    out = N[:, 0] * mid[:, 0] + N[:, 1] * mid[:, 1]
    assert np.all(out > 0) or np.all(out < 0)
    assert area(mesh) == pytest.approx(math.pi / 2, rel=0.01)


def test_unrelated_curves_are_not_joined():
    """Circles far apart in neighbouring layers stay apart; of two candidates the near one is
    joined; a layer without curves ends the surface."""
    far = loft_curves([[circle((0, 0), 1, 30)], [circle((10, 0), 1, 30)]], [0.0, 1.0],
                      "end_effector")
    assert far.strips == 0 and len(far.faces) == 0
    two = loft_curves([[circle((0, 0), 1, 30)], [circle((10, 0), 1, 30), circle((0, 0), 1.1, 30)]],
                      [0.0, 1.0], "end_effector", samples=32)
    assert two.strips == 1
    assert np.all(np.hypot(two.vertices[:, 0], two.vertices[:, 1]) < 1.2)
    gap = loft_curves([[circle((0, 0), 1, 30)], [circle((0, 0), 1, 30)], [],
                       [circle((0, 0), 1, 30)]], [0.0, 1.0, 2.0, 3.0], "end_effector")
    assert gap.strips == 1 and set(gap.vertices[:, 2]) == {0.0, 1.0}


def test_each_curve_is_joined_once_to_its_nearest():
    """Two nested circles per layer, both within max_gap of either: inner to inner, outer
    to outer (a curve joined twice would fold the surface)."""
    c = (0.0, 0.0)
    layers = [[circle(c, 1.3, 60), circle(c, 1.0, 60)], [circle(c, 1.05, 60),
                                                          circle(c, 1.35, 60)]]
    mesh = loft_curves(layers, [0.0, 1.0], "end_effector", samples=48, max_gap=1.0)
    assert mesh.strips == 2
    V = mesh.vertices[mesh.faces]
    r = np.hypot(V[..., 0], V[..., 1])
    inner = r.max(axis=1) < 1.1
    assert np.all(inner | (r.min(axis=1) > 1.25))  # no triangle between inner and outer
    assert inner.sum() == len(mesh.faces) // 2


def test_a_curve_shrinking_to_a_point_is_capped():
    """A circle lofted to the isolated point at its centre: a cone (max_gap: the point is
    a radius from the circle's samples; the default, a quarter of the extent, refuses)."""
    layers = [[circle((1, 1), 0.5, 50)], [Curve(np.array([[1.0, 1.0]]), True)]]
    assert loft_curves(layers, [0.0, 0.4], "actuator/degenerate").strips == 0
    mesh = loft_curves(layers, [0.0, 0.4], "actuator/degenerate", samples=64, max_gap=0.6)
    assert len(mesh.faces) == 64  # the degenerate half of each quad dropped
    assert area(mesh) == pytest.approx(math.pi * 0.5 * math.hypot(0.5, 0.4), rel=0.01)


# ------------------------------------------------------------- a real stack: the 3-RPR
# (conftest.three_rpr_stack: yaw slices at YAWS, resolution 16)
def test_three_rpr_stack_surfaces_lie_on_the_traced_curves(three_rpr_stack):
    """The surfaces' vertices are at the slice values of yaw and on that slice's traced
    singular curves (the platform position B1 of the branch samples, computed here with
    Pinocchio's forward kinematics); every triangle joins two consecutive slices."""
    import pinocchio as pin

    mech = cc.load(SPEC)
    stack = read_stack(three_rpr_stack, mech)
    meshes = loft(stack, mech)
    assert [m.kind for m in meshes] == ["actuator/nondegenerate"]
    m = meshes[0]
    assert m.axes == ("x", "y", "yaw") and m.units == ("m", "m", "rad")
    assert m.strips >= 2 and len(m.faces) > 50
    data = mech.model.createData()
    fid = mech.model.getFrameId("platform")

    def b1(q):
        pin.forwardKinematics(mech.model, data, q)
        return pin.updateFramePlacement(mech.model, data, fid).translation[:2].copy()

    doc = json.loads(three_rpr_stack.read_text())
    curves = []
    for rec in doc["slices"]:
        curves.append([(np.array([b1(mech.q_from_values(c)) for c in b["configurations"]]),
                        b["closed"]) for b in rec["singular_branches"]])
    layer = np.array([YAWS.index(round(z, 12)) for z in m.vertices[:, 2]])
    for v, k in zip(m.vertices, layer, strict=True):
        assert min(_on_polyline(v[:2], P, closed) for P, closed in curves[k]) < 1e-9
    L = layer[m.faces]
    assert np.all(L.max(axis=1) - L.min(axis=1) == 1)


def test_stack_without_two_free_outputs_has_no_surface(tmp_path):
    """Slices of mobility 1 (yaw and x held: the singular sets are points) loft nothing."""
    assert main(["scan", str(SPEC), "--slices", "yaw=0.3:0.4:2", "--hold", "x=0.6",
                 "--resolution", "16", "--workers", "1", "--out", str(tmp_path), "--quiet"]
                ) == 0
    mech = cc.load(SPEC)
    assert loft(read_stack(tmp_path / "scan.json", mech), mech) == []


def test_a_failed_slice_is_a_gap(tmp_path, three_rpr_stack):
    """A slice recorded with its error joins nothing: with the middle one of three failed,
    no surface is left; with the last one failed, only the first two slices are joined."""
    mech = cc.load(SPEC)
    doc = json.loads(three_rpr_stack.read_text())
    for k, heights in ((1, set()), (2, {YAWS[0], YAWS[1]})):
        d = json.loads(json.dumps(doc))
        d["slices"][k] = {"slice": {"yaw": YAWS[k]}, "error": "cannot be assembled"}
        (tmp_path / "scan.json").write_text(json.dumps(d))
        stack = read_stack(tmp_path / "scan.json", mech)
        assert stack.slices[k] == "cannot be assembled"
        meshes = loft(stack, mech)
        assert {round(float(z), 12) for m in meshes for z in m.vertices[:, 2]} == heights
