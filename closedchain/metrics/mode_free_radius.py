"""``mode_free_radius``: the singularity-free disk of a held slice in the robot's own mode
(``sweep --hold``).

With holds leaving two free end-effector positions, the radius [m] of the largest disk
about the nominal pose's that the nominal's working and assembly mode covers with no
actuator singularity, no rim of its workspace and no joint limit
(:func:`closedchain.scan.zones.mode_free_radius`). Where the actuator locus depends on the
mode (a Delta), this ranks designs; ``free_radius``, which avoids every mode's locus, does
not. ``None`` without such holds. With ``sweep --slices`` it is the smallest over the
design's slices (closedchain/sweep.py).
"""

from __future__ import annotations

from typing import Any

from ..classify import GenericRanks
from ..mechanism import Mechanism
from ..scan.results import ScanResult
from .base import Metric, register


@register
class ModeFreeRadius(Metric):
    name = "mode_free_radius"
    version = 1
    keys = ("mode_free_radius",)

    def compute(self, mech: Mechanism, generic: GenericRanks, result: ScanResult
                ) -> dict[str, Any]:
        return {"mode_free_radius": result.mode_free_radius}
