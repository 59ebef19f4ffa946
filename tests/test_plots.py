"""The scan's pictures: what each draws (the cover's traced curves as lines, each singular type
in its colour, once in the legend) and that drawing several on one reused sheet changes no
pixel."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from conftest import MODELS
from matplotlib.colors import to_hex
from matplotlib.figure import Figure
from PIL import Image

import closedchain as cc
from closedchain.scan import scan
from closedchain.viz import plots
from closedchain.viz.style import hex_color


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


def _drawn(monkeypatch) -> dict[str, list]:
    """Record, picture by picture, the artists of each axes at the moment it is saved."""
    seen: dict[str, list] = {}
    save = Figure.savefig

    def savefig(fig, path, **kw):
        ax = fig.axes[0]
        leg = ax.get_legend()
        seen[path.name] = [
            [(a.get_label(), to_hex(a.get_color()), int(np.isfinite(a.get_xydata()[:, 0]).sum()))
             for a in ax.lines],
            [(a.get_label(), len(a.get_offsets())) for a in ax.collections],
            [t.get_text() for t in leg.get_texts()] if leg else []]
        return save(fig, path, **kw)

    monkeypatch.setattr(Figure, "savefig", savefig)
    return seen


def test_five_bar_pictures_draw_curves_as_lines(five_bar, tmp_path, monkeypatch):
    """The cover's 48 traced curves are one grey line through every sample (no scatter of
    thousands of markers), each singular type one line in its colour, named once."""
    mech, r = five_bar
    seen = _drawn(monkeypatch)
    files = plots.plot_all(mech, r, tmp_path)
    assert [f.name for f in files] == ["cspace.png", "actuator_space.png", "workspace.png",
                                       "manipulability.png"]
    n = len(r.cover.q)
    closed = sum(r.cover.closed.values())
    for name in ("cspace.png", "actuator_space.png", "workspace.png"):
        lines, collections, legend = seen[name]
        cover = [ln for ln in lines if ln[0] == plots.COVER_LINES["label"]]
        assert len(cover) == 1 and cover[0][2] == n + closed, name
        assert all(k < 10 for _, k in collections), name  # markers for points only
        labels = [ln[0] for ln in lines if not ln[0].startswith("_")]
        assert len(labels) == len(set(labels)) and legend[0] == plots.COVER_LINES["label"]
        for label, color, _ in lines:
            key = next((k for k, st in plots.STYLE.items() if st["label"] == label), None)
            if key is not None:
                assert color == hex_color(key)
    # the five-bar's types: every one in C-space and workspace, actuator ones in actuator space
    for name, keys in (("cspace.png", plots.STYLE), ("workspace.png", plots.STYLE),
                       ("actuator_space.png", ["actuator/nondegenerate",
                                               "actuator/degenerate",
                                               "configuration_space"])):
        legend = seen[name][2]
        want = {plots.STYLE[k]["label"] for k in keys} - {"actuator"}
        assert want <= set(legend), (name, legend)
    lines, collections, _ = seen["manipulability.png"]
    assert lines == [] and sum(k for _, k in collections) == n  # one coloured dot a sample


@pytest.mark.parametrize("spec", ["five_bar/five_bar.toml", "four_bar/crank_rocker.toml"])
def test_sheet_changes_no_pixel(spec, five_bar, tmp_path):
    """plot_all draws its 2-D pictures on one sheet: the same pixels as fresh figures (the
    crank-rocker's one-actuator strips fix the y ticks, the five-bar's workspace has equal
    axes and its manipulability a colour bar)."""
    mech, r = five_bar if spec.startswith("five") else (None, None)
    if mech is None:
        mech = cc.load(MODELS / spec)
        r = scan(mech)
    (tmp_path / "all").mkdir()
    (tmp_path / "one").mkdir()
    files = plots.plot_all(mech, r, tmp_path / "all")
    one = tmp_path / "one"
    plots.plot_cspace(mech, r, plots.default_axes(mech, r.mobility), one / "cspace.png")
    plots.plot_actuator_space(mech, r, one / "actuator_space.png")
    plots.plot_workspace(mech, r, one / "workspace.png")
    plots.plot_manipulability(mech, r, one / "manipulability.png")
    assert len(files) == 4
    for f in files:
        a, b = (np.asarray(Image.open(p)) for p in (f, one / f.name))
        assert a.shape == b.shape and (a == b).all(), f.name
