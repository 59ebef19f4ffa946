"""PNG pictures of a scan (matplotlib, no display needed).

* ``cspace.png`` -- the C-space projected onto two or three joints (lecture Fig. 7.5 for the
  four-bar, the paper's Fig. 2 x1–x2–x5 view for the five-bar), singular sets coloured by type;
* ``actuator_space.png`` -- the image of the C-space in the actuated coordinates with the
  actuator singularities: what a designer uses to pick a singularity-free working region;
* ``workspace.png`` -- the outputs reached (or, with one output, the input–output curve) with
  the end-effector singularities;
* ``manipulability.png`` -- the manipulability volume (paper eq. 4) over the same picture.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib import rc_context
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure
from matplotlib.patches import Circle
from matplotlib.ticker import AutoLocator, FuncFormatter, NullLocator, ScalarFormatter

from ..holds import ee_poses
from ..mechanism import Mechanism
from ..scan.results import ScanResult
from ..scan.stack import SliceStack
from .style import hex_color, type_key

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
COVER_LINES: dict[str, Any] = dict(color="0.7", lw=0.6, alpha=0.8, zorder=1,
                                   label="C-space (traced cover curves)")
COVER_DOTS: dict[str, Any] = dict(s=2, color="0.7", alpha=0.6, linewidths=0, zorder=1,
                                  label="C-space (cover samples)")
DPI = 110
#: zlib level 3: 40 % less time encoding than the default 6, and no larger files here
PNG: dict[str, Any] = {"compress_level": 3}
#: Unhinted glyphs: a quarter less time drawing text (matplotlib 3.11 draws text glyph by
#: glyph, the largest part of a picture's time), and at this DPI no visible difference
RC: Any = {"text.hinting": "no_hinting"}


def agg_figure(width: float, height: float) -> Figure:
    """A figure drawn by Agg, outside pyplot (no global figure list to register it in and
    close it from)."""
    fig = Figure(figsize=(width, height))
    FigureCanvasAgg(fig)
    return fig


def new_sheet() -> Figure:
    """A figure with one 2-D axes to draw several pictures on, one after another (pass it as
    ``sheet=`` to the 2-D pictures): its axes, their ticks and the ticks' text are built
    once — about a quarter of a picture's time — and each picture starts from it emptied."""
    fig = agg_figure(7, 6)
    fig.add_subplot()
    return fig


def _axes_2d(fig: Figure | None, width: float, height: float) -> tuple[Figure, Any]:
    """A figure of the size given with one empty 2-D axes: ``fig`` (a :func:`new_sheet`)
    emptied, or a new figure."""
    if fig is None:
        fig = agg_figure(width, height)
        return fig, fig.add_subplot()
    fig.set_size_inches(width, height)
    (ax,) = fig.axes
    legend = ax.get_legend()
    for art in [*ax.lines, *ax.collections, *ax.patches, *([legend] if legend else [])]:
        art.remove()
    ax.ignore_existing_data_limits = True  # the next artist's data set the limits anew
    ax.set_autoscale_on(True)
    ax.set_aspect("auto")
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_locator(AutoLocator())
        axis.set_major_formatter(ScalarFormatter())
    return fig, ax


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
    """Polylines as one array, for one artist: each cut where a periodic coordinate wraps,
    the pieces separated by NaN rows (one ``plot`` per piece costs a Line2D each, and on 3-D
    axes a rescaling of all three axes each)."""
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


def _draw_cover(ax, result: ScanResult, X: np.ndarray, periodic: Sequence[bool]) -> None:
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


def _draw(ax, sets, periodic, three_d: bool) -> None:
    """The singular sets in their type's colour: one artist per type for its curves (one
    NaN-separated polyline), one for its points (○) and one for its curves that project to
    a point (✕); the legend names each type once."""
    groups: dict[tuple[str, str], list[np.ndarray]] = {}
    for key, X, is_point in sets:
        extent = np.ptp(X, axis=0).max() if len(X) else 0.0
        kind = "point" if is_point else "spot" if extent < 1e-6 else "curve"
        groups.setdefault((key, kind), []).append(X if kind == "curve" else X[:1])
    seen = set()
    for (key, kind), Xs in groups.items():
        st = dict(STYLE[key])
        label: str | None = st.pop("label")
        label = label if key not in seen else None
        seen.add(key)
        if kind == "curve":
            ax.plot(*_polyline(Xs, periodic).T, lw=2.2, zorder=4, label=label, **st)
        else:
            ax.scatter(*np.concatenate(Xs).T, marker="o" if kind == "point" else "X",
                       s=60 if kind == "point" else 110, edgecolors="k", zorder=5,
                       label=label, **st)


def _finish(fig, ax, title: str, path: Path) -> Path:
    # a fixed title position: the automatic one measures every tick label of the axes
    ax.set_title(title, fontsize=11, y=1.0, pad=6)
    handles, _ = ax.get_legend_handles_labels()
    flat = getattr(ax, "name", "") != "3d"
    if handles:
        # below the axes, hiding no data (loc="best" would test every data point against
        # every candidate box: seconds for a scan's thousands of samples), clear of the
        # x label
        where = dict(loc="upper center", bbox_to_anchor=(0.5, -0.11), ncol=2) if flat else \
            dict(loc="upper left", bbox_to_anchor=(0.0, 0.0), ncol=2)
        ax.legend(fontsize=8, markerscale=1.2, framealpha=0.85, **where)
    # fixed margins: tight_layout draws the figure once more to measure its text
    fig.subplots_adjust(left=0.12, right=0.97, bottom=0.24 if handles else 0.1, top=0.9)
    with rc_context(RC):
        fig.savefig(path, dpi=DPI, pil_kwargs=PNG)
    return path


def plot_cspace(mech: Mechanism, result: ScanResult, axes: Sequence[str], path: Path, *,
                sheet: Figure | None = None) -> Path:
    """The C-space projected onto ``axes`` (2 or 3 joint names; ``sheet``: draw a 2-D
    picture on that :func:`new_sheet`)."""
    idx = [mech.joint_names.index(a) for a in axes]
    periodic = [mech.joint(a).is_angle for a in axes]

    def cols(Q: np.ndarray) -> np.ndarray:
        return mech.coordinates(Q)[:, idx]

    three = len(axes) == 3
    ax: Any
    if three:
        fig = agg_figure(7, 6)
        ax = fig.add_subplot(projection="3d")
        ax.computed_zorder = False  # the zorders below: singular sets over the cover
    else:
        fig, ax = _axes_2d(sheet, 7, 6)
    _draw_cover(ax, result, cols(result.cover.q), periodic)
    _draw(ax, _singular_sets(mech, result, cols), periodic, three)
    ax.set_xlabel(f"{axes[0]} [{_unit(mech, axes[0])}]")
    ax.set_ylabel(f"{axes[1]} [{_unit(mech, axes[1])}]")
    if three:
        ax.set_zlabel(f"{axes[2]} [{_unit(mech, axes[2])}]")
    return _finish(fig, ax, f"{mech.name}: configuration space projected onto "
                            f"{'–'.join(axes)}\n({len(result.cover.q)} "
                            f"samples on {result.cover.branches} traced curves)", path)


def plot_actuator_space(mech: Mechanism, result: ScanResult, path: Path, *,
                        sheet: Figure | None = None) -> Path | None:
    """The image of the C-space in the actuated coordinates, with actuator singularities
    (``sheet``: draw on that :func:`new_sheet`)."""
    act = [j.name for j in mech.joints if j.actuated and j.nv == 1]
    if not act:
        return None
    idx = [mech.joint_names.index(a) for a in act[:2]]
    fig, ax = _axes_2d(sheet, 7, 6)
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
        _draw(ax, _singular_sets(mech, result, on_branch), [mech.joint(act[0]).is_angle, False],
              False)
        ax.set_yticks(range(result.cover.branches))
        ax.set_ylabel("traced C-space curve (assembly branch)")
        ax.set_xlabel(f"{act[0]} [{_unit(mech, act[0])}]")
        title = f"{mech.name}: actuator space ({act[0]}) reached by each branch"
    else:
        def cols(Q: np.ndarray) -> np.ndarray:
            return mech.coordinates(Q)[:, idx]
        _draw_cover(ax, result, cols(result.cover.q), [mech.joint(a).is_angle for a in act[:2]])
        sets = [s for s in _singular_sets(mech, result, cols)
                if s[0].startswith("actuator") or s[0] == "configuration_space"]
        _draw(ax, sets, [mech.joint(a).is_angle for a in act[:2]], False)
        ax.set_xlabel(f"{act[0]} [{_unit(mech, act[0])}]")
        ax.set_ylabel(f"{act[1]} [{_unit(mech, act[1])}]")
        title = (f"{mech.name}: image of the C-space in the actuated joints\n"
                 "(singularity-free working regions lie between the curves)")
    ax.set_aspect("auto")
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


def _label_outputs(ax, mech: Mechanism, labels: Sequence[str], periodic: Sequence[bool]) -> None:
    """Axis labels, and equal scales for two position outputs."""
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    if len(mech.outputs) >= 2 and not any(periodic):
        ax.set_aspect("equal", adjustable="datalim")


def _draw_disks(ax: Any, result: ScanResult, c: np.ndarray, *, labelled: bool) -> None:
    """A held slice's free disks about ``c``: ``free_radius`` filled, ``mode_free_radius``
    dashed (labelled for a legend on a slice's own plot, not in a grid of slices)."""
    colour = hex_color("free_region")
    if result.free_radius is not None:
        ax.add_patch(Circle((c[0], c[1]), result.free_radius, fill=True, alpha=0.15,
                            color=colour, zorder=1,
                            label=f"singularity-free disk, r = {result.free_radius:.3g} m"
                            if labelled else None))
    if result.mode_free_radius is not None:
        # (above the curves: on a Delta's slice every mode's curves crowd its edge)
        ax.add_patch(Circle((c[0], c[1]), result.mode_free_radius, fill=False,
                            lw=1.6, ls="--", color=colour, zorder=20,
                            label=f"free in the nominal's mode, r = "
                                  f"{result.mode_free_radius:.3g} m" if labelled else None))


def plot_workspace(mech: Mechanism, result: ScanResult, path: Path, *,
                   cover_xy: np.ndarray | None = None, sheet: Figure | None = None
                   ) -> Path | None:
    """Outputs reached, with end-effector singularities (``cover_xy``: the cover's
    coordinates in this picture, if already computed; ``sheet``: draw on that
    :func:`new_sheet`)."""
    if mech.ee_frame_id is None:
        return None
    cols, labels, periodic, what = _output_axes(mech)
    fig, ax = _axes_2d(sheet, 7, 6)
    _draw_cover(ax, result, cols(result.cover.q) if cover_xy is None else cover_xy, periodic)
    _draw(ax, _singular_sets(mech, result, cols), periodic, False)
    title = "with singular sets"
    if result.hold:
        title = "slice " + ", ".join(f"{h.name}={h.value:g}" for h in result.hold)
        c = cols(np.asarray(result.nominal)[None])[0]
        ax.scatter([c[0]], [c[1]], marker="+", s=120, color="k", zorder=6,
                   label="nominal pose")
        _draw_disks(ax, result, c, labelled=True)
    _label_outputs(ax, mech, labels, periodic)
    ee = mech.spec.end_effector
    assert ee is not None  # _output_axes returned axes
    return _finish(fig, ax, f"{mech.name}: {what} of {ee.frame} {title}", path)


def plot_manipulability(mech: Mechanism, result: ScanResult, path: Path, *,
                        cover_xy: np.ndarray | None = None, sheet: Figure | None = None
                        ) -> Path | None:
    """Manipulability volume (paper eq. 4, nondimensional) over the output picture
    (``cover_xy``: the cover's coordinates in this picture, if already computed; ``sheet``:
    draw on that :func:`new_sheet`, which is left with its one axes)."""
    vol = result.cover.sigma.get("manipulability")
    if vol is None or mech.ee_frame_id is None:
        return None
    cols, labels, periodic, what = _output_axes(mech)
    X = cols(result.cover.q) if cover_xy is None else cover_xy
    ok = np.isfinite(vol) & (vol > 0)
    fig, ax = _axes_2d(sheet, 7.5, 6)
    cb = None
    if ok.any():
        sc = ax.scatter(X[ok, 0], X[ok, 1], c=vol[ok], s=6, cmap="viridis",
                        norm=LogNorm(vmin=max(vol[ok].min(), vol[ok].max() * 1e-4),
                                     vmax=vol[ok].max()), linewidths=0)
        cb = fig.colorbar(sc, ax=ax, label="manipulability volume (λ₁⋯λₙ)^½ [nondimensional]")
        # decades labelled 0.01 … 100 in plain text: no mathtext 10^k labels to typeset and
        # no minor ticks to build
        cb.ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        cb.ax.yaxis.set_minor_locator(NullLocator())
    if (~ok).any():
        ax.scatter(X[~ok, 0], X[~ok, 1], s=6, color="k", label="undefined (actuator singular)")
    _label_outputs(ax, mech, labels, periodic)
    _finish(fig, ax, f"{mech.name}: manipulability over the {what}\n"
                     "(→ 0 at end-effector, → ∞ at actuator singularities)", path)
    if cb is not None and sheet is not None:
        cb.remove()  # gives the axes back their room
    return path


#: The pictures of :func:`plot_all` in groups that can be drawn apart (each on its own
#: sheet, e.g. in two processes: :mod:`closedchain.viz.painter`), about equal work each.
PICTURE_GROUPS: tuple[tuple[str, ...], ...] = (("cspace", "actuator_space"),
                                               ("workspace", "manipulability"))


def plot_group(mech: Mechanism, result: ScanResult, out: Path, axes: Sequence[str] | None,
               names: Sequence[str]) -> list[Path]:
    """Write the pictures ``names`` (of :data:`PICTURE_GROUPS`) that apply; returns the
    files written."""
    axes = list(axes) if axes else default_axes(mech, result.mobility)
    # the cover's outputs once for both output pictures (a pose per sample), and the 2-D
    # pictures on one sheet
    xy = _output_axes(mech)[0](result.cover.q) if mech.ee_frame_id is not None and {
        "workspace", "manipulability"} & set(names) else None
    flat = new_sheet()
    draw = {
        "cspace": lambda: plot_cspace(mech, result, axes, out / "cspace.png", sheet=flat),
        "actuator_space": lambda: plot_actuator_space(mech, result, out / "actuator_space.png",
                                                      sheet=flat),
        "workspace": lambda: plot_workspace(mech, result, out / "workspace.png", cover_xy=xy,
                                            sheet=flat),
        "manipulability": lambda: plot_manipulability(mech, result, out / "manipulability.png",
                                                      cover_xy=xy, sheet=flat)}
    files = [draw[n]() for n in names]
    return [f for f in files if f is not None]


def plot_parts(mech: Mechanism, result: ScanResult, out: Path,
               axes: Sequence[str] | None = None) -> list[Callable[[], list[Path]]]:
    """The pictures of :func:`plot_all` as one call per group of :data:`PICTURE_GROUPS`
    (independent: drawn in turn, or side by side by :class:`closedchain.viz.painter.
    Painter`), each returning the files it wrote."""
    return [functools.partial(plot_group, mech, result, out, axes, names)
            for names in PICTURE_GROUPS]


def plot_all(mech: Mechanism, result: ScanResult, out: Path, axes: Sequence[str] | None = None
             ) -> list[Path]:
    """Write every picture that applies; returns the files written."""
    return [f for part in plot_parts(mech, result, out, axes) for f in part()]


def plot_stack(mech: Mechanism, stack: SliceStack, out: Path) -> list[Path]:
    """A stack of slices: ``stack.png``, the singular sets of every slice in the output
    picture's coordinates stacked along the sliced coordinate (3-D), and ``slices.png``, a
    grid of up to 12 slices with their singularity-free disks."""
    if mech.ee_frame_id is None:
        return []
    cols, labels, periodic, _ = _output_axes(mech)
    name = stack.axis.name
    unit = "rad" if name in ("roll", "pitch", "yaw") or (
        name in mech.joint_names and mech.joint(name).is_angle) else "m"
    done = [(v, s) for v, s in zip(stack.axis.values(), stack.slices, strict=True)
            if not isinstance(s, str)]
    fig = agg_figure(8, 6.5)
    ax: Any = fig.add_subplot(projection="3d")
    seen: set[str] = set()
    for v, s in done:
        for key, X, is_point in _singular_sets(mech, s, cols):
            st = dict(STYLE[key])
            label = st.pop("label")
            label = label if key not in seen else None
            seen.add(key)
            Z = np.full(len(X), v)
            if is_point or len(X) < 2:
                ax.scatter(X[:, 0], X[:, 1], Z, s=18, label=label, **st)
            else:
                P = _polyline([X], periodic)
                ax.plot(P[:, 0], P[:, 1], np.full(len(P), v), lw=1.4, label=label, **st)
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    ax.set_zlabel(f"{name} [{unit}]")
    fr, fm = stack.free_radius, stack.mode_free_radius
    radii = ", ".join([*([f"smallest free radius {fr:.3g} m"] if fr is not None else []),
                       *([f"in the nominal's mode {fm:.3g} m"] if fm is not None else [])])
    files = [_finish(fig, ax, f"{mech.name}: singular sets of {len(done)} slices along {name}"
                     + (f"\n({radii})" if radii else ""), out / "stack.png")]
    shown = done[:: max(1, math.ceil(len(done) / 12))][:12]
    if shown:
        n = len(shown)
        ncol = min(4, n)
        nrow = math.ceil(n / ncol)
        fig = agg_figure(3.2 * ncol, 3.0 * nrow)
        axs = fig.subplots(nrow, ncol, squeeze=False)
        for a in axs.flat[n:]:
            a.axis("off")
        for a, (v, s) in zip(axs.flat, shown, strict=False):
            _draw(a, _singular_sets(mech, s, cols), periodic, False)
            c = cols(np.asarray(s.nominal)[None])[0]
            a.scatter([c[0]], [c[1]], marker="+", s=60, color="k")
            _draw_disks(a, s, c, labelled=False)
            a.set_title(f"{name} = {v:.3g}", fontsize=9)
            a.set_aspect("equal", adjustable="datalim")
            a.tick_params(labelsize=7)
        fig.suptitle(f"{mech.name}: slices along {name} ({labels[0]}, {labels[1]})",
                     fontsize=11)
        with rc_context(RC):
            fig.tight_layout()
            fig.savefig(out / "slices.png", dpi=100, pil_kwargs=PNG)
        files.append(out / "slices.png")
    return files
