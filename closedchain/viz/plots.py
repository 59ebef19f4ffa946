"""SVG pictures of a scan (:mod:`closedchain.viz.svg`: written as text, no plotting library).

* ``cspace.svg`` -- the C-space projected onto two or three joints (lecture Fig. 7.5 for the
  four-bar, the paper's Fig. 2 x1–x2–x5 view for the five-bar), singular sets coloured by type;
* ``actuator_space.svg`` -- the image of the C-space in the actuated coordinates with the
  actuator singularities: what a designer uses to pick a singularity-free working region;
* ``workspace.svg`` -- the outputs reached (or, with one output, the input–output curve) with
  the end-effector singularities;
* ``manipulability.svg`` -- the manipulability volume (paper eq. 4) over the same picture.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..holds import ee_poses
from ..mechanism import Mechanism
from ..scan.results import ScanResult
from ..scan.stack import SliceStack
from .style import hex_color, type_key
from .svg import Axes, Axes3D, Figure, grey

_LABELS = {
    "configuration_space": "configuration-space",
    "actuator/nondegenerate": "actuator (nondegenerate)",
    "actuator/degenerate": "actuator (degenerate: self-motion)",
    "actuator": "actuator",
    "end_effector": "end-effector",
}
STYLE: dict[str, dict[str, Any]] = {k: {"color": hex_color(k), "label": v}
                                    for k, v in _LABELS.items()}
#: The cover: its traced curves as thin lines (samples are ordered along them), and samples
#: that are not on a traced curve (``sampling`` covers, mobility ≥ 3) as dots.
COVER_LINES: dict[str, Any] = dict(color=grey(0.7), lw=0.6, alpha=0.8, zorder=1,
                                   label="C-space (traced cover curves)")
COVER_DOTS: dict[str, Any] = dict(r=1.2, color=grey(0.7), alpha=0.6, zorder=1,
                                  label="C-space (cover samples)")
#: A picture's size [px].
SIZE = (770, 660)
#: The plot area of a 2-D picture (left, bottom, right, top: fractions of the picture).
RECT = (0.12, 0.1, 0.97, 0.9)
RECT_LEGEND = (0.12, 0.24, 0.97, 0.9)


def default_axes(mech: Mechanism, mobility: int) -> list[str]:
    """Two joints for mobility 1 (actuated, last passive), three otherwise (a1, p1, a2)."""
    act = [j.name for j in mech.joints if j.actuated and j.nv == 1]
    pas = [j.name for j in mech.joints if not j.actuated and j.nv == 1]
    if mobility == 1:
        axes = (act[:1] + pas[-1:]) if act and pas else (act + pas)[:2]
    else:
        axes = (act[:1] + pas[:1] + act[1:2]) if len(act) >= 2 and pas else (act + pas)[:3]
    return axes


def _unit(mech: Mechanism, name: str) -> str:
    return "rad" if mech.joint(name).is_angle else "m"


def _cuts(X: np.ndarray, periodic: Sequence[bool]) -> np.ndarray:
    """Indices where a polyline jumps across a periodic coordinate's wrap."""
    jump = np.zeros(max(len(X) - 1, 0), dtype=bool)
    for c, per in enumerate(periodic):
        if per:
            jump |= np.abs(np.diff(X[:, c])) > math.pi
    return np.nonzero(jump)[0] + 1


def _polyline(parts: Sequence[np.ndarray], periodic: Sequence[bool]) -> np.ndarray:
    """Polylines as one array, for one mark (one SVG path): each cut where a periodic
    coordinate wraps, the pieces separated by NaN rows."""
    rows = []
    for X in parts:
        rows.append(np.insert(X.astype(float), _cuts(X, periodic), np.nan, axis=0))
        rows.append(np.full((1, X.shape[1]), np.nan))
    return np.concatenate(rows[:-1]) if rows else np.zeros((0, 2))


def _cover_parts(result: ScanResult, X: np.ndarray) -> tuple[list[np.ndarray], np.ndarray]:
    """The cover in plot coordinates ``X`` (a row per sample): its traced curves in order
    (a closed curve back to its start), and the samples alone on their curve."""
    curve = np.asarray(result.cover.curve)
    if not len(curve):
        return [], X
    order = np.argsort(curve, kind="stable")
    X, curve = X[order], curve[order]
    starts = np.flatnonzero(np.r_[True, curve[1:] != curve[:-1]])
    parts, alone = [], []
    for s, e in zip(starts, [*starts[1:], len(curve)], strict=True):
        if e - s == 1:
            alone.append(s)
        elif result.cover.closed.get(int(curve[s]), False):
            parts.append(np.vstack([X[s:e], X[s:s + 1]]))
        else:
            parts.append(X[s:e])
    return parts, X[alone]


def _draw_cover(ax: Axes | Axes3D, result: ScanResult, X: np.ndarray,
                periodic: Sequence[bool]) -> None:
    """The cover: one line through its traced curves, dots for samples alone."""
    parts, alone = _cover_parts(result, X)
    if parts:
        # a few curves (mobility 1: they are the C-space) bolder than a mesh of slices
        lw = COVER_LINES["lw"] * (2 if len(parts) <= 8 else 1)
        ax.plot(*_polyline(parts, periodic).T, **{**COVER_LINES, "lw": lw})
    if len(alone):
        ax.scatter(*alone.T, **COVER_DOTS)


def _singular_sets(mech: Mechanism, result: ScanResult, cols):
    """(style key, coordinates, is_point) for every singular branch and point."""
    out = []
    for b in result.singular_branches:
        out.append((type_key(b.types, b.actuator_singularity, b.traced), cols(b.q), False))
    for p in result.singular_points:
        c = p.classification
        q = mech.q_from_values(c.q, "plot")
        out.append((type_key(c.types, c.actuator_singularity), cols(q[None]), True))
    return out


def _styled(key: str, seen: set[str]) -> dict[str, Any]:
    """The style of type ``key`` with its legend label the first time it is drawn (``seen``:
    the keys labelled already; updated), ``None`` after."""
    st = dict(STYLE[key])
    if key in seen:
        st["label"] = None
    seen.add(key)
    return st


def _draw(ax: Axes | Axes3D, sets, periodic) -> None:
    """The singular sets in their type's colour: one mark per type for its curves (one
    NaN-separated polyline), one for its points (○) and one for its curves that project to
    a point (✕); the legend names each type once."""
    groups: dict[tuple[str, str], list[np.ndarray]] = {}
    for key, X, is_point in sets:
        extent = np.ptp(X, axis=0).max() if len(X) else 0.0
        kind = "point" if is_point else "spot" if extent < 1e-6 else "curve"
        groups.setdefault((key, kind), []).append(X if kind == "curve" else X[:1])
    seen: set[str] = set()
    for (key, kind), Xs in groups.items():
        st = _styled(key, seen)
        if kind == "curve":
            ax.plot(*_polyline(Xs, periodic).T, lw=3.2, zorder=4, **st)
        else:
            ax.scatter(*np.concatenate(Xs).T, marker="o" if kind == "point" else "x",
                       r=5.5 if kind == "point" else 7.5, edge="black", zorder=5, **st)


def _picture(three_d: bool = False, size: tuple[float, float] = SIZE
             ) -> tuple[Figure, Any]:
    """A figure of ``size`` [px] with one axes (3-D with ``three_d``)."""
    fig = Figure(*size)
    return fig, (fig.add_axes3d() if three_d else fig.add_axes(RECT))


def _finish(fig: Figure, ax: Axes | Axes3D, title: str, path: Path) -> Path:
    """Title, a legend below the axes (when anything is labelled), and the file."""
    ax.title = title
    if ax.entries():
        ax.legend("below")
        if isinstance(ax, Axes):
            ax.rect = (ax.rect[0], RECT_LEGEND[1], ax.rect[2], ax.rect[3])
        else:
            ax.rect = (ax.rect[0], 0.22, ax.rect[2], ax.rect[3])
    return fig.save(path)


def plot_cspace(mech: Mechanism, result: ScanResult, axes: Sequence[str], path: Path
                ) -> Path:
    """The C-space projected onto ``axes`` (2 or 3 joint names)."""
    idx = [mech.joint_names.index(a) for a in axes]
    periodic = [mech.joint(a).is_angle for a in axes]

    def cols(Q: np.ndarray) -> np.ndarray:
        return mech.coordinates(Q)[:, idx]

    fig, ax = _picture(three_d=len(axes) == 3)
    _draw_cover(ax, result, cols(result.cover.q), periodic)
    _draw(ax, _singular_sets(mech, result, cols), periodic)
    labels = [f"{a} [{_unit(mech, a)}]" for a in axes]
    if isinstance(ax, Axes3D):
        ax.labels = (labels[0], labels[1], labels[2])
    else:
        ax.xlabel, ax.ylabel = labels
    return _finish(fig, ax, f"{mech.name}: configuration space projected onto "
                            f"{'–'.join(axes)}\n({len(result.cover.q)} "
                            f"samples on {result.cover.branches} traced curves)", path)


def plot_actuator_space(mech: Mechanism, result: ScanResult, path: Path) -> Path | None:
    """The image of the C-space in the actuated coordinates, with actuator singularities."""
    act = [j.name for j in mech.joints if j.actuated and j.nv == 1]
    if not act:
        return None
    idx = [mech.joint_names.index(a) for a in act[:2]]
    fig, ax = _picture()
    if len(act) == 1:
        # one actuator: each traced curve covers an interval of it; show them as strips
        X = mech.coordinates(result.cover.q)[:, idx[0]]
        _draw_cover(ax, result, np.column_stack([X, result.cover.curve]),
                    [mech.joint(act[0]).is_angle, False])

        def on_branch(Q: np.ndarray) -> np.ndarray:
            # each singular configuration sits on the traced curve nearest to it
            ids = [result.cover.curve[int(np.argmin(mech.distances(q, result.cover.q)))]
                   for q in Q]
            return np.column_stack([mech.coordinates(Q)[:, idx[0]], ids])
        _draw(ax, _singular_sets(mech, result, on_branch), [mech.joint(act[0]).is_angle, False])
        n = result.cover.branches
        ax.yticks = ([float(i) for i in range(n)], [str(i) for i in range(n)])
        ax.ylabel = "traced C-space curve (assembly branch)"
        ax.xlabel = f"{act[0]} [{_unit(mech, act[0])}]"
        title = f"{mech.name}: actuator space ({act[0]}) reached by each branch"
    else:
        def cols(Q: np.ndarray) -> np.ndarray:
            return mech.coordinates(Q)[:, idx]
        _draw_cover(ax, result, cols(result.cover.q), [mech.joint(a).is_angle for a in act[:2]])
        sets = [s for s in _singular_sets(mech, result, cols)
                if s[0].startswith("actuator") or s[0] == "configuration_space"]
        _draw(ax, sets, [mech.joint(a).is_angle for a in act[:2]])
        ax.xlabel = f"{act[0]} [{_unit(mech, act[0])}]"
        ax.ylabel = f"{act[1]} [{_unit(mech, act[1])}]"
        title = (f"{mech.name}: image of the C-space in the actuated joints\n"
                 "(singularity-free working regions lie between the curves)")
    return _finish(fig, ax, title, path)


def output_coordinates(mech: Mechanism, Q: np.ndarray) -> np.ndarray:
    """The end effector's outputs as coordinates: position [m] for x y z, and the frame's
    roll / pitch / yaw [rad] (ZYX) for rx ry rz."""
    cols = ["x", "y", "z", "rx", "ry", "rz"]
    out = ee_poses(mech, Q)[:, [cols.index(o) for o in mech.outputs]]
    return out


def _output_axes(mech: Mechanism):
    """(column function, labels, periodic flags) for the workspace pictures."""
    act = [j.name for j in mech.joints if j.actuated and j.nv == 1]
    unit = {"x": "m", "y": "m", "z": "m", "rx": "rad", "ry": "rad", "rz": "rad"}
    if len(mech.outputs) == 1 and act:
        a = mech.joint_names.index(act[0])

        def cols(Q: np.ndarray) -> np.ndarray:
            return np.column_stack([mech.coordinates(Q)[:, a], output_coordinates(mech, Q)])
        labels = [f"{act[0]} [{_unit(mech, act[0])}] (input)",
                  f"output {mech.outputs[0]} [{unit[mech.outputs[0]]}]"]
        periodic = [mech.joint(act[0]).is_angle, mech.outputs[0].startswith("r")]
        return cols, labels, periodic, "input–output curve"

    def cols2(Q: np.ndarray) -> np.ndarray:
        return output_coordinates(mech, Q)[:, :2]
    outs = mech.outputs[:2]
    return (cols2, [f"{o} [{unit[o]}]" for o in outs], [o.startswith("r") for o in outs],
            "output workspace")


def _label_outputs(ax: Axes, mech: Mechanism, labels: Sequence[str],
                   periodic: Sequence[bool]) -> None:
    """Axis labels, and equal scales for two position outputs."""
    ax.xlabel, ax.ylabel = labels[0], labels[1]
    if len(mech.outputs) >= 2 and not any(periodic):
        ax.equal = True


def _draw_disks(ax: Axes, result: ScanResult, c: np.ndarray, *, labelled: bool) -> None:
    """A held slice's free disks about ``c``: ``free_radius`` filled, ``mode_free_radius``
    dashed (labelled for a legend on a slice's own plot, not in a grid of slices)."""
    colour = hex_color("free_region")
    if result.free_radius is not None:
        ax.disk(c[0], c[1], result.free_radius, color=colour, fill=True, alpha=0.15,
                zorder=1, label=f"singularity-free disk, r = {result.free_radius:.3g} m"
                if labelled else None)
    if result.mode_free_radius is not None:
        # (above the curves: on a Delta's slice every mode's curves crowd its edge)
        ax.disk(c[0], c[1], result.mode_free_radius, color=colour, fill=False, lw=2.4,
                dash="8 5", zorder=20, label=f"free in the nominal's mode, r = "
                f"{result.mode_free_radius:.3g} m" if labelled else None)


def plot_workspace(mech: Mechanism, result: ScanResult, path: Path, *,
                   cover_xy: np.ndarray | None = None) -> Path | None:
    """Outputs reached, with end-effector singularities (``cover_xy``: the cover's
    coordinates in this picture, if already computed)."""
    if mech.ee_frame_id is None:
        return None
    cols, labels, periodic, what = _output_axes(mech)
    fig, ax = _picture()
    _draw_cover(ax, result, cols(result.cover.q) if cover_xy is None else cover_xy, periodic)
    _draw(ax, _singular_sets(mech, result, cols), periodic)
    title = "with singular sets"
    if result.hold:
        title = "slice " + ", ".join(f"{h.name}={h.value:g}" for h in result.hold)
        c = cols(np.asarray(result.nominal)[None])[0]
        ax.scatter([c[0]], [c[1]], marker="+", r=8.0, color="#000000", zorder=6,
                   label="nominal pose")
        _draw_disks(ax, result, c, labelled=True)
    _label_outputs(ax, mech, labels, periodic)
    ee = mech.spec.end_effector
    assert ee is not None  # _output_axes returned axes
    return _finish(fig, ax, f"{mech.name}: {what} of {ee.frame} {title}", path)


def plot_manipulability(mech: Mechanism, result: ScanResult, path: Path, *,
                        cover_xy: np.ndarray | None = None) -> Path | None:
    """Manipulability volume (paper eq. 4, nondimensional) over the output picture
    (``cover_xy``: the cover's coordinates in this picture, if already computed)."""
    vol = result.cover.sigma.get("manipulability")
    if vol is None or mech.ee_frame_id is None:
        return None
    cols, labels, periodic, what = _output_axes(mech)
    X = cols(result.cover.q) if cover_xy is None else cover_xy
    ok = np.isfinite(vol) & (vol > 0)
    fig, ax = _picture(size=(825, 660))
    if ok.any():
        hi = float(vol[ok].max())
        lo = max(float(vol[ok].min()), hi * 1e-4)
        ax.scatter_values(X[ok, 0], X[ok, 1], vol[ok], lo=lo, hi=hi, log=hi > lo, r=1.9)
        ax.colorbar(lo, hi, log=hi > lo,
                    label="manipulability volume (λ₁⋯λₙ)^½ [nondimensional]")
    if (~ok).any():
        ax.scatter(X[~ok, 0], X[~ok, 1], r=2.5, color="#000000",
                   label="undefined (actuator singular)")
    _label_outputs(ax, mech, labels, periodic)
    return _finish(fig, ax, f"{mech.name}: manipulability over the {what}\n"
                            "(→ 0 at end-effector, → ∞ at actuator singularities)", path)


def plot_all(mech: Mechanism, result: ScanResult, out: Path, axes: Sequence[str] | None = None
             ) -> list[Path]:
    """Write every picture that applies; returns the files written."""
    axes = list(axes) if axes else default_axes(mech, result.mobility)
    # the cover's outputs once for both output pictures (a pose per sample)
    xy = _output_axes(mech)[0](result.cover.q) if mech.ee_frame_id is not None else None
    files = [plot_cspace(mech, result, axes, out / "cspace.svg"),
             plot_actuator_space(mech, result, out / "actuator_space.svg"),
             plot_workspace(mech, result, out / "workspace.svg", cover_xy=xy),
             plot_manipulability(mech, result, out / "manipulability.svg", cover_xy=xy)]
    return [f for f in files if f is not None]


def plot_stack(mech: Mechanism, stack: SliceStack, out: Path) -> list[Path]:
    """A stack of slices: ``stack.svg``, the singular sets of every slice in the output
    picture's coordinates stacked along the sliced coordinate (3-D), and ``slices.svg``, a
    grid of up to 12 slices with their singularity-free disks."""
    if mech.ee_frame_id is None:
        return []
    cols, labels, periodic, _ = _output_axes(mech)
    name = stack.axis.name
    unit = "rad" if name in ("roll", "pitch", "yaw") or (
        name in mech.joint_names and mech.joint(name).is_angle) else "m"
    done = [(v, s) for v, s in zip(stack.axis.values(), stack.slices, strict=True)
            if not isinstance(s, str)]
    fig, ax = _picture(three_d=True, size=(880, 715))
    seen: set[str] = set()
    for v, s in done:
        for key, X, is_point in _singular_sets(mech, s, cols):
            st = _styled(key, seen)
            if is_point or len(X) < 2:
                ax.scatter(X[:, 0], X[:, 1], np.full(len(X), v), r=3.0, **st)
            else:
                P = _polyline([X], periodic)
                ax.plot(P[:, 0], P[:, 1], np.full(len(P), v), lw=2.0, **st)
    ax.labels = (labels[0], labels[1], f"{name} [{unit}]")
    fr, fm = stack.free_radius, stack.mode_free_radius
    radii = ", ".join([*([f"smallest free radius {fr:.3g} m"] if fr is not None else []),
                       *([f"in the nominal's mode {fm:.3g} m"] if fm is not None else [])])
    files = [_finish(fig, ax, f"{mech.name}: singular sets of {len(done)} slices along {name}"
                     + (f"\n({radii})" if radii else ""), out / "stack.svg")]
    shown = done[:: max(1, math.ceil(len(done) / 12))][:12]
    if shown:
        n = len(shown)
        ncol = min(4, n)
        nrow = math.ceil(n / ncol)
        grid = Figure(320 * ncol, 300 * nrow + 40)
        top = 1 - 40 / grid.height
        axs = grid.grid(nrow, ncol, top=top)
        for a in axs[n:]:
            a.visible = False
        for a, (v, s) in zip(axs, shown, strict=False):
            _draw(a, _singular_sets(mech, s, cols), periodic)
            c = cols(np.asarray(s.nominal)[None])[0]
            a.scatter([c[0]], [c[1]], marker="+", r=6.0, color="#000000", zorder=6)
            _draw_disks(a, s, c, labelled=False)
            a.title = f"{name} = {v:.3g}"
            a.equal = True
        grid.suptitle = f"{mech.name}: slices along {name} ({labels[0]}, {labels[1]})"
        files.append(grid.save(out / "slices.svg"))
    return files
