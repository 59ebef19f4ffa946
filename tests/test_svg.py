"""The SVG pictures' library: marks land where their data and the tick labels say, lines
break at NaN, round ticks, the colour map, escaped text."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest

from closedchain.viz import svg

NS = "{http://www.w3.org/2000/svg}"


def test_axes_place_data_on_their_ticks():
    """A line's vertices land where the tick marks of their values are: x from the left
    tick at its value, y from the bottom one (pixels y down), on equal axes one data unit as
    many pixels across as up."""
    fig = svg.Figure(600, 500)
    ax = fig.add_axes((0.1, 0.1, 0.9, 0.9))
    ax.plot([0.0, 1.0, 1.0], [0.0, 0.0, 2.0], color="#000000", label="L")
    ax.equal = True
    root = ET.fromstring(fig.to_svg())
    (line,) = [g for g in root.iter(f"{NS}g") if g.get("class") == "line"]
    d = line[0].get("d")
    pts = np.array([[float(v) for v in seg.split()] for seg in
                    d.replace("M", "|").replace("L", "|").split("|")[1:]])
    # the tick labels: x ones centred under the axes, y ones right-aligned at their left
    xt, yt = [], []
    for t in root.iter(f"{NS}text"):
        v = float("".join(t.itertext()))
        if t.get("text-anchor") == "end":
            yt.append((v, float(t.get("y"))))
        else:
            xt.append((v, float(t.get("x"))))
    assert len(xt) >= 2 and len(yt) >= 2
    # pixels per unit from the ticks, then each vertex where its value's tick would be
    (v0, p0), (v1, p1) = xt[0], xt[-1]
    sx = (p1 - p0) / (v1 - v0)
    np.testing.assert_allclose(pts[:, 0], p0 + (np.array([0.0, 1.0, 1.0]) - v0) * sx,
                               atol=0.06)
    (w0, q0), (w1, q1) = yt[0], yt[-1]
    sy = (q1 - q0) / (w1 - w0)
    np.testing.assert_allclose(pts[:, 1], q0 + (np.array([0.0, 0.0, 2.0]) - w0) * sy,
                               atol=0.06)
    assert abs(sx + sy) < 0.01  # equal axes: as many pixels a unit across as up (y down)


def test_a_line_breaks_where_its_data_are_nan():
    """A polyline with NaN rows is drawn as separate pieces (a move, not a line, across
    each gap), every finite vertex once."""
    fig = svg.Figure(400, 300)
    ax = fig.add_axes()
    ax.plot([0.0, 1.0, np.nan, 2.0, 3.0, np.nan, np.nan, 4.0], [0.0, 1.0, np.nan, 0.0, 1.0,
            np.nan, np.nan, 0.0], color="#000000")
    (line,) = [g for g in ET.fromstring(fig.to_svg()).iter(f"{NS}g")
               if g.get("class") == "line"]
    d = line[0].get("d")
    assert [c for c in d if c in "ML"] == ["M", "L", "M", "L", "M"]
    assert line.get("data-n") == "5"


def test_nice_ticks_and_their_labels():
    v, step = svg.nice_ticks(-0.03, 0.93, 5)
    assert step == 0.2 and v.tolist() == pytest.approx([0.0, 0.2, 0.4, 0.6, 0.8])
    assert [svg.tick_label(x, step) for x in v] == ["0.0", "0.2", "0.4", "0.6", "0.8"]
    v, step = svg.nice_ticks(-3.3, 3.3, 7)
    assert step == 1.0 and [svg.tick_label(x, step) for x in v] == [
        "-3", "-2", "-1", "0", "1", "2", "3"]
    assert svg.tick_label(-1e-17, 0.25) == "0.00" and svg.tick_label(0.75, 0.25) == "0.75"
    assert svg.nice_ticks(1.0, 1.0, 5)[0].tolist() == [1.0]  # no span: one tick


def test_viridis_ends_and_middle():
    """The colour map's stops are matplotlib's viridis at 0, 0.5 and 1."""
    assert svg.hex_of(svg.viridis(0.0)) == "#440154"
    assert svg.hex_of(svg.viridis(0.5)) == "#21918c"
    assert svg.hex_of(svg.viridis(1.0)) == "#fde725"
    assert svg.hex_of(svg.viridis(2.0)) == "#fde725"  # clipped


def test_text_is_escaped():
    fig = svg.Figure(200, 100)
    ax = fig.add_axes()
    ax.title = 'a < b & "c"'
    root = ET.fromstring(fig.to_svg())  # parses: the markup characters are escaped
    assert 'a < b & "c"' in ["".join(t.itertext()) for t in root.iter(f"{NS}text")]
