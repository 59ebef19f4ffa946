"""``free_radius``: the largest singularity-free disk of a held slice (``sweep --hold``).

With holds leaving two free end-effector positions (x, y with the orientation and height
held), the radius [m] of the largest disk in them, centred at the nominal pose's, holding
no actuator singularity of the slice in any mode (:func:`closedchain.scan.zones.
free_radius`): the classical singularity-free zone of a Gough-Stewart platform or a 3-RPR
(Li, Gosselin & Richard 2006), whose locus depends on the pose only. Where it depends on
the mode too (a Delta, a 3-RRR), rank by ``mode_free_radius``. ``None`` without such
holds, where the nominal pose does not close the loops, or where the slice has no
actuator singularity. With ``sweep --slices`` the
record is the design's worst slice's (closedchain/sweep.py): the smallest free radius over
the stack.
"""

from __future__ import annotations

from typing import Any

from ..classify import GenericRanks
from ..mechanism import Mechanism
from ..scan.results import ScanResult
from .base import Metric, register


@register
class FreeRadius(Metric):
    name = "free_radius"
    version = 1
    keys = ("free_radius",)

    def compute(self, mech: Mechanism, generic: GenericRanks, result: ScanResult
                ) -> dict[str, Any]:
        return {"free_radius": result.free_radius}
