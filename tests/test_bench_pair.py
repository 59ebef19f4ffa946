"""scripts/bench_pair.py: the paired comparison the git log's speed-ups come from."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _script():
    spec = importlib.util.spec_from_file_location("bench_pair", ROOT / "scripts" / "bench_pair.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_this_tree_against_itself_is_identical(capsys):
    """A checkout compared with itself: each scan's results identical, a ratio printed."""
    bench = _script()
    assert bench.main(["--base-path", str(ROOT), "--jobs", "scans", "--models",
                       "crank_rocker", "--pairs", "1"]) == 0
    out = capsys.readouterr().out
    assert "crank_rocker" in out and "B/A" in out and "; identical" in out
    assert "parallelogram" not in out
    assert sys.modules["ccbase"].__file__.startswith(str(ROOT))


@pytest.mark.parametrize("argv", [["--jobs", "scans"], ["HEAD", "--jobs", "everything"],
                                  ["HEAD", "--base-path", "."], ["HEAD", "--pairs", "0"]])
def test_bad_arguments_exit_2(argv):
    with pytest.raises(SystemExit) as e:
        _script().main(argv)
    assert e.value.code == 2


def test_different_scans_are_reported_different():
    """The verdict is measured, not printed regardless: two scans of one model at other
    resolutions are DIFFERENT, one scan against itself identical."""
    import closedchain as cc
    from closedchain.scan import scan

    bench = _script()
    mech = cc.load(ROOT / "models" / "four_bar" / "crank_rocker.toml")
    a, b = scan(mech), scan(mech, resolution=12)
    assert bench._scan_same(a, a) == "identical"
    assert bench._scan_same(a, b) == "DIFFERENT results"
