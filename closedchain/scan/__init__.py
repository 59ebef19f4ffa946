"""Map the whole configuration space and find every singular set (``closedchain scan``).

One module per job:

* :mod:`~closedchain.scan.cover` -- the cover: every branch of the C-space, traced;
* :mod:`~closedchain.scan.detect` -- detection along the cover, refinement onto the
  singular sets with extended systems, tracing of singular curves;
* :mod:`~closedchain.scan.results` -- the frozen results, to and from ``scan.json``;
* :mod:`~closedchain.scan.io` -- the output files (a registry of formats) and reading them;
* :mod:`~closedchain.scan.zones` -- a held slice's singularity-free disks (``free_radius``,
  ``mode_free_radius``);
* :mod:`~closedchain.scan.stack` -- stacks of slices (``--slices``), in parallel;
* :mod:`~closedchain.scan.run` -- :func:`scan`, which runs them in order.

The text summary is :func:`closedchain.report.scan_text`.
"""

from __future__ import annotations

from ..exceptions import StructureError
from .detect import nearest_on_branch
from .io import OutputFormat, formats, prepare_output, read_scan, register_format, write_results
from .results import Cover, ScanResult, SingularBranch, SingularPoint
from .run import scan

__all__ = ["Cover", "OutputFormat", "ScanResult", "SingularBranch", "SingularPoint",
           "StructureError", "formats", "nearest_on_branch", "prepare_output", "read_scan",
           "register_format", "scan", "write_results"]
