"""Render pose scenes in meshcat: live (a server on 127.0.0.1) or as a static HTML file.

Each pose is a folder ``closedchain/<NN label>`` that meshcat's scene tree lets you toggle;
only the first is visible at start. A degenerate actuator singularity's self-motion plays as
an animation (actuators locked). The singular surfaces of a stack of slices
(:mod:`closedchain.viz.loft`) are drawn semi-transparent in ``closedchain/surfaces``, placed
by :func:`surface_placement`. The static export is meshcat's own (the viewer's JavaScript
and the scene inlined), with a legend added to the page.
"""

from __future__ import annotations

import html
import json
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
import pinocchio as pin

from ..classify import Classification, GenericRanks, classify_batch, generic_ranks
from ..mechanism import Mechanism
from ..report import type_labels
from . import server as srv
from .loft import Mesh
from .scene import (
    LABELS,
    Node,
    PoseScene,
    mesh_search_dirs,
    placements,
    plane_normal,
    pose_scene,
    visual_model,
    world_pose,
)
from .style import COLORS

ROOT = "closedchain"
#: The folder of the singular surfaces of a stack (under ROOT).
SURFACES = "surfaces"
#: Opacity of the singular surfaces.
SURFACE_OPACITY = 0.45


def _geometry(node: Node):
    """(meshcat geometry, extra transform) for a node; None if it cannot be drawn."""
    import meshcat.geometry as mg

    if node.shape == "cylinder":
        return mg.Cylinder(node.size[0], node.size[1]), np.eye(4)
    if node.shape == "cone":
        return mg.Cylinder(node.size[0], radiusTop=0.0, radiusBottom=node.size[1]), np.eye(4)
    if node.shape == "sphere":
        return mg.Sphere(node.size[0]), np.eye(4)
    if node.shape == "box":
        return mg.Box(list(node.size)), np.eye(4)
    go = node.geometry
    mesh = mesh_file(node)
    if mesh is not None:
        loaders = {".stl": mg.StlMeshGeometry, ".dae": mg.DaeMeshGeometry,
                   ".obj": mg.ObjMeshGeometry}
        scale = np.diag([*np.asarray(go.meshScale, dtype=float), 1.0])
        return loaders[mesh.suffix.lower()].from_file(str(mesh)), scale
    import warnings

    from pinocchio.visualize.meshcat_visualizer import loadPrimitive
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        obj = loadPrimitive(go)
    if obj is None:
        return None
    extra = obj.intrinsic_transform() if hasattr(obj, "intrinsic_transform") else np.eye(4)
    return obj, extra


#: Mesh formats whose files are drawn (and so embedded in a static export) as they are.
MESH_FORMATS = (".stl", ".dae", ".obj")


def mesh_file(node: Node) -> Path | None:
    """The mesh file a URDF node is drawn from (``None``: a primitive, or not drawable)."""
    if node.shape != "urdf":
        return None
    path = str(getattr(node.geometry, "meshPath", "") or "")
    if path and Path(path).suffix.lower() in MESH_FORMATS and Path(path).is_file():
        return Path(path)
    return None


def mesh_files(poses: Sequence[PoseScene]) -> list[Path]:
    """The mesh files drawn in ``poses`` (each once, in drawing order): the only files a
    static export embeds besides meshcat's own viewer."""
    return list(dict.fromkeys(m for p in poses for n in p.nodes
                              if (m := mesh_file(n)) is not None))


def _name(label: str) -> str:
    return re.sub(r"[/\\]", "-", label)


def render(vis, mech: Mechanism, poses: Sequence[PoseScene], surfaces: Sequence[Mesh] = ()
           ) -> None:
    """Draw ``poses`` (and a stack's singular ``surfaces``) into a meshcat Visualizer
    (replacing what closedchain drew before)."""
    import meshcat.animation as ma
    import meshcat.geometry as mg

    vis[ROOT].delete()
    extra_points = draw_surfaces(vis, mech, poses, surfaces) if surfaces else None
    extras: dict[tuple[str, str], np.ndarray] = {}
    for k, pose in enumerate(poses):
        folder = vis[f"{ROOT}/{_name(pose.label)}"]
        oMi = placements(mech, pose.q)
        for node in pose.nodes:
            g = _geometry(node)
            if g is None:
                continue
            geom, extra = g
            mat = mg.MeshPhongMaterial(color=node.color, opacity=node.opacity,
                                       transparent=node.opacity < 1.0)
            folder[node.path].set_object(geom, mat)
            folder[node.path].set_transform(world_pose(node, oMi) @ extra)
            extras[(pose.label, node.path)] = extra
        if k > 0:
            folder.set_property("visible", False)
    moving = [p for p in poses if p.motion]
    if moving:
        anim = ma.Animation(default_framerate=30)
        n = max(len(p.motion) for p in moving)
        for f in range(n):
            with anim.at_frame(vis, f) as frame:
                for p in moving:
                    oMi = placements(mech, p.motion[f % len(p.motion)])
                    for node in p.nodes:
                        if node.path.startswith("cues/"):
                            continue
                        frame[f"{ROOT}/{_name(p.label)}/{node.path}"].set_transform(
                            world_pose(node, oMi) @ extras.get((p.label, node.path), np.eye(4)))
        vis.set_animation(anim, play=True, repetitions=100000)
    frame_camera(vis, mech, poses, extra_points)


def scene_points(mech: Mechanism, poses: Sequence[PoseScene]) -> np.ndarray:
    """The world positions [m] of every node of ``poses`` (and along their self-motions),
    shape ``(N, 3)``."""
    pts = []
    for p in poses:
        for qm in (p.q, *p.motion[:: max(1, len(p.motion) // 12)]):
            oMi = placements(mech, qm)
            pts += [world_pose(nd, oMi)[:3, 3] for nd in p.nodes]
    return np.array(pts).reshape(-1, 3)


def frame_camera(vis, mech: Mechanism, poses: Sequence[PoseScene],
                 extra_points: np.ndarray | None = None) -> None:
    """Aim the camera so the mechanism (and ``extra_points``, world [m], e.g. the singular
    surfaces) fills the view; a planar mechanism alone is seen from the normal of its plane
    (meshcat's default camera sees a planar linkage edge-on); with surfaces, obliquely."""
    P = scene_points(mech, poses)
    if extra_points is not None and len(extra_points):
        P = np.vstack([P, extra_points])
    lo, hi = P.min(axis=0), P.max(axis=0)
    center = 0.5 * (lo + hi)
    radius = max(0.5 * float(np.linalg.norm(hi - lo)), 0.2 * mech.length_scale)
    joint_pts = np.array([M.translation for p in poses for M in placements(mech, p.q)])
    n = plane_normal(joint_pts) if extra_points is None else None
    d = n if n is not None else np.array([1.0, -1.0, 0.8]) / np.linalg.norm([1, -1, 0.8])
    if n is not None:  # a slight tilt keeps the orbit controls' up vector defined
        up = np.array([0.0, 1.0, 0.0]) if abs(n[1]) < 0.9 else np.array([1.0, 0, 0])
        d = n - 0.02 * up
        d /= np.linalg.norm(d)
    # Orbit controls look at the world origin and the camera's far plane is 100 units, so
    # the mechanism is moved to the origin and scaled to unit size instead of moving the
    # camera: the root node carries x ↦ (x − center) / radius.
    M = np.eye(4)
    M[:3, :3] /= radius
    M[:3, 3] = -center / radius
    vis[ROOT].set_transform(M)
    dist = 1.0 / math.tan(math.radians(75) / 2) * 1.3  # margin for the legend
    # the camera's position lives in meshcat's y-up "rotated" frame: (x, z, -y) of the world
    pos = d * dist
    vis["/Cameras/default/rotated/<object>"].set_property(
        "position", [float(pos[0]), float(pos[2]), float(-pos[1])])


POSITIONS = ("x", "y", "z")
#: Legend labels of the surfaces by type.
SURFACE_LABELS = {"configuration_space": "configuration-space", "actuator": "actuator",
                  "actuator/nondegenerate": "actuator (nondegenerate)",
                  "actuator/degenerate": "actuator (degenerate)", "end_effector": "end-effector"}


@dataclass(frozen=True)
class SurfacePlacement:
    """Where a stack's singular surfaces are drawn: ``world = transform @ (u, v, w, 1)``
    for a mesh vertex (u, v, w) (see :class:`~closedchain.viz.loft.Mesh`).

    A coordinate that is an end-effector position (x, y, z [m]) is drawn along its own world
    axis, at scale 1; the others (yaw [rad], a joint) along the world axes left over (z
    first), scaled by ``scale`` [m per rad or m] so that their range spans as much as the
    widest position range of the surfaces, their lowest value at the robot's lowest point
    along that axis (a 3-RPR's stack stands on the robot's plane). Surfaces with such a
    coordinate are moved beside the robot (along the first position coordinate's axis), so
    they do not overlap it; surfaces in three positions (a Delta sliced along z) are drawn
    where they are, around the robot.

    Attributes:
        transform: Shape ``(4, 4)``.
        world_axes: The world axis (0, 1, 2 for x, y, z) of each mesh coordinate.
        scale: The scale of the non-position coordinates (``None``: all are positions).
        offset: The translation [m], shape ``(3,)``: the world point of the mesh
            coordinates (0, 0, 0).
    """

    transform: np.ndarray
    world_axes: tuple[int, int, int]
    scale: float | None
    offset: np.ndarray

    def describe(self, axes: Sequence[str], units: Sequence[str]) -> str:
        """One sentence: which coordinate is drawn along which world axis, at what scale,
        and where the surfaces are."""
        parts = []
        moved = []
        for i, (name, unit, w) in enumerate(zip(axes, units, self.world_axes, strict=True)):
            a = "xyz"[w]
            if name in POSITIONS and self.transform[w, i] == 1.0:
                parts.append(f"{name} [{unit}] along world {a}")
                if self.offset[w]:
                    moved.append(f"{self.offset[w]:+.3g} m along {a}")
            else:
                c = -self.offset[w] / self.transform[w, i]
                sign = "−" if c >= 0 else "+"
                parts.append(f"{name} [{unit}] along world {a}: {a} = {self.transform[w, i]:.3g}"
                             f" m/{unit} × ({name} {sign} {abs(c):.3g} {unit})")
        where = "in place (real positions)" if self.scale is None else \
            "beside the robot" + (f" (moved {', '.join(moved)})" if moved else "")
        return "; ".join(parts) + f"; drawn {where}"


def surface_placement(surfaces: Sequence[Mesh], robot: np.ndarray, length_scale: float
                      ) -> SurfacePlacement:
    """Place a stack's singular surfaces beside (or around) the robot.

    Args:
        surfaces: The meshes (all in the same coordinates).
        robot: World points of the robot as drawn [m], shape ``(N, 3)``.
        length_scale: The mechanism's length scale [m] (the scale when no coordinate is a
            position).
    """
    axes = surfaces[0].axes
    V = np.vstack([m.vertices for m in surfaces])
    # a position coordinate along its own world axis (once), the others along what is left
    pos = [i for i, a in enumerate(axes) if a in POSITIONS and a not in axes[:i]]
    own = {i: POSITIONS.index(axes[i]) for i in pos}
    left = [w for w in (2, 1, 0) if w not in own.values()]
    wa_list = [own[i] if i in own else left.pop(0) for i in range(3)]
    wa = (wa_list[0], wa_list[1], wa_list[2])
    M = np.eye(4)
    M[:3, :3] = 0.0
    offset = np.zeros(3)
    scale: float | None = None
    span = np.ptp(V, axis=0) if len(V) else np.zeros(3)
    if len(pos) < 3:
        widest = float(max((span[i] for i in pos), default=0.0)) or length_scale
        ext = max((float(span[i]) for i in range(3) if i not in pos), default=0.0)
        scale = widest / ext if ext > 1e-12 else 1.0
    for i in range(3):
        M[wa[i], i] = 1.0 if i in pos else float(scale or 1.0)
    if scale is not None and len(V):
        W = V @ M[:3, :3].T
        base = robot.min(axis=0) if len(robot) else np.zeros(3)
        for i in range(3):
            if i not in pos:  # the lowest value at the robot's lowest point
                offset[wa[i]] = base[wa[i]] - W[:, wa[i]].min()
        along = wa[pos[0]] if pos else 0
        gap = 0.25 * float(max(np.ptp(robot[:, along]) if len(robot) else 0.0,
                               np.ptp(W[:, along]), length_scale))
        hi = float(robot[:, along].max()) if len(robot) else 0.0
        offset[along] = hi + gap - float(W[:, along].min())
    M[:3, 3] = offset
    return SurfacePlacement(M, wa, scale, offset)


def draw_surfaces(vis, mech: Mechanism, poses: Sequence[PoseScene], surfaces: Sequence[Mesh]
                  ) -> np.ndarray:
    """Draw the singular surfaces in ``closedchain/surfaces/<type>`` (semi-transparent, the
    type's colour, both sides) with the three coordinate axes of their box in
    ``closedchain/surfaces/axes``; returns the world points [m] they span (their box's
    corners), shape ``(8, 3)``."""
    import meshcat.geometry as mg

    place = surface_placement(surfaces, scene_points(mech, poses), mech.length_scale)
    folder = vis[f"{ROOT}/{SURFACES}"]
    for m in surfaces:
        folder[_name(m.kind)].set_object(
            mg.TriangularMeshGeometry(m.vertices, m.faces),
            mg.MeshPhongMaterial(color=COLORS.get(m.kind, COLORS["link"]),
                                 opacity=SURFACE_OPACITY, transparent=True, side=2))
    V = np.vstack([m.vertices for m in surfaces])
    lo, hi = V.min(axis=0), V.max(axis=0)
    ends = []
    for i in range(3):  # an axis per coordinate from the box's lower corner
        tip = lo.copy()
        tip[i] = hi[i]
        ends += [lo, tip]
    folder["axes"].set_object(mg.LineSegments(mg.PointsGeometry(np.array(ends).T),
                                              mg.LineBasicMaterial(color=COLORS["joint"])))
    folder.set_transform(place.transform)
    corners = np.array([[(lo, hi)[(c >> i) & 1][i] for i in range(3)] for c in range(8)])
    return corners @ place.transform[:3, :3].T + place.transform[:3, 3]


def surfaces_html(surfaces: Sequence[Mesh], place: SurfacePlacement, along: str) -> str:
    """The legend's part on the singular surfaces: a colour key per type, the axes and
    their scale, and a ``<script id="closedchain-surfaces">`` JSON record (type, vertex
    and triangle counts, axes, units, the placement's transform)."""
    rows = "".join(
        f'<div><span style="display:inline-block;width:12px;height:12px;margin-right:6px;'
        f'opacity:{SURFACE_OPACITY};background:#{COLORS.get(m.kind, COLORS["link"]):06x}">'
        f"</span>{html.escape(SURFACE_LABELS.get(m.kind, m.kind))} surface ({len(m.faces)} "
        "triangles)</div>" for m in surfaces)
    m0 = surfaces[0]
    data = json.dumps({"along": along, "axes": list(m0.axes), "units": list(m0.units),
                       "transform": place.transform.tolist(),
                       "meshes": [{"type": m.kind, "vertices": len(m.vertices),
                                   "triangles": len(m.faces)} for m in surfaces]}
                      ).replace("<", "\\u003c")
    return (f'<div id="closedchain-surfaces" style="margin-top:6px"><b>singular surfaces</b> '
            f"lofted between the slices along {html.escape(along)} (folder <i>surfaces</i>; "
            f"grey lines: the axes {html.escape(', '.join(m0.axes))}):{rows}"
            f"<div>{html.escape(place.describe(m0.axes, m0.units))}</div></div>"
            f'<script type="application/json" id="closedchain-surfaces-data">{data}</script>')


def pose_scenes(mech: Mechanism, configurations: Sequence[np.ndarray],
                classifications: Sequence[Classification | None] | None = None,
                labels: Sequence[str] | None = None, *,
                geom: pin.GeometryModel | Literal["urdf"] | None = "urdf") -> list[PoseScene]:
    """Pose scenes with singularity cues; labels default to the classification.

    Args:
        mech: The mechanism.
        configurations: The configurations (assembled).
        classifications: Their classifications (``None``: drawn as regular).
        labels: Folder labels.
        geom: The visual geometry links are drawn from: ``"urdf"`` loads the URDF's
            (:func:`~closedchain.viz.scene.visual_model`), ``None`` draws skeletons.
    """
    if isinstance(geom, str):
        geom = visual_model(mech)
    classifications = classifications or [None] * len(configurations)
    out = []
    for i, (q, c) in enumerate(zip(configurations, classifications, strict=True)):
        label = labels[i] if labels else describe(c)
        out.append(pose_scene(mech, np.asarray(q), f"{i:02d} {label}", c, geom=geom))
    return out


def describe(c: Classification | None) -> str:
    """A short label: ``regular``, ``actuator (degenerate)``, ``end-effector``..."""
    if c is None or not c.singular:
        return "regular"
    return " + ".join(type_labels(c))


def show(mechanism: Mechanism, configurations: Sequence[np.ndarray] | np.ndarray, *,
         classify: bool = True, generic: GenericRanks | None = None, vis=None,
         labels: Sequence[str] | None = None, package_dirs: Sequence[str | Path] = (),
         surfaces: Sequence[Mesh] = ()):
    """Draw configurations of ``mechanism`` in meshcat, with their singularity cues.

    From a notebook: ``vis = closedchain.viz.show(mech, [q]); vis.jupyter_cell()``.

    Args:
        mechanism: The mechanism.
        configurations: One configuration or a sequence of them (assembled).
        classify: Classify them (singularity colours, arrows, self-motion animation).
        generic: Generic ranks (measured if needed and not given).
        vis: An existing ``meshcat.Visualizer``; otherwise a new one, with its own server on
            127.0.0.1 (stopped when this process exits; ``vis.window.server_proc``).
        labels: Folder labels (default: the classification).
        package_dirs: More folders to look meshes up in (see
            :func:`~closedchain.viz.scene.mesh_search_dirs`).
        surfaces: A stack's singular surfaces (:func:`closedchain.viz.loft.loft`), drawn
            beside the configurations (:func:`surface_placement`).

    Returns:
        The meshcat Visualizer.
    """
    Q = np.atleast_2d(np.asarray(configurations, dtype=float))
    cls = None
    if classify:
        generic = generic or generic_ranks(mechanism)
        cls = classify_batch(mechanism, Q, generic)
    if vis is None:  # not meshcat.Visualizer(): its own server listens on every interface
        import atexit

        server = srv.start(srv.free_port(7000), any_port=True)
        atexit.register(server.stop)
        vis = connect(server.zmq_url)
        vis.window.server_proc = server.process  # where meshcat keeps its own server's
        print(f"meshcat viewer: {server.web_url}")
    render(vis, mechanism, pose_scenes(mechanism, list(Q), cls, labels,
                                       geom=visual_model(mechanism, package_dirs)), surfaces)
    return vis


def legend_html(poses: Sequence[PoseScene], extra: str = "") -> str:
    """A legend box (colour keys and the poses in the file), ``extra`` HTML at its end."""
    keys = ["actuated_joint", "loop", "end_effector_frame", "motion"]
    keys = sorted({p.kind for p in poses if p.kind}, key=list(COLORS).index) + keys
    rows = "".join(
        f'<div><span style="display:inline-block;width:12px;height:12px;margin-right:6px;'
        f'background:#{COLORS[k]:06x}"></span>{html.escape(LABELS.get(k, k))}</div>'
        for k in keys)
    items = "".join(f"<li>{html.escape(p.label)}</li>" for p in poses)
    return (
        '<div id="closedchain-legend" style="position:absolute;left:8px;top:8px;'
        "background:rgba(255,255,255,0.85);padding:6px 8px;font:11px sans-serif;"
        'border-radius:4px;max-width:34%;z-index:10">'
        f"<b>closedchain</b>{rows}<div style='margin-top:6px'>poses (toggle in the scene tree "
        f"under <i>closedchain</i>; the first is shown):</div><ol style='margin:2px 0 0 18px;"
        f"padding:0'>{items}</ol>{extra}</div>")


def connect(zmq_url: str):
    """A meshcat Visualizer talking to a running server (without meshcat's own print)."""
    import contextlib
    import io

    import meshcat

    with contextlib.redirect_stdout(io.StringIO()):
        return meshcat.Visualizer(zmq_url=zmq_url)


def _shown_path(path: Path, roots: Sequence[Path]) -> str:
    """``path`` relative to the innermost search folder holding it (about as a
    ``package://`` URI or a relative mesh path names it), else its file name: an export
    shows no absolute path."""
    shown = []
    for root in roots:
        try:
            shown.append(path.resolve().relative_to(root.resolve()).as_posix())
        except (ValueError, OSError):
            continue
    return min(shown, key=len) if shown else path.name


def embedded_files_html(mech: Mechanism, poses: Sequence[PoseScene],
                        package_dirs: Sequence[str | Path] = ()) -> str:
    """The record of the files an export embeds: a JSON list in a
    ``<script id="closedchain-embedded-files">`` element (always) and a collapsed list in
    the legend (when there are any)."""
    roots = mesh_search_dirs(mech, package_dirs)
    shown = [_shown_path(m, roots) for m in mesh_files(poses)]
    data = json.dumps({"mesh_files": shown}).replace("<", "\\u003c")
    out = f'<script type="application/json" id="closedchain-embedded-files">{data}</script>'
    if shown:
        items = "".join(f"<li>{html.escape(s)}</li>" for s in shown)
        out += (f'<details id="closedchain-embedded" style="margin-top:6px"><summary>embedded '
                f"mesh files ({len(shown)})</summary><ul style='margin:2px 0 0 18px;"
                f"padding:0'>{items}</ul></details>")
    return out


def export_html(mech: Mechanism, poses: Sequence[PoseScene], path: Path, *,
                package_dirs: Sequence[str | Path] = (), surfaces: Sequence[Mesh] = ()
                ) -> Path:
    """Write a self-contained static HTML file (opens offline, no server needed).

    The page holds meshcat's viewer, the scene (names from the spec and the URDF, and the
    mesh files of :func:`mesh_files`, nothing else from disk) and a legend; it records the
    mesh files it embedded (see :func:`embedded_files_html`).

    Args:
        mech: The mechanism.
        poses: What to draw.
        path: The HTML file to write (replaced atomically).
        package_dirs: The extra mesh search folders the poses were loaded with (only to
            show the embedded files by their package-relative names).
        surfaces: A stack's singular surfaces (:func:`closedchain.viz.loft.loft`), drawn
            beside the poses (see :func:`surface_placement`) and keyed in the legend.
    """
    server = srv.start(srv.free_port(7500), any_port=True)
    try:
        vis = connect(server.zmq_url)
        render(vis, mech, poses, surfaces)
        page = vis.static_html()
    finally:
        server.stop()
    page = page.replace("<title>MeshCat</title>",
                        f"<title>closedchain: {html.escape(mech.name)}</title>")
    extra = embedded_files_html(mech, poses, package_dirs)
    if surfaces:
        place = surface_placement(surfaces, scene_points(mech, poses), mech.length_scale)
        extra = surfaces_html(surfaces, place, surfaces[0].axes[2]) + extra
    legend = legend_html(poses, extra)
    page = page.replace("</body>", legend + "</body>", 1)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(page, encoding="utf-8")
    tmp.replace(path)
    return path
