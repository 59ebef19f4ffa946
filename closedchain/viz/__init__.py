"""Pictures of a mechanism and its singularities.

* :func:`show` -- draw configurations in meshcat (from a notebook:
  ``vis = closedchain.viz.show(mech, [q]); vis.jupyter_cell()``);
* :func:`export_html` -- the same as a self-contained static HTML file;
* :mod:`closedchain.viz.plots` -- matplotlib pictures of a scan.

Imports are lazy: meshcat and matplotlib load only when used.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any


def show(mechanism: Any, configurations: Any, **kwargs: Any) -> Any:
    """See :func:`closedchain.viz.meshcat_view.show`."""
    from .meshcat_view import show as _show

    return _show(mechanism, configurations, **kwargs)


def export_html(mechanism: Any, configurations: Any, path: str | Path, *, generic: Any = None,
                labels: Any = None) -> Path:
    """Write configurations (classified, with their singularity cues) as a static HTML file."""
    import numpy as np

    from ..classify import classify_batch, generic_ranks
    from .meshcat_view import export_html as _export
    from .meshcat_view import pose_scenes

    Q = np.atleast_2d(np.asarray(configurations, dtype=float))
    generic = generic or generic_ranks(mechanism)
    cls = classify_batch(mechanism, Q, generic)
    return _export(mechanism, pose_scenes(mechanism, list(Q), cls, labels), Path(path))


__all__ = ["export_html", "show"]
