"""xacro: expanded to a URDF with ``xacrodoc`` (no ROS needed), then read as a URDF (so a
``robot.yaml`` beside the xacro file gives the loops, as beside a URDF).

``$(find pkg)`` and ``package://`` resolve through ROS_PACKAGE_PATH where set, and through
the folders above the file (``xacrodoc``'s ``walk_up``).
"""

from __future__ import annotations

from pathlib import Path

from ..exceptions import SpecError
from . import Description, Reader, register, write_generated
from .urdf import SIDECAR, read_robot_yaml


class XacroReader(Reader):
    """A ``.xacro`` file (or a URDF file that uses xacro macros)."""

    name = "xacro"

    def accepts(self, path: Path, root_tag: str | None) -> bool:
        return path.suffix.lower() == ".xacro"

    def read(self, path: Path) -> Description:
        try:
            from xacrodoc import XacroDoc
        except ImportError:  # pragma: no cover - a dependency of closedchain
            raise SpecError(str(path), None, "reading xacro needs the xacrodoc package "
                                             "(pip install xacrodoc)") from None
        try:
            text = XacroDoc.from_file(str(path)).to_urdf_string()
        except Exception as exc:  # xacro raises many kinds; each is the user's file at fault
            msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise SpecError(str(path), None, f"xacro does not expand: {msg}") from None
        urdf = write_generated(path, text)
        pkg = (path.parent, path.parent.parent)
        inferred = [f"expanded with xacrodoc into {urdf}"]
        sidecar = path.with_name(SIDECAR)
        if not sidecar.is_file():
            return Description(path, "xacro", urdf, pkg, {}, tuple(inferred),
                               (f"no {SIDECAR} beside the file: no loops are known; add "
                                "[[loops]] to the spec",))
        tables, more, unresolved = read_robot_yaml(sidecar)
        origins = tables.pop("origins")
        return Description(path, "xacro", urdf, pkg, tables,
                           (*inferred, f"loops from {sidecar}", *more), tuple(unresolved),
                           origins)


register(XacroReader())
