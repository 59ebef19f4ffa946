"""``grashof``: the Grashof class of a one-degree-of-freedom four-bar, *derived from the
computed C-space*.

Along each traced branch: does the input angle wind a full turn, does the output (the other
ground joint), does the coupler? Bifurcation points mean a change point. (The length
inequality is what the tests compare it with, design by design.)
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..angles import wrap_difference
from ..classify import GenericRanks
from ..mechanism import Mechanism
from ..scan.results import ScanResult
from .base import Metric, register

GRASHOF_CLASSES = ("crank-rocker", "rocker-crank", "double-crank", "double-rocker",
                   "change-point", "triple-rocker")


def _winds(angles: np.ndarray, closed: bool) -> bool:
    """Whether a sampled closed curve's angle makes a full turn."""
    if len(angles) < 3 or not closed:
        return False
    d = np.diff(np.concatenate([angles, angles[:1]]))
    d = wrap_difference(d)
    return abs(d.sum()) > math.pi


def grashof_class(mech: Mechanism, result: ScanResult) -> str | None:
    """The Grashof class of a four-bar from its computed C-space (``None`` if not a four-bar:
    mobility 1, one point loop, three revolute joints, two of them on the ground)."""
    ground = [j for j in mech.joints if mech.model.parents[j.id] == 0]
    if (result.mobility != 1 or len(mech.joints) != 3 or len(mech.loops) != 1
            or not all(j.is_angle for j in mech.joints) or len(ground) != 2
            or mech.n_actuated != 1):
        return None
    inp = next(j for j in mech.joints if j.actuated)
    if inp not in ground:
        return None
    out = next(j for j in ground if j is not inp)
    coupler = next(j for j in mech.joints if j not in ground)
    if any("configuration_space" in p.classification.types for p in result.singular_points):
        return "change-point"
    cols = {j.name: i for i, j in enumerate(mech.joints)}
    C = mech.coordinates(result.cover.q)
    full = {"in": False, "out": False, "coupler": False}
    for cid in np.unique(result.cover.curve):
        idx = result.cover.curve == cid
        closed = bool(result.cover.closed.get(int(cid), False))
        a = C[idx]
        full["in"] |= _winds(a[:, cols[inp.name]], closed)
        full["out"] |= _winds(a[:, cols[out.name]], closed)
        # the coupler's angle to the ground: input angle + relative coupler joint angle
        full["coupler"] |= _winds(a[:, cols[inp.name]] + a[:, cols[coupler.name]], closed)
    if full["in"] and full["out"]:
        return "double-crank"
    if full["in"]:
        return "crank-rocker"
    if full["out"]:
        return "rocker-crank"
    return "double-rocker" if full["coupler"] else "triple-rocker"


@register
class Grashof(Metric):
    name = "grashof"
    version = 1
    keys = ("grashof",)

    def compute(self, mech: Mechanism, generic: GenericRanks, result: ScanResult
                ) -> dict[str, Any]:
        return {"grashof": grashof_class(mech, result)}
