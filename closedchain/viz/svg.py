"""SVG pictures: figures of 2-D and 3-D axes with lines, markers, disks, heat maps, legends
and colour bars, written as one text file.

The scan's and the sweep's pictures need a few kinds of marks on labelled axes. Drawn by
matplotlib they cost its import (0.3–0.5 s) and 0.1–0.2 s a picture, most of it its text
drawn glyph by glyph (``scripts/bench_plots.py``); written as SVG text, with the browser or
image viewer drawing the glyphs, a picture costs a few milliseconds. Every mark is a
``<g>`` element with ``class`` (``line``, ``markers``, ``disk``, ``cells``), ``data-label``
and ``data-n`` (the points it draws) attributes, so tests and scripts can read back what was
drawn.

Coordinates: data units on the axes (y up); pixels (y down) in the file. 3-D axes are an
orthographic view from azimuth ``azim`` and elevation ``elev`` [deg], matplotlib's defaults.
"""

from __future__ import annotations

import html
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

#: Text sizes [px].
TITLE, LABEL, TICK, LEGEND = 15, 13, 11, 11
FONT = "DejaVu Sans, Helvetica, Arial, sans-serif"
#: matplotlib's viridis at 0, 0.1, …, 1 (interpolated linearly between them).
VIRIDIS = ("#440154", "#482475", "#414487", "#355f8d", "#2a788e", "#21918c", "#22a884",
           "#44bf70", "#7ad151", "#bddf26", "#fde725")
#: matplotlib's tab10 (categorical).
TAB10 = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
         "#7f7f7f", "#bcbd22", "#17becf")
#: Colours of a quantised colour map: points of one bin share one path.
CMAP_BINS = 64


def _rgb(c: str) -> np.ndarray:
    return np.array([int(c[i:i + 2], 16) for i in (1, 3, 5)], dtype=float)


def viridis(t: np.ndarray | float) -> np.ndarray:
    """Colours ``(..., 3)`` [0–255] of viridis at ``t`` in [0, 1] (clipped)."""
    t = np.clip(np.asarray(t, dtype=float), 0.0, 1.0) * (len(VIRIDIS) - 1)
    i = np.minimum(np.floor(t).astype(int), len(VIRIDIS) - 2)
    f = (t - i)[..., None]
    stops = np.array([_rgb(c) for c in VIRIDIS])
    out: np.ndarray = stops[i] * (1 - f) + stops[i + 1] * f
    return out


def hex_of(rgb: np.ndarray) -> str:
    """``#rrggbb`` of a colour [0–255]."""
    r, g, b = (round(float(v)) for v in rgb)
    return f"#{r:02x}{g:02x}{b:02x}"


def nice_ticks(lo: float, hi: float, target: int) -> tuple[np.ndarray, float]:
    """Ticks at multiples of 1, 2, 2.5 or 5 × 10^k inside [lo, hi], about ``target`` of
    them, and their step."""
    span = hi - lo
    if not math.isfinite(span) or span <= 0:
        return np.array([lo]), 1.0
    raw = span / max(target, 1)
    mag = 10.0 ** math.floor(math.log10(raw))
    step = next(m * mag for m in (1.0, 2.0, 2.5, 5.0, 10.0) if m * mag >= raw * (1 - 1e-9))
    first = math.ceil(lo / step - 1e-9)
    last = math.floor(hi / step + 1e-9)
    return np.arange(first, last + 1) * step, step


def tick_label(v: float, step: float) -> str:
    """A tick's text: as many decimals as the step needs (``-0`` as ``0``)."""
    if abs(v) < step * 1e-6:
        v = 0.0
    if step >= 1e-3 and max(abs(v), step) < 1e6:
        dec = max(0, -math.floor(math.log10(step) + 1e-9))
        if abs(step * 10 ** dec - round(step * 10 ** dec)) > 1e-6:
            dec += 1  # 2.5 × 10^k
        return f"{v:.{dec}f}"
    return f"{v:.3g}"


def _esc(s: str) -> str:
    return html.escape(s, quote=True)


def text(x: float, y: float, s: str, *, size: int = TICK, anchor: str = "middle",
         baseline: str = "central", rotate: float = 0.0, weight: str = "normal") -> str:
    """An SVG ``<text>`` at pixel (x, y); lines of ``s`` one under the other."""
    lines = s.split("\n")
    rot = f' transform="rotate({rotate:.0f} {x:.1f} {y:.1f})"' if rotate else ""
    w = f' font-weight="{weight}"' if weight != "normal" else ""
    head = (f'<text x="{x:.1f}" y="{y:.1f}" font-size="{size}" text-anchor="{anchor}" '
            f'dominant-baseline="{baseline}"{w}{rot}>')
    if len(lines) == 1:
        return head + _esc(s) + "</text>"
    spans = "".join(f'<tspan x="{x:.1f}" dy="{0 if i == 0 else 1.2}em">{_esc(t)}</tspan>'
                    for i, t in enumerate(lines))
    return head + spans + "</text>"


def text_width(s: str, size: int) -> float:
    """An estimate of a line's width [px] (0.53 em a character)."""
    return 0.53 * size * max((len(t) for t in s.split("\n")), default=0)


def _path(P: np.ndarray) -> tuple[str, int]:
    """An SVG path through the pixel rows of ``P`` ``(n, 2)``, broken at NaN rows; and the
    number of points drawn."""
    ok = np.isfinite(P).all(axis=1)
    if not ok.any():
        return "", 0
    start = ok & ~np.r_[False, ok[:-1]]
    parts = []
    for (x, y), s in zip(P[ok].tolist(), start[ok].tolist(), strict=True):
        parts.append(f"{'M' if s else 'L'}{x:.1f} {y:.1f}")
    return "".join(parts), int(ok.sum())


def _dots(P: np.ndarray, r: float) -> str:
    """Circles of radius ``r`` [px] at the pixel rows of ``P``, as one path."""
    return "".join(f"M{x - r:.1f} {y:.1f}a{r:.1f} {r:.1f} 0 1 0 {2 * r:.1f} 0"
                   f"a{r:.1f} {r:.1f} 0 1 0 {-2 * r:.1f} 0" for x, y in P.tolist())


#: A filled cross about (0, 0) at unit half-size.
_CROSS = np.array([[-1, -0.6], [-0.6, -1], [0, -0.4], [0.6, -1], [1, -0.6], [0.4, 0],
                   [1, 0.6], [0.6, 1], [0, 0.4], [-0.6, 1], [-1, 0.6], [-0.4, 0]])


def _polygon(P: np.ndarray, shape: np.ndarray, r: float) -> str:
    """``shape`` scaled by ``r`` [px] about each pixel row of ``P``, one closed path each."""
    return "".join("M" + "L".join(f"{x + r * a:.1f} {y + r * b:.1f}" for a, b in shape.tolist())
                   + "Z" for x, y in P.tolist())


def _marks(P: np.ndarray, marker: str, r: float) -> str:
    """Markers ``o`` (circle), ``x`` (filled cross) or ``+`` of half-size ``r`` [px]."""
    if marker == "o":
        return _dots(P, r)
    if marker == "x":
        return _polygon(P, _CROSS, r)
    return "".join(f"M{x - r:.1f} {y:.1f}l{2 * r:.1f} 0M{x:.1f} {y - r:.1f}l0 {2 * r:.1f}"
                   for x, y in P.tolist())


def _pixels(rect: tuple[float, float, float, float], W: float, H: float
            ) -> tuple[float, float, float, float]:
    """(X0, X1, Y0, Y1) [px, y down] of ``rect`` (left, bottom, right, top fractions)."""
    left, bottom, right, top = rect
    return left * W, right * W, (1 - top) * H, (1 - bottom) * H


def _span(lo: float, hi: float, pad: float) -> tuple[float, float]:
    """The range [lo, hi] widened by ``pad`` of its length each side; a range of (nearly)
    one value widened by 5 % of it (0.5 about 0)."""
    if hi - lo <= 1e-12 * max(1.0, abs(lo)):
        d = 0.05 * abs(lo) or 0.5
        return lo - d, hi + d
    return lo - pad * (hi - lo), hi + pad * (hi - lo)


@dataclass
class _Mark:
    """One mark of an axes: its kind, data and style."""

    kind: str  # "line", "markers", "cmarkers", "disk", "cells", "key" (a legend entry only)
    data: tuple[np.ndarray, ...]
    style: dict[str, Any]
    label: str | None
    zorder: float


@dataclass
class _Colorbar:
    lo: float
    hi: float
    log: bool
    label: str


@dataclass
class Axes:
    """2-D axes: marks in data coordinates, limits from the data (5 % margins), ticks at
    round numbers. ``rect``: (left, bottom, right, top) of the plot area as fractions of
    the figure (y up)."""

    rect: tuple[float, float, float, float]
    marks: list[_Mark] = field(default_factory=list)
    xlabel: str = ""
    ylabel: str = ""
    title: str = ""
    title_size: int = TITLE
    tick_size: int = TICK
    equal: bool = False
    yticks: tuple[list[float], list[str]] | None = None
    xticks: tuple[list[float], list[str]] | None = None
    legend_at: str | None = None  # "below" or "upper right"
    colorbar_: _Colorbar | None = None
    visible: bool = True

    def plot(self, x: Any, y: Any, *, color: str, lw: float = 1.0, alpha: float = 1.0,
             dash: str | None = None, label: str | None = None, zorder: float = 2) -> None:
        """A polyline (broken at NaN) [data units]; ``lw`` [px]."""
        self.marks.append(_Mark("line", (np.asarray(x, float), np.asarray(y, float)),
                                dict(color=color, lw=lw, alpha=alpha, dash=dash), label,
                                zorder))

    def scatter(self, x: Any, y: Any, *, color: str, r: float = 3.0, marker: str = "o",
                edge: str | None = None, alpha: float = 1.0, label: str | None = None,
                zorder: float = 3) -> None:
        """Markers (``o``, ``x`` filled cross, ``+``) of half-size ``r`` [px]."""
        self.marks.append(_Mark("markers", (np.asarray(x, float), np.asarray(y, float)),
                                dict(color=color, r=r, marker=marker, edge=edge, alpha=alpha),
                                label, zorder))

    def scatter_values(self, x: Any, y: Any, values: Any, *, lo: float, hi: float,
                       log: bool = False, r: float = 2.5, zorder: float = 3) -> None:
        """Dots coloured by ``values`` on viridis from ``lo`` to ``hi`` (log scale with
        ``log``)."""
        self.marks.append(_Mark("cmarkers", (np.asarray(x, float), np.asarray(y, float),
                                             np.asarray(values, float)),
                                dict(lo=lo, hi=hi, log=log, r=r), None, zorder))

    def disk(self, cx: float, cy: float, radius: float, *, color: str, fill: bool = True,
             alpha: float = 1.0, lw: float = 1.5, dash: str | None = None,
             label: str | None = None, zorder: float = 1) -> None:
        """A circle of ``radius`` [data units of x] about (cx, cy): round on equal axes."""
        self.marks.append(_Mark("disk", (np.array([cx, cy, radius], float),),
                                dict(color=color, fill=fill, alpha=alpha, lw=lw, dash=dash),
                                label, zorder))

    def cells(self, Z: np.ndarray, extent: tuple[float, float, float, float],
              colors: list[list[str | None]]) -> None:
        """A grid of cells over ``extent`` (x0, x1, y0, y1), row 0 at the bottom; ``colors``
        per cell (``None``: left empty)."""
        self.marks.append(_Mark("cells", (np.asarray(Z, float), np.array(extent, float)),
                                dict(colors=colors), None, 0))

    def key(self, label: str, color: str) -> None:
        """A legend entry only: a filled box of ``color`` named ``label``."""
        self.marks.append(_Mark("key", (), dict(color=color), label, 0))

    def colorbar(self, lo: float, hi: float, *, label: str, log: bool = False) -> None:
        """A viridis colour bar from ``lo`` to ``hi`` at the right of the axes."""
        self.colorbar_ = _Colorbar(lo, hi, log, label)

    def legend(self, where: str = "below") -> None:
        self.legend_at = where

    # -- drawing

    def limits(self) -> tuple[float, float, float, float]:
        """(x0, x1, y0, y1) of the data with 5 % margins (before equal scaling)."""
        xs, ys = [], []
        for m in self.marks:
            if m.kind == "key":
                continue
            if m.kind == "disk":
                cx, cy, rr = m.data[0]
                xs += [cx - rr, cx + rr]
                ys += [cy - rr, cy + rr]
            elif m.kind == "cells":
                x0, x1, y0, y1 = m.data[1]
                xs += [x0, x1]
                ys += [y0, y1]
            else:
                xs += m.data[0][np.isfinite(m.data[0])].tolist()
                ys += m.data[1][np.isfinite(m.data[1])].tolist()
        pad = 0.0 if any(m.kind == "cells" for m in self.marks) else 0.05

        def span(v: list[float]) -> tuple[float, float]:
            return _span(min(v), max(v), pad) if v else (0.0, 1.0)

        return (*span(xs), *span(ys))

    def svg(self, W: float, H: float, uid: str) -> str:
        """The axes as SVG, in a figure of W × H px."""
        if not self.visible:
            return ""
        X0, X1, Y0, Y1 = _pixels(self.rect, W, H)
        if self.colorbar_ is not None:
            X1 -= 95
        x0, x1, y0, y1 = self.limits()
        if self.equal:
            s = min((X1 - X0) / (x1 - x0), (Y1 - Y0) / (y1 - y0))
            cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
            hx, hy = (X1 - X0) / s / 2, (Y1 - Y0) / s / 2
            x0, x1, y0, y1 = cx - hx, cx + hx, cy - hy, cy + hy
        sx, sy = (X1 - X0) / (x1 - x0), (Y1 - Y0) / (y1 - y0)

        def px(x: np.ndarray, y: np.ndarray) -> np.ndarray:
            return np.column_stack([X0 + (x - x0) * sx, Y1 - (y - y0) * sy])

        out = [f'<clipPath id="clip{uid}"><rect x="{X0:.1f}" y="{Y0:.1f}" '
               f'width="{X1 - X0:.1f}" height="{Y1 - Y0:.1f}"/></clipPath>',
               f'<rect x="{X0:.1f}" y="{Y0:.1f}" width="{X1 - X0:.1f}" '
               f'height="{Y1 - Y0:.1f}" fill="white" stroke="none"/>',
               f'<g clip-path="url(#clip{uid})">']
        for m in sorted(self.marks, key=lambda m: m.zorder):
            out.append(_draw_mark(m, px, sx))
        out.append("</g>")
        out.append(f'<rect x="{X0:.1f}" y="{Y0:.1f}" width="{X1 - X0:.1f}" '
                   f'height="{Y1 - Y0:.1f}" fill="none" stroke="black" stroke-width="0.8"/>')
        out.append(self._ticks(X0, X1, Y0, Y1, (x0, x1, y0, y1), px))
        fs = self.tick_size
        if self.xlabel:
            out.append(text((X0 + X1) / 2, Y1 + fs + 16, self.xlabel, size=LABEL))
        if self.ylabel:
            out.append(text(X0 - self._ytick_width(Y0, Y1) - 18, (Y0 + Y1) / 2, self.ylabel,
                            size=LABEL, rotate=-90))
        if self.title:
            n = self.title.count("\n")
            out.append(text((X0 + X1) / 2, Y0 - 8 - n * 1.2 * self.title_size, self.title,
                            size=self.title_size, baseline="auto"))
        if self.colorbar_ is not None:
            out.append(_colorbar_svg(self.colorbar_, X1 + 18, Y0, Y1))
        if self.legend_at:
            out.append(_legend_svg(self.entries(), self.legend_at, X0, X1, Y0, Y1, W,
                                   2 * self.tick_size + 26))
        return "\n".join(out)

    def _tick_values(self, axis: int, lo: float, hi: float, pixels: float
                     ) -> tuple[list[float], list[str]]:
        """An axis's tick values and labels (``axis`` 0: x, 1: y): the ones set, else round
        numbers in [lo, hi], one per 90 px across or 70 px up (at least three)."""
        fixed = self.xticks if axis == 0 else self.yticks
        if fixed is not None:
            return fixed
        tv, st = nice_ticks(lo, hi, max(3, int(pixels / (90 if axis == 0 else 70))))
        return tv.tolist(), [tick_label(a, st) for a in tv.tolist()]

    def _ytick_width(self, Y0: float, Y1: float) -> float:
        _, _, y0, y1 = self.limits()
        labels = self._tick_values(1, y0, y1, Y1 - Y0)[1]
        return max((text_width(s, self.tick_size) for s in labels), default=0.0)

    def _ticks(self, X0: float, X1: float, Y0: float, Y1: float,
               lims: tuple[float, float, float, float], px: Any) -> str:
        """Tick marks and labels: x under the axes, y at their left."""
        out = []
        fs = self.tick_size
        for axis, (lo, hi), pixels in ((0, lims[:2], X1 - X0), (1, lims[2:], Y1 - Y0)):
            for v, s in zip(*self._tick_values(axis, lo, hi, pixels), strict=True):
                if not lo - 1e-9 * (hi - lo) <= v <= hi + 1e-9 * (hi - lo):
                    continue
                xy = (np.array([v]), np.array([lims[2]])) if axis == 0 else \
                    (np.array([lims[0]]), np.array([v]))
                P = float(px(*xy)[0, axis])
                if axis == 0:
                    out.append(f'<path d="M{P:.1f} {Y1:.1f}l0 4" stroke="black" '
                               'stroke-width="0.8"/>')
                    out.append(text(P, Y1 + 6 + fs / 2, s, size=fs))
                else:
                    out.append(f'<path d="M{X0:.1f} {P:.1f}l-4 0" stroke="black" '
                               'stroke-width="0.8"/>')
                    out.append(text(X0 - 7, P, s, size=fs, anchor="end"))
        return "\n".join(out)

    def entries(self) -> list[_Mark]:
        """The labelled marks, in the order drawn (each label once)."""
        return _entries(self.marks)


def _entries(marks: list[_Mark]) -> list[_Mark]:
    """The labelled ``marks``, in order, each label once."""
    seen: set[str] = set()
    out = []
    for m in marks:
        if m.label and m.label not in seen:
            seen.add(m.label)
            out.append(m)
    return out


def _legend_svg(ents: list[_Mark], where: str, X0: float, X1: float, Y0: float, Y1: float,
                W: float, below: float) -> str:
    """A legend of the marks ``ents``: ``where`` ``"below"`` (centred under the axes box
    X0…X1, ``below`` px under its bottom Y1, two columns) or ``"upper right"`` (inside)."""
    if not ents:
        return ""
    fs = LEGEND
    row = fs + 7
    colw = max(text_width(m.label or "", fs) for m in ents) + 40
    if where == "below":
        ncol = min(2, len(ents))
        width = ncol * colw + 10
        if width > W - 8:
            ncol, width = 1, colw + 10
        left = max(4.0, (X0 + X1) / 2 - width / 2)
        top = Y1 + below
    else:
        ncol = 1
        width = colw + 10
        left, top = X1 - width - 8, Y0 + 8
    nrow = math.ceil(len(ents) / ncol)
    out = ['<g class="legend">',
           f'<rect x="{left:.1f}" y="{top:.1f}" width="{width:.1f}" '
           f'height="{nrow * row + 8:.1f}" rx="3" fill="white" fill-opacity="0.85" '
           'stroke="#cccccc"/>']
    for k, m in enumerate(ents):
        c, rr = divmod(k, nrow)
        x = left + 8 + c * colw
        y = top + 4 + rr * row + row / 2
        out.append(_swatch(m, x, y))
        out.append(text(x + 30, y, m.label or "", size=fs, anchor="start"))
    out.append("</g>")
    return "\n".join(out)


def _style_line(st: dict[str, Any]) -> str:
    dash = f' stroke-dasharray="{st["dash"]}"' if st.get("dash") else ""
    alpha = f' stroke-opacity="{st["alpha"]:g}"' if st.get("alpha", 1) != 1 else ""
    return (f'fill="none" stroke="{st["color"]}" stroke-width="{st["lw"]:g}" '
            f'stroke-linejoin="round" stroke-linecap="round"{dash}{alpha}')


def _style_marker(st: dict[str, Any]) -> str:
    alpha = f' opacity="{st["alpha"]:g}"' if st.get("alpha", 1) != 1 else ""
    if st["marker"] == "+":
        return f'fill="none" stroke="{st["color"]}" stroke-width="1.5"{alpha}'
    edge = f' stroke="{st["edge"]}" stroke-width="0.8"' if st.get("edge") else ' stroke="none"'
    return f'fill="{st["color"]}"{edge}{alpha}'


def _swatch(m: _Mark, x: float, y: float) -> str:
    """A legend entry's sample of its mark, 24 px wide from x."""
    st = m.style
    if m.kind == "line":
        return f'<path d="M{x:.1f} {y:.1f}l24 0" {_style_line({**st, "lw": max(st["lw"], 1.5)})}/>'
    if m.kind == "markers":
        P = np.array([[x + 12, y]])
        return f'<path d="{_marks(P, st["marker"], min(st["r"], 6))}" {_style_marker(st)}/>'
    if m.kind == "key":
        return f'<rect x="{x:.1f}" y="{y - 5:.1f}" width="24" height="10" fill="{st["color"]}"/>'
    if m.kind == "disk":
        fill = st["color"] if st["fill"] else "none"
        op = f' fill-opacity="{st["alpha"]:g}"' if st["fill"] else ""
        dash = f' stroke-dasharray="{st["dash"]}"' if st.get("dash") else ""
        return (f'<rect x="{x:.1f}" y="{y - 5:.1f}" width="24" height="10" fill="{fill}"{op} '
                f'stroke="{st["color"]}" stroke-width="{st["lw"]:g}"{dash}/>')
    return ""


def _attrs(m: _Mark, n: int) -> str:
    lab = f' data-label="{_esc(m.label)}"' if m.label else ""
    return f'class="{m.kind}"{lab} data-n="{n}"'


def _draw_mark(m: _Mark, px: Any, sx: float) -> str:
    st = m.style
    if m.kind == "key":
        return ""
    if m.kind == "line":
        d, n = _path(px(*m.data))
        return f'<g {_attrs(m, n)}><path d="{d}" {_style_line(st)}/></g>'
    if m.kind == "markers":
        P = px(*m.data)
        P = P[np.isfinite(P).all(axis=1)]
        return (f'<g {_attrs(m, len(P))}><path d="{_marks(P, st["marker"], st["r"])}" '
                f'{_style_marker(st)}/></g>')
    if m.kind == "cmarkers":
        x, y, v = m.data
        P = px(x, y)
        lo, hi = st["lo"], st["hi"]
        t = (np.log(np.clip(v, lo, hi) / lo) / math.log(hi / lo)) if st["log"] and hi > lo \
            else (np.clip(v, lo, hi) - lo) / ((hi - lo) or 1.0)
        b = np.minimum((t * CMAP_BINS).astype(int), CMAP_BINS - 1)
        parts = [f'<g {_attrs(m, len(P))}>']
        for k in np.unique(b).tolist():
            col = hex_of(viridis((k + 0.5) / CMAP_BINS))
            parts.append(f'<path d="{_dots(P[b == k], st["r"])}" fill="{col}"/>')
        parts.append("</g>")
        return "".join(parts)
    if m.kind == "disk":
        cx, cy, rr = m.data[0]
        (X, Y), = px(np.array([cx]), np.array([cy])).tolist()
        fill = (f'fill="{st["color"]}" fill-opacity="{st["alpha"]:g}" stroke="none"'
                if st["fill"] else _style_line(st))
        return (f'<g {_attrs(m, 1)}><circle cx="{X:.1f}" cy="{Y:.1f}" r="{rr * sx:.1f}" '
                f'{fill}/></g>')
    if m.kind == "cells":
        Z, (x0, x1, y0, y1) = m.data
        ny, nx = Z.shape
        xs, ys = np.linspace(x0, x1, nx + 1), np.linspace(y0, y1, ny + 1)
        parts = [f'<g {_attrs(m, int(sum(c is not None for r in st["colors"] for c in r)))}>']
        for i in range(ny):
            for j in range(nx):
                c = st["colors"][i][j]
                if c is None:
                    continue
                (a, bb), (cc, dd) = px(xs[[j, j + 1]], ys[[i, i + 1]]).tolist()
                parts.append(f'<rect x="{min(a, cc):.1f}" y="{min(bb, dd):.1f}" '
                             f'width="{abs(cc - a) + 0.5:.1f}" height="{abs(dd - bb) + 0.5:.1f}" '
                             f'fill="{c}"/>')
        parts.append("</g>")
        return "".join(parts)
    raise ValueError(m.kind)


def _colorbar_svg(cb: _Colorbar, X: float, Y0: float, Y1: float) -> str:
    """A vertical viridis bar 16 px wide from X, its ticks and label."""
    n = 64
    h = (Y1 - Y0) / n
    out = ['<g class="colorbar">']
    for k in range(n):
        y = Y1 - (k + 1) * h
        out.append(f'<rect x="{X:.1f}" y="{y:.2f}" width="16" height="{h + 0.3:.2f}" '
                   f'fill="{hex_of(viridis((k + 0.5) / n))}"/>')
    out.append(f'<rect x="{X:.1f}" y="{Y0:.1f}" width="16" height="{Y1 - Y0:.1f}" '
               'fill="none" stroke="black" stroke-width="0.8"/>')
    if cb.log and cb.hi > cb.lo > 0:
        a, b = math.log10(cb.lo), math.log10(cb.hi)
        ks = range(math.ceil(a - 1e-9), math.floor(b + 1e-9) + 1)
        step = max(1, math.ceil(len(ks) / 8))
        ticks = [(10.0 ** k, (k - a) / (b - a)) for k in ks if (k - ks[0]) % step == 0]
        labels = [f"{v:g}" for v, _ in ticks]
    else:
        v, st = nice_ticks(cb.lo, cb.hi, 6)
        span = (cb.hi - cb.lo) or 1.0
        ticks = [(float(a), (float(a) - cb.lo) / span) for a in v]
        labels = [tick_label(a, st) for a, _ in ticks]
    for (_, f), s in zip(ticks, labels, strict=True):
        y = Y1 - f * (Y1 - Y0)
        out.append(f'<path d="M{X + 16:.1f} {y:.1f}l4 0" stroke="black" stroke-width="0.8"/>')
        out.append(text(X + 23, y, s, size=TICK, anchor="start"))
    wl = max((text_width(s, TICK) for s in labels), default=0)
    out.append(text(X + 30 + wl + 4, (Y0 + Y1) / 2, cb.label, size=TICK, rotate=-90))
    out.append("</g>")
    return "\n".join(out)


@dataclass
class Axes3D:
    """3-D axes: an orthographic view of the data's box (x and y equal in length, z 0.75 of
    them, like matplotlib's default box) from ``azim`` and ``elev`` [deg]."""

    rect: tuple[float, float, float, float]
    marks: list[_Mark] = field(default_factory=list)
    labels: tuple[str, str, str] = ("", "", "")
    title: str = ""
    azim: float = -60.0
    elev: float = 30.0
    legend_at: str | None = None

    def plot(self, x: Any, y: Any, z: Any, *, color: str, lw: float = 1.0,
             alpha: float = 1.0, label: str | None = None, zorder: float = 2) -> None:
        self.marks.append(_Mark("line", tuple(np.asarray(a, float) for a in (x, y, z)),
                                dict(color=color, lw=lw, alpha=alpha, dash=None), label,
                                zorder))

    def scatter(self, x: Any, y: Any, z: Any, *, color: str, r: float = 3.0,
                marker: str = "o", edge: str | None = None, alpha: float = 1.0,
                label: str | None = None, zorder: float = 3) -> None:
        self.marks.append(_Mark("markers", tuple(np.asarray(a, float) for a in (x, y, z)),
                                dict(color=color, r=r, marker=marker, edge=edge, alpha=alpha),
                                label, zorder))

    def legend(self, where: str = "below") -> None:
        self.legend_at = where

    def entries(self) -> list[_Mark]:
        """The labelled marks, in the order drawn (each label once)."""
        return _entries(self.marks)

    def svg(self, W: float, H: float, uid: str) -> str:
        X0, X1, Y0, Y1 = _pixels(self.rect, W, H)
        lims = []
        for c in range(3):
            v = np.concatenate([m.data[c][np.isfinite(m.data[c])] for m in self.marks]
                               or [np.zeros(0)])
            lo, hi = _span(float(v.min()), float(v.max()), 0.0) if len(v) else (0.0, 1.0)
            lims.append(_span(lo, hi, 0.02))
        box = np.array([1.0, 1.0, 0.75])
        a, e = math.radians(self.azim), math.radians(self.elev)
        right = np.array([-math.sin(a), math.cos(a), 0.0])
        up = np.array([-math.sin(e) * math.cos(a), -math.sin(e) * math.sin(a), math.cos(e)])
        view = np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])

        def unit(P: np.ndarray) -> np.ndarray:
            """Data rows (n, 3) to the box [-box/2, box/2]."""
            out = np.empty_like(P)
            for c, (lo, hi) in enumerate(lims):
                out[:, c] = ((P[:, c] - lo) / (hi - lo) - 0.5) * box[c]
            return out

        corners = np.array([[i, j, k] for i in (-0.5, 0.5) for j in (-0.5, 0.5)
                            for k in (-0.5, 0.5)]) * box
        S = np.column_stack([corners @ right, corners @ up])
        lo2, hi2 = S.min(axis=0), S.max(axis=0)
        margin = 55.0
        s = min((X1 - X0 - 2 * margin) / (hi2[0] - lo2[0]),
                (Y1 - Y0 - 2 * margin) / (hi2[1] - lo2[1]))
        cx, cy = (X0 + X1) / 2, (Y0 + Y1) / 2
        mid = (lo2 + hi2) / 2

        def screen(U: np.ndarray) -> np.ndarray:
            return np.column_stack([cx + (U @ right - mid[0]) * s,
                                    cy - (U @ up - mid[1]) * s])

        def px(*cols: np.ndarray) -> np.ndarray:
            return screen(unit(np.column_stack(cols)))

        out = [f'<clipPath id="clip{uid}"><rect x="{X0:.1f}" y="{Y0:.1f}" '
               f'width="{X1 - X0:.1f}" height="{Y1 - Y0:.1f}"/></clipPath>',
               self._box(corners, screen, view, lims, box),
               f'<g clip-path="url(#clip{uid})">']
        for m in sorted(self.marks, key=lambda m: m.zorder):
            out.append(_draw_mark(m, px, 1.0))
        out.append("</g>")
        if self.title:
            n = self.title.count("\n")
            out.append(text(cx, Y0 - 8 - n * 1.2 * TITLE, self.title, size=TITLE,
                            baseline="auto"))
        if self.legend_at:
            out.append(_legend_svg(self.entries(), self.legend_at, X0, X1, Y0, Y1, W, 8))
        return "\n".join(out)

    def _box(self, corners: np.ndarray, screen: Any, view: np.ndarray,
             lims: list[tuple[float, float]], box: np.ndarray) -> str:
        """The three back panes, the box's edges, and ticks with labels on three edges."""
        out = ['<g class="box">']
        for c in range(3):  # the pane of each axis at the side away from the viewer
            side = -0.5 if view[c] > 0 else 0.5
            face = corners[np.isclose(corners[:, c], side * box[c])]
            o = [0, 1, 3, 2]
            P = screen(face[o])
            d = "M" + "L".join(f"{x:.1f} {y:.1f}" for x, y in P.tolist()) + "Z"
            out.append(f'<path d="{d}" fill="#f2f2f2" stroke="#bbbbbb" stroke-width="0.8"/>')
        centre = screen(np.zeros((1, 3)))[0]
        for c in range(3):
            # the edge along axis c: for x and y the lower edge nearest the viewer, for z the
            # vertical edge at the screen's left
            others = [k for k in range(3) if k != c]
            cands = []
            for u in (-0.5, 0.5):
                for w in (-0.5, 0.5):
                    p = np.zeros(3)
                    p[others[0]], p[others[1]] = u * box[others[0]], w * box[others[1]]
                    cands.append(p)
            if c < 2:
                cands = [p for p in cands if p[2] < 0]
                p = max(cands, key=lambda p: float(p @ view))
            else:
                p = min(cands, key=lambda p: float(screen(p[None])[0, 0]))
            lo, hi = lims[c]
            vals, st = nice_ticks(lo, hi, 5)
            ticks = [tick_label(v, st) for v in vals.tolist()]
            q = p.copy()
            q[c] = 0.0
            (mx, my), = screen(q[None]).tolist()  # the edge's middle
            ux, uy = mx - centre[0], my - centre[1]  # outwards from the box's centre
            n = math.hypot(ux, uy) or 1.0
            ux, uy = ux / n, uy / n

            for v, label in zip(vals.tolist(), ticks, strict=True):
                q = p.copy()
                q[c] = ((v - lo) / (hi - lo) - 0.5) * box[c]
                (x, y), = screen(q[None]).tolist()
                out.append(f'<path d="M{x:.1f} {y:.1f}l{6 * ux:.1f} {6 * uy:.1f}" '
                           'stroke="black" stroke-width="0.8"/>')
                off = 10 + _reach(label, TICK, ux, uy)
                out.append(text(x + off * ux, y + off * uy, label, size=TICK))
            off = 16 + 2 * max((_reach(t, TICK, ux, uy) for t in ticks), default=0.0) + \
                _reach(self.labels[c], LABEL, ux, uy)
            out.append(text(mx + off * ux, my + off * uy, self.labels[c], size=LABEL))
        out.append("</g>")
        return "\n".join(out)


def _reach(s: str, size: int, ux: float, uy: float) -> float:
    """Half the extent [px] of a line of text along the unit direction (ux, uy)."""
    return 0.5 * (text_width(s, size) * abs(ux) + size * abs(uy))


class Figure:
    """A picture of ``width`` × ``height`` [px]: axes, a title, written as SVG."""

    def __init__(self, width: float, height: float) -> None:
        self.width, self.height = float(width), float(height)
        self.axes: list[Axes | Axes3D] = []
        self.suptitle: str = ""

    def add_axes(self, rect: tuple[float, float, float, float] = (0.12, 0.1, 0.97, 0.9)
                 ) -> Axes:
        """2-D axes over ``rect`` (left, bottom, right, top: fractions, y up)."""
        ax = Axes(rect)
        self.axes.append(ax)
        return ax

    def add_axes3d(self, rect: tuple[float, float, float, float] = (0.04, 0.12, 0.96, 0.9)
                   ) -> Axes3D:
        ax = Axes3D(rect)
        self.axes.append(ax)
        return ax

    def grid(self, nrow: int, ncol: int, *, top: float = 0.9) -> list[Axes]:
        """``nrow`` × ``ncol`` 2-D axes below ``top`` (row by row)."""
        out = []
        for i in range(nrow):
            for j in range(ncol):
                cw, ch = 1.0 / ncol, top / nrow
                rect = (j * cw + 0.2 * cw, top - (i + 1) * ch + 0.17 * ch,
                        (j + 1) * cw - 0.05 * cw, top - i * ch - 0.13 * ch)
                ax = self.add_axes(rect)
                ax.title_size, ax.tick_size = 12, 9
                out.append(ax)
        return out

    def to_svg(self) -> str:
        W, H = self.width, self.height
        head = (f'<svg xmlns="http://www.w3.org/2000/svg" width="{W:.0f}" height="{H:.0f}" '
                f'viewBox="0 0 {W:.0f} {H:.0f}" font-family="{FONT}">')
        body = [head, f'<rect width="{W:.0f}" height="{H:.0f}" fill="white"/>']
        for k, ax in enumerate(self.axes):
            body.append(ax.svg(W, H, str(k)))
        if self.suptitle:
            body.append(text(W / 2, 18, self.suptitle, size=TITLE))
        body.append("</svg>\n")
        return "\n".join(body)

    def save(self, path: Path) -> Path:
        """Write the SVG to ``path`` (through a temporary file and a rename)."""
        from ..scan.io import atomic_write

        return atomic_write(Path(path), self.to_svg())


def marks(svg_text: str) -> list[dict[str, Any]]:
    """The marks of an SVG written here, in order: each one's ``class``, ``data-label`` and
    ``data-n``, and its first path's ``fill`` / ``stroke`` colour (for tests and scripts)."""
    import xml.etree.ElementTree as ET

    ns = "{http://www.w3.org/2000/svg}"
    out = []
    for g in ET.fromstring(svg_text).iter(f"{ns}g"):
        kind = g.get("class")
        if kind not in ("line", "markers", "cmarkers", "disk", "cells"):
            continue
        first = next(iter(g), None)
        colour = None if first is None else (
            first.get("stroke") if kind == "line" else first.get("fill"))
        out.append({"kind": kind, "label": g.get("data-label"), "n": int(g.get("data-n", 0)),
                    "color": colour, "parts": len(list(g))})
    return out


def legend_labels(svg_text: str) -> list[str]:
    """The texts of every legend of an SVG written here."""
    import xml.etree.ElementTree as ET

    ns = "{http://www.w3.org/2000/svg}"
    out = []
    for g in ET.fromstring(svg_text).iter(f"{ns}g"):
        if g.get("class") == "legend":
            out += ["".join(t.itertext()) for t in g.iter(f"{ns}text")]
    return out


def categorical(k: int) -> str:
    """The ``k``-th tab10 colour."""
    return TAB10[k % len(TAB10)]


def grey(level: float) -> str:
    """A grey of ``level`` (0 black, 1 white), matplotlib's ``"0.7"`` style."""
    return hex_of(np.full(3, 255 * level))


__all__ = ["Axes", "Axes3D", "Figure", "categorical", "grey", "hex_of", "legend_labels",
           "marks", "nice_ticks", "tick_label", "viridis"]
