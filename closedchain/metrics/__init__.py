"""Design metrics computed from a scan: what ``closedchain sweep`` records per design.

Built in, in record order: ``counts`` (mobility, assembles, singular points and branches
per type), ``free_region`` (``free_fraction`` and the manipulability over the nominal
mode's singularity-free region), ``grashof`` (the Grashof class of a four-bar from its
computed C-space), ``free_radius`` (the singularity-free disk of a held slice),
``mode_free_radius`` (that disk in the nominal's mode). A new
metric is a module here with a :class:`Metric` subclass decorated with :func:`register`,
imported below.
"""

from __future__ import annotations

from typing import Any

from ..classify import GenericRanks
from ..mechanism import Mechanism
from ..scan.results import ScanResult
from . import counts, free_region, grashof  # noqa: F401  (registers the built-in metrics)
from . import free_radius as _free_radius_module  # noqa: F401  (registered after grashof)
from . import mode_free_radius as _mode_free_radius_module  # noqa: F401  (then this one)
from .base import Metric, metrics, register
from .free_region import free_region as free_region_metrics
from .grashof import GRASHOF_CLASSES, grashof_class


def design_metrics(mech: Mechanism, generic: GenericRanks, result: ScanResult
                   ) -> dict[str, Any]:
    """Every registered metric of one scanned design, as one JSON-ready record."""
    out: dict[str, Any] = {}
    for m in metrics():
        out.update(m.compute(mech, generic, result))
    return out


def versions() -> dict[str, int]:
    """``{metric name: version}`` of every registered metric (part of a sweep's
    signature)."""
    return {m.name: m.version for m in metrics()}


__all__ = ["GRASHOF_CLASSES", "Metric", "design_metrics", "free_region_metrics",
           "grashof_class", "metrics", "register", "versions"]
