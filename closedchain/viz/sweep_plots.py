"""Pictures of a sweep: a heatmap of each metric over two swept parameters, and a
parallel-coordinates view for more (Agg figures outside pyplot: no global figure list)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib import colormaps
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.patches import Rectangle

from .plots import agg_figure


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
                fig = agg_figure(6.5, 5)
                ax = fig.add_subplot()
                if key == "grashof":
                    Z = np.full((len(ys), len(xs)), np.nan)
                    for r in records:
                        Z[ys.index(r["params"][names[1]]), xs.index(r["params"][names[0]])] = \
                            cats.index(str(r["metrics"].get("grashof")))
                    im = ax.imshow(Z, origin="lower", aspect="auto", cmap="tab10",
                                   vmin=0, vmax=9, extent=_extent(xs, ys))
                    handles = [Rectangle((0, 0), 1, 1, color=colormaps["tab10"](i))
                               for i in range(len(cats))]
                    ax.legend(handles, cats, fontsize=8, loc="upper right")
                else:
                    Z = np.full((len(ys), len(xs)), np.nan)
                    vals = _numeric(records, key)
                    for r, v in zip(records, vals, strict=True):
                        Z[ys.index(r["params"][names[1]]), xs.index(r["params"][names[0]])] = v
                    im = ax.imshow(Z, origin="lower", aspect="auto", cmap="viridis",
                                   extent=_extent(xs, ys))
                    fig.colorbar(im, ax=ax, label=key)
                ax.set_xlabel(f"{names[0]} [m]")
                ax.set_ylabel(f"{names[1]} [m]")
                ax.set_title(f"{key} over {names[0]} × {names[1]}"
                             + (" (ranking metric)" if key == metric else ""))
                fig.tight_layout()
                path = out / f"heatmap_{key}.png"
                fig.savefig(path, dpi=100)
                files.append(path)
    if len(names) >= 2:
        vals = _numeric(records, metric)
        P = np.array([[r["params"][n] for n in names] for r in records], dtype=float)
        span = np.ptp(P, axis=0)
        Pn = (P - P.min(axis=0)) / np.where(span > 0, span, 1)
        fig = agg_figure(max(6, 1.6 * len(names)), 4.5)
        ax = fig.add_subplot()
        ok = np.isfinite(vals)
        cmap = colormaps["viridis"]
        vmin, vmax = (np.nanmin(vals), np.nanmax(vals)) if ok.any() else (0, 1)
        for row, v in zip(Pn, vals, strict=True):
            c = "0.8" if not np.isfinite(v) else cmap((v - vmin) / (vmax - vmin or 1))
            ax.plot(range(len(names)), row, color=c, alpha=0.7, lw=1)
        ax.set_xticks(range(len(names)), names)
        ax.set_ylabel("parameter (scaled to its range)")
        sm = ScalarMappable(cmap=cmap, norm=Normalize(vmin, vmax))
        fig.colorbar(sm, ax=ax, label=metric)
        ax.set_title(f"designs, coloured by {metric} (grey: failed or undefined)")
        fig.tight_layout()
        path = out / "parallel_coordinates.png"
        fig.savefig(path, dpi=100)
        files.append(path)
    return files


def _extent(xs: list[float], ys: list[float]) -> tuple[float, float, float, float]:
    dx = (xs[-1] - xs[0]) / max(len(xs) - 1, 1) / 2 or 0.5
    dy = (ys[-1] - ys[0]) / max(len(ys) - 1, 1) / 2 or 0.5
    return (xs[0] - dx, xs[-1] + dx, ys[0] - dy, ys[-1] + dy)
