"""Pictures of a sweep (SVG, :mod:`closedchain.viz.svg`): a heat map of each metric over two
swept parameters, and a parallel-coordinates view for more."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .svg import Figure, categorical, grey, hex_of, viridis


def _numeric(records: list[dict[str, Any]], key: str) -> np.ndarray:
    return np.array([r["metrics"].get(key) if isinstance(r["metrics"].get(key), int | float)
                     and not isinstance(r["metrics"].get(key), bool) else np.nan
                     for r in records], dtype=float)


HEADLINE = ("free_fraction", "manipulability_mean", "manipulability_min", "singular_sets")


def plot_sweep(records: list[dict[str, Any]], out: Path, metric: str,
               names: list[str]) -> list[Path]:
    """Write the sweep pictures into ``out``; returns the files."""
    files: list[Path] = []
    if not records:
        return files
    present = {k for r in records for k, v in r["metrics"].items()
               if isinstance(v, int | float) and not isinstance(v, bool)}
    metrics = [k for k in dict.fromkeys([metric, *HEADLINE]) if k in present]
    if len(names) == 2:
        xs = sorted({r["params"][names[0]] for r in records})
        ys = sorted({r["params"][names[1]] for r in records})
        if len(xs) * len(ys) == len(records):  # a full grid
            cats = sorted({str(r["metrics"].get("grashof")) for r in records})
            for key in [*metrics, *(["grashof"] if cats != ["None"] else [])]:
                files.append(_heatmap(records, out, key, metric, names, xs, ys, cats))
    if len(names) >= 2:
        files.append(_parallel(records, out, metric, names))
    return files


def _heatmap(records: list[dict[str, Any]], out: Path, key: str, metric: str,
             names: list[str], xs: list[float], ys: list[float], cats: list[str]) -> Path:
    """``heatmap_<key>.svg``: ``key`` over the grid of the two parameters (a category per
    colour for ``grashof``, else viridis with a colour bar)."""
    fig = Figure(650, 500)
    ax = fig.add_axes((0.13, 0.12, 0.97, 0.9))
    Z = np.full((len(ys), len(xs)), np.nan)
    vals = None if key == "grashof" else _numeric(records, key)
    for n, r in enumerate(records):
        i, j = ys.index(r["params"][names[1]]), xs.index(r["params"][names[0]])
        Z[i, j] = cats.index(str(r["metrics"].get("grashof"))) if vals is None else vals[n]
    if vals is None:
        colors = [[None if not np.isfinite(v) else categorical(int(v)) for v in row]
                  for row in Z]
        ax.cells(Z, _extent(xs, ys), colors)
        for k, c in enumerate(cats):  # one legend entry a category
            ax.key(c, categorical(k))
        ax.legend("upper right")
    else:
        ok = np.isfinite(Z)
        lo, hi = (float(Z[ok].min()), float(Z[ok].max())) if ok.any() else (0.0, 1.0)
        t = (Z - lo) / ((hi - lo) or 1.0)
        colors = [[None if not np.isfinite(v) else hex_of(viridis(v)) for v in row]
                  for row in t]
        ax.cells(Z, _extent(xs, ys), colors)
        ax.colorbar(lo, hi, label=key)
    ax.xlabel, ax.ylabel = f"{names[0]} [m]", f"{names[1]} [m]"
    ax.title = f"{key} over {names[0]} × {names[1]}" + (
        " (ranking metric)" if key == metric else "")
    return fig.save(out / f"heatmap_{key}.svg")


def _parallel(records: list[dict[str, Any]], out: Path, metric: str, names: list[str]
              ) -> Path:
    """``parallel_coordinates.svg``: each design a line across its parameters (each scaled
    to its range), coloured by ``metric``."""
    vals = _numeric(records, metric)
    P = np.array([[r["params"][n] for n in names] for r in records], dtype=float)
    span = np.ptp(P, axis=0)
    Pn = (P - P.min(axis=0)) / np.where(span > 0, span, 1)
    fig = Figure(max(600, 160 * len(names)), 450)
    ax = fig.add_axes((0.1, 0.12, 0.97, 0.9))
    ok = np.isfinite(vals)
    vmin, vmax = (float(np.nanmin(vals)), float(np.nanmax(vals))) if ok.any() else (0.0, 1.0)
    x = np.arange(len(names), dtype=float)
    for row, v in zip(Pn, vals, strict=True):
        c = grey(0.8) if not np.isfinite(v) else hex_of(viridis((v - vmin) / (vmax - vmin
                                                                              or 1)))
        ax.plot(x, row, color=c, alpha=0.7, lw=1.5)
    ax.xticks = (x.tolist(), list(names))
    ax.ylabel = "parameter (scaled to its range)"
    ax.colorbar(vmin, vmax, label=metric)
    ax.title = f"designs, coloured by {metric} (grey: failed or undefined)"
    return fig.save(out / "parallel_coordinates.svg")


def _extent(xs: list[float], ys: list[float]) -> tuple[float, float, float, float]:
    dx = (xs[-1] - xs[0]) / max(len(xs) - 1, 1) / 2 or 0.5
    dy = (ys[-1] - ys[0]) / max(len(ys) - 1, 1) / 2 or 0.5
    return (xs[0] - dx, xs[-1] + dx, ys[0] - dy, ys[-1] + dy)
