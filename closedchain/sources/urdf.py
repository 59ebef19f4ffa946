"""URDF, with the loops a Gepetto ``robot.yaml`` beside it names.

Gepetto's example-parallel-robots (and its toolbox) describe a closed chain as a URDF tree
cut open at pairs of frames, plus a ``robot.yaml``::

    closed_loop: [['closedloop1_A', 'closedloop1_B']]   # frame pairs, one per cut
    type: ['6d']                                          # '3d' point or '6d' weld
    name_mot: ['mot1', 'mot2']                            # actuated joints
    joint_name: [...]                                     # optional: joints to re-type,
    joint_type: ['SPHERICAL' | 'FIXED' | 'UJOINTXY', ...] #   with their new types

``3d`` becomes a ``point`` loop and ``6d`` a ``weld``; ``FIXED`` joints are locked at 0.
A ``6d`` type is what Gepetto's generator writes by default, and is often wrong (a cut
whose two sides meet at a spherical joint cannot be welded): ``closedchain init`` tests each
weld and offers ``point`` where the weld cannot close.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..exceptions import SpecError
from . import Description, Reader, register

SIDECAR = "robot.yaml"
_TYPES = {"3d": "point", "6d": "weld"}


def read_robot_yaml(path: Path) -> tuple[dict[str, Any], list[str], list[str]]:
    """Spec tables from a Gepetto ``robot.yaml``.

    Returns:
        ``(tables, inferred, unresolved)``; ``tables["origins"]`` maps spec keys to
        ``(file, entry)`` (popped by the readers into :attr:`Description.origins`).

    Raises:
        SpecError: Not YAML, or an entry of the wrong shape (naming it).
    """
    import yaml

    f = str(path)
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1})" if mark is not None else ""
        what = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise SpecError(f, None, f"not valid YAML{where}: {what}") from None
    if not isinstance(data, dict):
        raise SpecError(f, None, "must be a mapping with closed_loop, type, name_mot")
    known = {"closed_loop", "type", "name_mot", "joint_name", "joint_type"}
    inferred: list[str] = []
    unresolved = [f"{SIDECAR}: key {k!r} not understood, ignored" for k in data
                  if k not in known]
    pairs = data.get("closed_loop", [])
    if not isinstance(pairs, list) or not all(
            isinstance(p, list) and len(p) == 2 and all(isinstance(s, str) for s in p)
            for p in pairs):
        raise SpecError(f, "closed_loop", f"must be a list of frame pairs, got {pairs!r}")
    types = data.get("type", ["6d"] * len(pairs))
    if not isinstance(types, list) or len(types) != len(pairs):
        raise SpecError(f, "type", f"must list one of '3d', '6d' per closed_loop pair "
                                   f"({len(pairs)}), got {types!r}")
    loops = []
    for i, (pair, t) in enumerate(zip(pairs, types, strict=True)):
        if t not in _TYPES:
            raise SpecError(f, f"type[{i}]", f"unknown cut type {t!r}; valid: 3d, 6d")
        loops.append({"name": f"cut{i}", "frames": list(pair), "type": _TYPES[t]})
        inferred.append(f"loop cut{i}: {pair[0]} - {pair[1]} ({t} -> {_TYPES[t]})")
    tables: dict[str, Any] = {"loops": loops}
    mot = data.get("name_mot")
    if mot is not None:
        if not isinstance(mot, list) or not all(isinstance(s, str) for s in mot):
            raise SpecError(f, "name_mot", f"must be a list of joint names, got {mot!r}")
        tables["actuation"] = {"joints": list(mot)}
        inferred.append(f"actuated: {', '.join(mot) or '(none)'}")
    else:
        unresolved.append(f"{SIDECAR}: no name_mot; actuation not set")
    jn, jt = data.get("joint_name", []), data.get("joint_type", [])
    if not isinstance(jn, list) or not isinstance(jt, list) or len(jn) != len(jt):
        raise SpecError(f, "joint_type", "joint_name and joint_type must be lists of one "
                                         "length")
    locked = {}
    for i, (n, t) in enumerate(zip(jn, jt, strict=True)):
        if t == "FIXED":
            locked[str(n)] = 0.0
            inferred.append(f"joint {n} FIXED -> locked at 0")
        elif t != "REVOLUTE":
            unresolved.append(f"{SIDECAR}: joint_type[{i}] {t} for {n!r}: re-typing a URDF "
                              "joint is not supported; the URDF's joint is used")
    if locked:
        tables["locked"] = locked
    origins = {f"loops[{i}].frames": (f, f"closed_loop[{i}]") for i in range(len(loops))}
    origins.update({f"loops[{i}]": (f, f"closed_loop[{i}]") for i in range(len(loops))})
    origins["actuation.joints"] = (f, "name_mot")
    tables["origins"] = origins
    return tables, inferred, unresolved


class UrdfReader(Reader):
    """A URDF file; loops from a ``robot.yaml`` beside it, if there is one."""

    name = "urdf"

    def accepts(self, path: Path, root_tag: str | None) -> bool:
        return root_tag == "robot"

    def read(self, path: Path) -> Description:
        sidecar = path.with_name(SIDECAR)
        pkg = (path.parent, path.parent.parent)
        if not sidecar.is_file():
            return Description(path, "urdf", path, pkg, {}, (),
                               (f"no {SIDECAR} beside the URDF: no loops are known; add "
                                "[[loops]] to the spec",))
        tables, inferred, unresolved = read_robot_yaml(sidecar)
        origins = tables.pop("origins")
        return Description(path, "urdf+robot.yaml", path, pkg, tables,
                           (f"loops from {sidecar}", *inferred), tuple(unresolved), origins)


register(UrdfReader())
