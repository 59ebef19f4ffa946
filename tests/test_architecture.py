"""The structure the extension points rely on: no private imports across modules, the public
API the README shows, results that refuse to go stale, read-only result arrays, scan.json
read back, and the output-format and metric registries."""

from __future__ import annotations

import ast
import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from conftest import MODELS, ROOT

import closedchain as cc
from closedchain import metrics
from closedchain.metrics import base as metrics_base
from closedchain.scan import io as scan_io
from closedchain.scan import read_scan, write_results

FIVE_BAR = MODELS / "five_bar" / "five_bar.toml"


def _modules() -> list[Path]:
    return sorted((ROOT / "closedchain").rglob("*.py"))


def test_no_module_uses_another_modules_private_names():
    """``from .x import _y`` and ``x._y`` across modules are refused (tests may, code not;
    the standard library's ``os._exit`` is public)."""
    bad = []
    for path in _modules():
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                for alias in node.names:
                    if alias.name.startswith("_") and alias.name != "__version__":
                        bad.append(f"{path.name}: from {node.module} import {alias.name}")
            elif isinstance(node, ast.Attribute) and node.attr.startswith("_") \
                    and not node.attr.startswith("__"):
                owner = node.value
                # (os._exit: the standard library's documented exit without clean-up)
                if not (isinstance(owner, ast.Name) and (
                        owner.id in ("self", "cls") or (owner.id, node.attr) == ("os", "_exit"))):
                    bad.append(f"{path.name}:{node.lineno}: .{node.attr}")
    assert not bad, "\n".join(bad)


def test_public_api():
    for name in cc.__all__:
        assert hasattr(cc, name), name
    assert callable(cc.scan) and callable(cc.sweep)
    for err in ("StructureError", "OutputError", "ParameterError", "SweepError", "StaleError"):
        assert issubclass(getattr(cc, err), cc.ClosedChainError)
    assert cc.Range("L2", 0.5, 1.0, 2).values().tolist() == [0.5, 1.0]
    mech = cc.load(FIVE_BAR)
    # ``where`` only names the source in error messages
    q = mech.q_from_values({"j1": 0.1}, require_all=False)
    with pytest.raises(cc.ConfigurationError, match=r"^configuration: unknown joint 'jx'"):
        mech.q_from_values({"jx": 0.1})
    assert mech.q_to_values(q)["j1"] == pytest.approx(0.1, abs=1e-15)


def test_results_computed_before_a_parameter_change_are_refused():
    mech = cc.load(FIVE_BAR)
    g = cc.generic_ranks(mech)
    q = cc.assemble_nominal(mech).q
    result = cc.scan(mech, g, resolution=16)
    mech.set_parameters({"L2": 1.05})
    assert mech.revision == 1
    for call in (lambda: cc.classify(mech, q, g), lambda: cc.tangent_space(mech, q, g),
                 lambda: cc.scan(mech, g, resolution=16),
                 lambda: metrics.design_metrics(mech, g, result)):
        with pytest.raises(cc.StaleError, match=r"revision 0.*revision 1"):
            call()
    g2 = cc.generic_ranks(mech)
    cc.classify(mech, cc.assemble_nominal(mech).q, g2)  # measured again: accepted
    other = cc.load(FIVE_BAR)
    with pytest.raises(cc.StaleError, match="another Mechanism"):
        cc.classify(other, q, g2)


def test_ground_anchors_follow_parameter_changes(tmp_path):
    """An anchor "where the frame is at the nominal pose" is placed there again after
    set_parameters moves that frame; an anchor at given coordinates stays."""
    src = FIVE_BAR.read_text().replace('urdf = "five_bar.urdf"',
                                       f'urdf = "{MODELS / "five_bar" / "five_bar.urdf"}"')
    src = src.replace("[actuation]", '[[loops]]\nname = "pin"\nframes = ["left_tip", "world"]\n'
                                     '[[loops]]\nname = "fixed"\nframes = ["right_tip", "world"]\n'
                                     'at = [0.1, 0.2, 0.0]\n\n[actuation]')
    (tmp_path / "anchored.toml").write_text(src)
    mech = cc.load(tmp_path / "anchored.toml")

    def placements():
        data = mech.model.createData()
        pin.forwardKinematics(mech.model, data, mech.nominal())
        pin.updateFramePlacements(mech.model, data)
        fid = {n: mech.model.getFrameId(n) for n in ("pin_anchor", "fixed_anchor",
                                                        "left_tip")}
        return {n: data.oMf[i].translation.copy() for n, i in fid.items()}

    before = placements()
    np.testing.assert_allclose(before["pin_anchor"], before["left_tip"], atol=1e-12)
    mech.set_parameters({"L2": 1.2})
    after = placements()
    assert np.linalg.norm(after["left_tip"] - before["left_tip"]) > 0.1  # the frame moved
    np.testing.assert_allclose(after["pin_anchor"], after["left_tip"], atol=1e-12)
    np.testing.assert_allclose(after["fixed_anchor"], [0.1, 0.2, 0.0], atol=1e-12)


@pytest.fixture(scope="module")
def five_bar_scan():
    mech = cc.load(FIVE_BAR)
    return mech, cc.scan(mech, resolution=16)


def test_result_arrays_are_read_only(five_bar_scan):
    _, r = five_bar_scan
    arrays = [r.nominal, r.row_space, r.cover.q, r.cover.curve, *r.cover.sigma.values(),
              *[b.q for b in r.singular_branches]]
    assert len(arrays) > 6
    for a in arrays:
        with pytest.raises(ValueError, match="read-only"):
            a[...] = 0


def test_scan_json_reads_back(five_bar_scan, tmp_path):
    mech, r = five_bar_scan
    write_results(r, mech, tmp_path)
    back = read_scan(tmp_path / "scan.json", mech)
    assert back.to_json(mech) | {"cover": None} == r.to_json(mech) | {"cover": None}
    assert back.counts() == r.counts() and back.singular_points == r.singular_points
    for a, b in zip(back.singular_branches, r.singular_branches, strict=True):
        np.testing.assert_allclose(a.q, b.q, atol=1e-12)
    # errors name the file
    (tmp_path / "bad.json").write_text("{}")
    with pytest.raises(cc.ConfigurationError, match=r"bad\.json: not a closedchain scan\.json"):
        read_scan(tmp_path / "bad.json", mech, str(tmp_path / "bad.json"))
    d = json.loads((tmp_path / "scan.json").read_text())
    d["singular_branches"][0]["configurations"][0] = {"j1": "x"}
    (tmp_path / "broken.json").write_text(json.dumps(d))
    with pytest.raises(cc.ConfigurationError, match=r"^broken\.json: joint 'j1': not a number"):
        read_scan(tmp_path / "broken.json", mech, "broken.json")


def test_an_output_format_is_one_class(five_bar_scan, tmp_path, monkeypatch):
    mech, r = five_bar_scan
    monkeypatch.setattr(scan_io, "_FORMATS", list(scan_io._FORMATS))

    @scan_io.register_format
    class Counts(scan_io.OutputFormat):
        filename = "counts.txt"

        def render(self, result, mech):
            return json.dumps(result.counts())

    files = write_results(r, mech, tmp_path)
    assert tmp_path / "counts.txt" in files and files[-1].name == "scan.json"
    assert json.loads((tmp_path / "counts.txt").read_text()) == r.counts()
    with pytest.raises(ValueError, match="registered twice"):
        scan_io.register_format(Counts)


def test_metric_registry_and_the_sweep_signature(tmp_path, monkeypatch):
    """A store made with other metric versions is refused, not silently mixed."""
    assert [m.name for m in metrics.metrics()] == ["counts", "free_region", "grashof",
                                                  "free_radius", "mode_free_radius"]
    spec = MODELS / "four_bar" / "crank_rocker.toml"
    kw = dict(out=tmp_path, workers=1, resolution=32, progress=False)
    cc.sweep(spec, [cc.Range("crank", 0.4, 0.4, 1)], **kw)
    monkeypatch.setattr(metrics_base, "_REGISTRY", dict(metrics_base._REGISTRY))

    @metrics.register
    class Links(metrics.Metric):
        name = "links"
        version = 1
        keys = ("n_joints",)

        def compute(self, mech, generic, result):
            return {"n_joints": len(mech.joints)}

    with pytest.raises(cc.SweepError, match="differs in metrics"):
        cc.sweep(spec, [cc.Range("crank", 0.4, 0.4, 1)], **kw)
    res = cc.sweep(spec, [cc.Range("crank", 0.4, 0.4, 1)], **{**kw, "out": tmp_path / "b"})
    assert res.records[0]["metrics"]["n_joints"] == 3
