"""``closedchain scan`` end to end: files, JSON, pictures, bad input."""

from __future__ import annotations

import json

import pytest
from conftest import MODELS

from closedchain.cli import main
from closedchain.viz import svg

FOUR_BAR = MODELS / "four_bar" / "parallelogram.toml"


def test_scan_writes_everything(tmp_path, capsys):
    out = tmp_path / "res"
    assert main(["scan", str(FOUR_BAR), "--out", str(out), "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "configuration-space    2 points" in text and "2 traced curves" in text
    names = sorted(p.name for p in out.iterdir())
    assert names == ["actuator_space.svg", "cover.csv", "cspace.svg", "manipulability.svg",
                     "scan.json", "workspace.svg"]
    for pic in out.glob("*.svg"):  # a picture with the cover drawn in it
        assert any(m["kind"] == "line" or m["kind"] == "cmarkers"
                   for m in svg.marks(pic.read_text())), pic.name
    d = json.loads((out / "scan.json").read_text())
    assert d["cover"] == {"configurations": d["cover"]["configurations"], "branches": 2,
                          "method": "continuation", "step": d["cover"]["step"],
                          "curve_ends": {"closed": 2}}  # two closed curves, no limit
    assert len(d["singular_points"]) == 2 and d["singular_branches"] == []
    header = (out / "cover.csv").read_text().splitlines()[0].split(",")
    assert header[:4] == ["curve", "j1", "j2", "j3"]
    assert {"sigma_configuration_space", "sigma_actuator", "sigma_end_effector"} <= set(header)


def test_scan_json_stdout_and_axes(tmp_path, capsys):
    assert main(["scan", str(FOUR_BAR), "--out", str(tmp_path), "--json", "--axes", "j1,j2",
                 "--quiet"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["mechanism"] == "four_bar_parallelogram"


def test_five_bar_scan_json_branches(tmp_path, capsys):
    assert main(["scan", str(MODELS / "five_bar" / "five_bar.toml"), "--out", str(tmp_path),
                 "--json", "--quiet"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["mobility"] == 2
    for b in d["singular_branches"]:
        assert {"types", "actuator_singularity", "gosselin_angeles", "configurations"} <= set(b)
        assert len(b["configurations"]) >= 20
    assert d["counts"]["actuator"]["branches"] == 3


@pytest.mark.parametrize("argv,needle", [
    (["--axes", "j1,j9"], "--axes: no joint named 'j9'"),
    (["--axes", "j1"], "--axes: give two or three joint names"),
])
def test_scan_bad_axes(tmp_path, capsys, argv, needle):
    code = main(["scan", str(FOUR_BAR), "--out", str(tmp_path / "o"), *argv])
    err = capsys.readouterr().err
    assert code == 2 and needle in err and not (tmp_path / "o").exists()


def test_scan_unwritable_out(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    code = main(["scan", str(FOUR_BAR), "--out", str(blocker / "res"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and "cannot write the results here" in err and str(blocker) in err


def write_spec(tmp_path, urdf: str, extra: str = "") -> str:
    (tmp_path / "m.urdf").write_text(urdf)
    (tmp_path / "m.toml").write_text(
        'name = "m"\nurdf = "m.urdf"\n[[loops]]\nname = "c"\nframes = ["a_tip", "b_tip"]\n'
        'type = "point"\n[actuation]\njoints = ["ja"]\n' + extra)
    return str(tmp_path / "m.toml")


def two_links(la: float, lb: float, base: float, jb_kind: str = "continuous") -> str:
    """Two links pinned to the ground at distance ``base`` whose tips must meet."""
    return (
        '<robot name="m"><link name="base"/><link name="a"/><link name="a_tip"/>'
        '<link name="b"/><link name="b_tip"/>'
        '<joint name="ja" type="continuous"><parent link="base"/><child link="a"/>'
        '<origin xyz="0 0 0"/><axis xyz="0 0 1"/></joint>'
        f'<joint name="ta" type="fixed"><parent link="a"/><child link="a_tip"/>'
        f'<origin xyz="{la} 0 0"/></joint>'
        f'<joint name="jb" type="{jb_kind}"><parent link="base"/><child link="b"/>'
        f'<origin xyz="{base} 0 0"/><axis xyz="0 0 1"/></joint>'
        f'<joint name="tb" type="fixed"><parent link="b"/><child link="b_tip"/>'
        f'<origin xyz="{lb} 0 0"/></joint></robot>')


def test_scan_mobility_zero_is_refused(tmp_path, capsys):
    """Two links pinned at both ends meeting at a point: a triangle, a structure."""
    spec = write_spec(tmp_path, two_links(1.0, 1.0, 1.5))
    code = main(["scan", spec, "--out", str(tmp_path / "o"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and "mobility 0" in err and not (tmp_path / "o" / "scan.json").exists()


def test_scan_cannot_assemble_anywhere(tmp_path, capsys):
    spec = write_spec(tmp_path, two_links(0.3, 0.3, 2.0))
    code = main(["scan", spec, "--out", str(tmp_path / "o"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and "cannot be assembled" in err


def test_cover_csv_rows_are_the_joint_values_and_sigmas():
    """cover.csv, written one format string a row, holds what csv.writer writes of each
    sample's q_to_values (angles wrapped as there), curve id and sigma_min per type, with
    csv's line ends."""
    import csv
    import io

    import numpy as np

    import closedchain as cc
    from closedchain.holds import parse_holds
    from closedchain.scan import scan
    from closedchain.scan.io import CoverCSV

    mech = cc.load(MODELS / "three_rpr" / "three_rpr.toml")
    r = scan(mech, hold=parse_holds(["yaw=0.5"], mech), resolution=12)
    text = CoverCSV().render(r, mech)
    buf = io.StringIO()
    w = csv.writer(buf)
    kinds = [k for k in r.cover.sigma if k != "manipulability"]
    cols = [*[k for k in ("configuration_space", "actuator", "end_effector") if k in kinds],
            *(["manipulability"] if "manipulability" in r.cover.sigma else [])]
    w.writerow(["curve", *mech.joint_names, *[f"sigma_{k}" for k in cols[:len(kinds)]],
                *cols[len(kinds):]])
    for i, q in enumerate(np.asarray(r.cover.q)):
        vals = mech.q_to_values(q)
        w.writerow([int(r.cover.curve[i]), *[f"{vals[n]:.10g}" for n in mech.joint_names],
                    *[f"{r.cover.sigma[k][i]:.6g}" for k in cols]])
    assert text == buf.getvalue()
    assert text.count("\r\n") == len(r.cover.q) + 1


def test_scan_past_the_trace_budget_exits_2_with_one_message(tmp_path, capsys, monkeypatch):
    """A scan whose tracer would take more memory than CLOSEDCHAIN_TRACE_GB allows (the
    Delta's default stack, here a five-bar with a tiny budget) exits 2 with one message
    that says what to change, writes no scan.json, and leaves no process behind."""
    import multiprocessing

    monkeypatch.setenv("CLOSEDCHAIN_TRACE_GB", "1e-5")
    out = tmp_path / "o"
    code = main(["scan", str(MODELS / "five_bar" / "five_bar.toml"), "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and "--resolution" in err[0] and "CLOSEDCHAIN_TRACE_GB" in err[0]
    assert not (out / "scan.json").exists()
    assert not multiprocessing.active_children()


def test_the_detection_checks_the_budget_before_it_allocates(monkeypatch):
    """A cover within the budget whose detection would not be (its copies of the cover, σ
    and Jacobians) stops before the detection with TooLarge: the Delta's default stack
    grew to 5 GB there after its cover."""
    import closedchain as cc
    from closedchain.exceptions import TooLarge
    from closedchain.scan import run

    monkeypatch.setattr(run, "rows_bytes", lambda mech, n: 1e15)
    with pytest.raises(TooLarge):
        cc.scan(cc.load(FOUR_BAR))


def test_a_stack_whose_every_slice_fails_exits_2_and_writes_nothing(tmp_path, capsys,
                                                                     monkeypatch):
    """Every slice stopped by the memory budget (the Delta's default stack): exit 2 with one
    message naming the first slice and why, and no scan.json that would look like a
    result."""
    monkeypatch.setenv("CLOSEDCHAIN_TRACE_GB", "1e-5")
    out = tmp_path / "o"
    code = main(["scan", str(MODELS / "three_rpr" / "three_rpr.toml"), "--slices",
                 "yaw=-0.2:0.2:2", "--resolution", "16", "--workers", "1", "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1
    assert "every slice of the stack failed; the first, yaw=-0.2:" in err[0]
    assert "CLOSEDCHAIN_TRACE_GB" in err[0]
    assert not (out / "scan.json").exists()


def test_an_interrupted_write_leaves_no_temporary_file(tmp_path, monkeypatch):
    """A result written through a temporary file and a rename: where the rename fails (or
    the write is interrupted), neither the result nor the temporary file is left."""
    import os

    from closedchain.scan.io import atomic_write

    def refuse(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", refuse)
    with pytest.raises(OSError):
        atomic_write(tmp_path / "scan.json", "{}")
    assert list(tmp_path.iterdir()) == []
