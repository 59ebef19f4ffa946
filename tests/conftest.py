"""Shared fixtures: shipped models, a random spatial test mechanism, URDF rewriting."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
MODELS = ROOT / "models"
sys.path.insert(0, str(Path(__file__).resolve().parent))

import closedchain as cc  # noqa: E402


@pytest.fixture(autouse=True, scope="session")
def _generated_urdfs_in_tmp(tmp_path_factory):
    """URDFs generated from MJCF and xacro go to a temporary cache, not ~/.cache."""
    import os

    old = os.environ.get("CLOSEDCHAIN_CACHE")
    os.environ["CLOSEDCHAIN_CACHE"] = str(tmp_path_factory.mktemp("closedchain-cache"))
    yield
    if old is None:
        del os.environ["CLOSEDCHAIN_CACHE"]
    else:
        os.environ["CLOSEDCHAIN_CACHE"] = old


@pytest.fixture(autouse=True, scope="session")
def _dask_scratch_in_tmp(tmp_path_factory):
    """Dask's worker scratch space (the tests' LocalClusters and the CLI's
    ``--scheduler local-cluster`` they start) goes to the session's temporary folder, not
    to ``dask-scratch-space`` in the system's (which outlived every run)."""
    import os

    old = os.environ.get("DASK_TEMPORARY_DIRECTORY")
    os.environ["DASK_TEMPORARY_DIRECTORY"] = str(tmp_path_factory.mktemp("dask"))
    if "dask" in sys.modules:  # imported already: read the variable again
        sys.modules["dask"].config.refresh()
    yield
    if old is None:
        del os.environ["DASK_TEMPORARY_DIRECTORY"]
    else:
        os.environ["DASK_TEMPORARY_DIRECTORY"] = old


def shipped_specs() -> list[Path]:
    """Every spec under models/ (a new model cannot be added untested)."""
    return sorted(MODELS.glob("*/*.toml"))


def spatial_urdf(rng: np.random.Generator) -> str:
    """Two random spatial branches (revolute + prismatic joints, random axes and offsets)."""
    def vec() -> str:
        return " ".join(f"{x:.6f}" for x in rng.normal(size=3))

    def axis() -> str:
        a = rng.normal(size=3)
        return " ".join(f"{x:.6f}" for x in a / np.linalg.norm(a))

    links = ['<link name="base"/>']
    joints = []
    for br in ("a", "b"):
        parent = "base"
        for k in range(4):
            child = f"{br}{k}"
            links.append(f'<link name="{child}"/>')
            kind = "prismatic" if k == 2 else ("revolute" if k == 1 else "continuous")
            lim = '<limit lower="-2" upper="2" effort="1" velocity="1"/>' if kind != "continuous" \
                else ""
            joints.append(f'<joint name="{br}j{k}" type="{kind}"><parent link="{parent}"/>'
                          f'<child link="{child}"/><origin xyz="{vec()}" rpy="{vec()}"/>'
                          f'<axis xyz="{axis()}"/>{lim}</joint>')
            parent = child
        links.append(f'<link name="{br}_tip"/>')
        joints.append(f'<joint name="{br}_tipj" type="fixed"><parent link="{parent}"/>'
                      f'<child link="{br}_tip"/><origin xyz="{vec()}" rpy="{vec()}"/></joint>')
    return '<robot name="spatial">' + "".join(links + joints) + "</robot>"


@pytest.fixture
def spatial(tmp_path: Path):
    """Factory: a spatial two-branch mechanism closed by a loop of the given type."""
    def make(loop_type: str, seed: int = 0) -> cc.Mechanism:
        rng = np.random.default_rng(seed)
        (tmp_path / "spatial.urdf").write_text(spatial_urdf(rng))
        (tmp_path / "spatial.toml").write_text(
            'name = "spatial"\nurdf = "spatial.urdf"\n[[loops]]\nname = "cut"\n'
            f'frames = ["a_tip", "b_tip"]\ntype = "{loop_type}"\n'
            '[actuation]\njoints = ["aj0", "bj0"]\n'
            '[end_effector]\nframe = "a2"\n')
        return cc.load(tmp_path / "spatial.toml")
    return make


#: The yaw slices [rad] of :func:`three_rpr_stack`.
THREE_RPR_YAWS = (0.2, 0.3, 0.4)


@pytest.fixture(scope="session")
def three_rpr_stack(tmp_path_factory) -> Path:
    """The scan.json of a small stack of the 3-RPR (yaw slices THREE_RPR_YAWS, resolution
    16): its singular surfaces are lofted in test_loft and shown in test_view."""
    from closedchain.cli import main

    out = tmp_path_factory.mktemp("three-rpr-stack")
    y = THREE_RPR_YAWS
    assert main(["scan", str(MODELS / "three_rpr" / "three_rpr.toml"), "--slices",
                 f"yaw={y[0]}:{y[-1]}:{len(y)}", "--resolution", "16", "--workers", "1",
                 "--out", str(out), "--quiet"]) == 0
    return out / "scan.json"


def no_held_guesses(mech, rng, n=0):
    """A stand-in for :func:`closedchain.scan.cover.held_joint_guesses` that gives none."""
    return np.zeros((0, mech.nq)), np.zeros((0, mech.nv), dtype=bool)
