"""Pictures of a mechanism and its singularities.

* :func:`show` -- draw configurations in meshcat (from a notebook:
  ``vis = closedchain.viz.show(mech, [q]); vis.jupyter_cell()``);
* :func:`export_html` -- the same as a self-contained static HTML file;
* :mod:`closedchain.viz.plots` -- SVG pictures of a scan (:mod:`closedchain.viz.svg`).

Imports are lazy: meshcat loads only when used.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any


def show(mechanism: Any, configurations: Any, **kwargs: Any) -> Any:
    """See :func:`closedchain.viz.meshcat_view.show`."""
    from .meshcat_view import show as _show

    return _show(mechanism, configurations, **kwargs)


def export_html(mechanism: Any, configurations: Any, path: str | Path, *, generic: Any = None,
                labels: Any = None, package_dirs: Any = ()) -> Path:
    """Write configurations (classified, with their singularity cues) as a static HTML file.

    ``package_dirs``: more folders to look meshes up in. The page embeds the mesh files
    drawn (:func:`closedchain.viz.meshcat_view.mesh_files`) and lists them.
    """
    import numpy as np

    from ..classify import classify_batch, generic_ranks
    from .meshcat_view import export_html as _export
    from .meshcat_view import pose_scenes, visual_model

    Q = np.atleast_2d(np.asarray(configurations, dtype=float))
    generic = generic or generic_ranks(mechanism)
    cls = classify_batch(mechanism, Q, generic)
    poses = pose_scenes(mechanism, list(Q), cls, labels,
                        geom=visual_model(mechanism, package_dirs))
    return _export(mechanism, poses, Path(path), package_dirs=package_dirs)


__all__ = ["export_html", "show"]
