"""URDF rewrites for invariance tests (plain XML editing, no closedchain code)."""

from __future__ import annotations

import xml.etree.ElementTree as ET


def _floats(text: str | None, n: int = 3) -> list[float]:
    return [float(x) for x in (text or " ".join(["0"] * n)).split()]


def _fmt(v: list[float]) -> str:
    return " ".join(repr(x) for x in v)


def transform_base(urdf: str, xyz: tuple[float, float, float], yaw: float) -> str:
    """Put the whole mechanism on a new root link through a fixed joint (xyz, yaw)."""
    root = ET.fromstring(urdf)
    children = {j.find("child").get("link") for j in root.iter("joint")}
    old_root = next(lk.get("name") for lk in root.iter("link") if lk.get("name") not in children)
    root.insert(0, ET.Element("link", name="moved_world"))
    j = ET.SubElement(root, "joint", name="moved_base", type="fixed")
    ET.SubElement(j, "parent", link="moved_world")
    ET.SubElement(j, "child", link=old_root)
    ET.SubElement(j, "origin", xyz=_fmt(list(xyz)), rpy=_fmt([0.0, 0.0, yaw]))
    return ET.tostring(root, encoding="unicode")


def scale_lengths(urdf: str, s: float) -> str:
    """Multiply every length (joint origins, prismatic limits) by s."""
    root = ET.fromstring(urdf)
    for j in root.iter("joint"):
        o = j.find("origin")
        if o is not None:
            o.set("xyz", _fmt([s * x for x in _floats(o.get("xyz"))]))
        lim = j.find("limit")
        if lim is not None and j.get("type") == "prismatic":
            for k in ("lower", "upper"):
                lim.set(k, repr(s * float(lim.get(k))))
    return ET.tostring(root, encoding="unicode")


def offset_joints(urdf: str, offsets: dict[str, float]) -> str:
    """Turn the zero of z-axis revolute/continuous joints: origin yaw += δ (so q' = q − δ)."""
    root = ET.fromstring(urdf)
    for j in root.iter("joint"):
        if j.get("name") in offsets:
            assert _floats(j.find("axis").get("xyz")) == [0.0, 0.0, 1.0]
            o = j.find("origin")
            rpy = _floats(o.get("rpy"))
            assert rpy[:2] == [0.0, 0.0]
            rpy[2] += offsets[j.get("name")]
            o.set("rpy", _fmt(rpy))
    return ET.tostring(root, encoding="unicode")


def limit_joints(urdf: str, limits: dict[str, tuple[float, float]]) -> str:
    """Make the named joints revolute with the given limits [rad] (axis and origin kept)."""
    root = ET.fromstring(urdf)
    found = set()
    for j in root.iter("joint"):
        name = j.get("name")
        if name in limits:
            j.set("type", "revolute")
            for old in j.findall("limit"):
                j.remove(old)
            lo, hi = limits[name]
            ET.SubElement(j, "limit", lower=repr(lo), upper=repr(hi), effort="1", velocity="1")
            found.add(name)
    assert found == set(limits), f"no joints {set(limits) - found}"
    return ET.tostring(root, encoding="unicode")
