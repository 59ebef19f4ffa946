"""Colours by singularity type, shared by the SVG pictures and the meshcat scenes."""

from __future__ import annotations

from collections.abc import Sequence

#: Colours (0xRRGGBB) by singularity type and by scene element.
COLORS = {
    "configuration_space": 0xD62728,
    "actuator/nondegenerate": 0xFF7F0E,
    "actuator/degenerate": 0x9467BD,
    "actuator": 0xFF7F0E,
    "end_effector": 0x1F77B4,
    "link": 0x9A9A9A,
    "joint": 0x444444,
    "actuated_joint": 0x2CA02C,
    "loop": 0xE377C2,
    "end_effector_frame": 0x17BECF,
    "motion": 0x222222,
    "free_region": 0x2CA02C,
}


def hex_color(key: str) -> str:
    """``COLORS[key]`` as an SVG / CSS colour, ``#rrggbb``."""
    return f"#{COLORS[key]:06x}"


def type_key(types: Sequence[str], actuator_singularity: str | None,
             traced: str | None = None) -> str:
    """The colour key of a singular set: ``configuration_space`` over everything, then the
    traced type (``actuator/<degenerate|nondegenerate>`` for actuator singularities)."""
    if "configuration_space" in types:
        return "configuration_space"
    t = traced or (types[0] if types else "actuator")
    if t == "actuator" and actuator_singularity:
        return f"actuator/{actuator_singularity}"
    return t
