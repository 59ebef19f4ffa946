"""The scan's pictures: what each draws (the cover's traced curves as lines, each singular type
in its colour, once in the legend), that the SVG library's marks land where their data say,
and that a real browser renders the files."""

from __future__ import annotations

import os
from types import SimpleNamespace

import numpy as np
import pytest
from conftest import MODELS
from test_view import CHROMIUM, chromium

import closedchain as cc
from closedchain.scan import scan
from closedchain.viz import plots, svg
from closedchain.viz.style import hex_color

NS = "{http://www.w3.org/2000/svg}"


@pytest.fixture(scope="module")
def five_bar():
    mech = cc.load(MODELS / "five_bar" / "five_bar.toml")
    return mech, scan(mech)


def test_polyline_cuts_wraps_and_separates_parts():
    """One array for one artist: a NaN row where an angle wraps and between parts."""
    a = np.array([[3.0, 0.0], [3.1, 0.1], [-3.1, 0.2], [-3.0, 0.3]])  # wraps in x
    b = np.array([[0.0, 5.0], [0.1, -5.0]])  # a jump in y, which is not periodic
    P = plots._polyline([a, b], [True, False])
    nan = np.isnan(P[:, 0])
    assert nan.tolist() == [False, False, True, False, False, True, False, False]
    np.testing.assert_array_equal(P[~nan], np.vstack([a, b]))
    assert plots._polyline([], [True]).shape == (0, 2)


def test_cover_parts_follow_curves():
    """Samples grouped by curve in order, a closed curve back to its start, a curve of one
    sample (a ``sampling`` cover) left as a dot."""
    X = np.arange(14.0).reshape(7, 2)
    cover = SimpleNamespace(curve=np.array([0, 0, 0, 1, 1, 2, 1]), closed={0: True, 1: False})
    parts, alone = plots._cover_parts(SimpleNamespace(cover=cover), X)
    np.testing.assert_array_equal(parts[0], X[[0, 1, 2, 0]])
    np.testing.assert_array_equal(parts[1], X[[3, 4, 6]])
    np.testing.assert_array_equal(alone, X[[5]])
    empty = SimpleNamespace(cover=SimpleNamespace(curve=np.zeros(0, dtype=int), closed={}))
    parts, alone = plots._cover_parts(empty, np.zeros((0, 2)))
    assert parts == [] and alone.shape == (0, 2)


def _marks(path):
    return svg.marks(path.read_text())


def test_five_bar_pictures_draw_curves_as_lines(five_bar, tmp_path):
    """The cover's 48 traced curves are one grey line through every sample (no scatter of
    thousands of markers), each singular type one line in its colour, named once."""
    mech, r = five_bar
    files = plots.plot_all(mech, r, tmp_path)
    assert [f.name for f in files] == ["cspace.svg", "actuator_space.svg", "workspace.svg",
                                       "manipulability.svg"]
    n = len(r.cover.q)
    closed = sum(r.cover.closed.values())
    for f in files[:3]:
        marks = _marks(f)
        cover = [m for m in marks if m["label"] == plots.COVER_LINES["label"]]
        assert len(cover) == 1 and cover[0]["kind"] == "line", f.name
        assert cover[0]["n"] == n + closed, f.name  # every sample, a closed curve's start twice
        assert all(m["n"] < 10 for m in marks if m["kind"] == "markers"), f.name  # points only
        labels = [m["label"] for m in marks if m["label"]]
        assert len(labels) == len(set(labels)), f.name
        legend = svg.legend_labels(f.read_text())
        assert legend == labels and legend[0] == plots.COVER_LINES["label"], f.name
        for m in marks:
            key = next((k for k, st in plots.STYLE.items() if st["label"] == m["label"]), None)
            if key is not None:
                assert m["color"] == hex_color(key), (f.name, key)
    # the five-bar's types: every one in C-space and workspace, actuator ones in actuator space
    for name, keys in (("cspace.svg", plots.STYLE), ("workspace.svg", plots.STYLE),
                       ("actuator_space.svg", ["actuator/nondegenerate",
                                               "actuator/degenerate",
                                               "configuration_space"])):
        legend = svg.legend_labels((tmp_path / name).read_text())
        want = {plots.STYLE[k]["label"] for k in keys} - {"actuator"}
        assert want <= set(legend), (name, legend)
    marks = _marks(tmp_path / "manipulability.svg")
    assert [m["kind"] for m in marks] == ["cmarkers"] and marks[0]["n"] == n  # a dot a sample


def test_pictures_are_the_same_bytes_each_time(five_bar, tmp_path):
    """Writing the pictures twice gives the same files (no ids, dates or random state)."""
    mech, r = five_bar
    for d in ("a", "b"):
        (tmp_path / d).mkdir()
    a = plots.plot_all(mech, r, tmp_path / "a")
    b = plots.plot_all(mech, r, tmp_path / "b")
    for f, g in zip(a, b, strict=True):
        assert f.read_bytes() == g.read_bytes(), f.name


@pytest.mark.skipif(CHROMIUM is None and not os.environ.get("CI"),
                    reason="chromium is not installed (.ci/run installs it)")
def test_pictures_render_in_chromium(five_bar, tmp_path):
    """Chromium draws the five-bar's workspace picture: the singular types' colours and the
    cover's grey cover parts of the page."""
    from PIL import Image

    if CHROMIUM is None:
        pytest.fail("CI must have chromium: .ci/run installs Debian's chromium")
    mech, r = five_bar
    page = plots.plot_workspace(mech, r, tmp_path / "workspace.svg")
    png = tmp_path / "shot.png"
    p = chromium([f"--screenshot={png}", page.as_uri()], tmp_path)
    assert png.is_file(), p.stderr[-2000:]
    img = np.asarray(Image.open(png).convert("RGB")).astype(int)

    def share(colour: str, tol: int = 40) -> float:
        c = np.array([int(colour[i:i + 2], 16) for i in (1, 3, 5)])
        return float((np.abs(img - c).max(axis=2) < tol).mean())

    for key in ("actuator/nondegenerate", "actuator/degenerate", "end_effector"):
        assert share(hex_color(key)) > 0.002, key
    d = img.max(axis=2) - img.min(axis=2)
    grey = (d < 8) & (img.min(axis=2) > 150) & (img.max(axis=2) < 240)
    assert grey.mean() > 0.01  # the cover's grey mesh
    assert share("#ffffff", 3) > 0.3  # the background
