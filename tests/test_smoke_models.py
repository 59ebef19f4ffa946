"""scripts/smoke_models.py: every shipped model's default scan, as a user runs it."""

from __future__ import annotations

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _script():
    spec = importlib.util.spec_from_file_location("smoke_models",
                                                  ROOT / "scripts" / "smoke_models.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_a_default_scan_that_completes_is_reported(capsys):
    smoke = _script()
    assert smoke.main(["--models", "crank_rocker", "--no-plots"]) == 0
    out = capsys.readouterr().out
    assert "models/four_bar/crank_rocker.toml" in out and " rc 0 " in out
    assert "1 of 1 default scans completed" in out and "FAILED" not in out


def test_a_scan_that_fails_or_prints_a_traceback_fails_the_run(capsys, monkeypatch):
    """A non-zero exit, or a traceback on stderr however it exits: the run exits 1 and
    names the model, with the end of what it printed."""
    smoke = _script()
    runs = iter([(0, 0.1, 50.0, "Traceback (most recent call last):\nValueError: reshape"),
                 (2, 0.1, 50.0, "closedchain: error: bad spec")])
    monkeypatch.setattr(smoke, "smoke", lambda *a: next(runs))
    assert smoke.main(["--models", "[kr]*", "--skip", "robotiq*"]) == 1  # kite, rhombus
    out = capsys.readouterr().out
    assert out.count("FAILED") == 2 and "ValueError: reshape" in out
    assert "0 of 2 default scans completed; failed: kite, rhombus" in out


def test_no_matching_model_exits_2():
    assert _script().main(["--models", "no_such_model"]) == 2
