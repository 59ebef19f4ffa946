"""URDF mistakes said as what to change, before Pinocchio sees the file.

Pinocchio's URDF parser (urdfdom) answers a broken tree with "does not contain a valid URDF
model" (its reason goes to the C++ stderr) and a bad mimic with "The parent joint of the
mimic joint is not in the kinematic tree". :func:`check_tree` finds those mistakes in the
XML first and raises :class:`~closedchain.exceptions.URDFError` naming the joint or link
and the change to make; :func:`pinocchio_error` translates what Pinocchio still raises.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from typing import NoReturn

from .exceptions import URDFError

#: URDF joint types (urdfdom's).
JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
_MOVABLE = ("revolute", "continuous", "prismatic")
#: Numeric attributes: (element under <joint>, attribute, how many numbers).
_NUMBERS = (("origin", "xyz", 3), ("origin", "rpy", 3), ("axis", "xyz", 3),
            ("limit", "lower", 1), ("limit", "upper", 1), ("mimic", "multiplier", 1),
            ("mimic", "offset", 1))


def _numbers(text: str, n: int) -> bool:
    parts = text.split()
    try:
        [float(x) for x in parts]
    except ValueError:
        return False
    return len(parts) == n


def check_tree(root: ET.Element, file: str) -> None:
    """Check the URDF's links, joints, tree and mimic tags.

    Raises:
        URDFError: The first mistake, with the change that fixes it.
    """
    def fail(reason: str) -> NoReturn:
        raise URDFError(file, reason)

    if not (root.get("name") or "").strip():
        fail("the <robot> element has no name: give it name=\"...\"")
    links = [lk.get("name") for lk in root.findall("link")]
    if not links:
        fail("no <link> element: a URDF needs at least one link")
    seen: set[str | None] = set()
    for name in links:
        if name is None or not name.strip():
            fail("a <link> has no name: give it name=\"...\"")
        if name in seen:
            fail(f"link {name!r} is defined twice: each <link name> must be unique (rename "
                 "or remove one)")
        seen.add(name)
    joints = root.findall("joint")
    names: dict[str, ET.Element] = {}
    parent_of: dict[str, tuple[str, str]] = {}  # child link -> (parent link, joint)
    for j in joints:
        name = j.get("name")
        if name is None or not name.strip():
            fail("a <joint> has no name: give it name=\"...\"")
        assert name is not None
        if name in names:
            fail(f"joint {name!r} is defined twice: each <joint name> must be unique")
        names[name] = j
        kind = j.get("type")
        if kind not in JOINT_TYPES:
            fail(f"joint {name!r} has type {kind!r}; use one of {', '.join(JOINT_TYPES)}")
        ends = {}
        for end in ("parent", "child"):
            el = j.find(end)
            link = el.get("link") if el is not None else None
            if link is None:
                fail(f"joint {name!r} has no <{end} link=\"...\"/>")
            if link not in seen:
                fail(f"joint {name!r}: {end} link {link!r} is not defined; add "
                     f"<link name=\"{link}\"/> or correct the name (links: "
                     f"{', '.join(str(x) for x in links[:12])}"
                     f"{', ...' if len(links) > 12 else ''})")
            ends[end] = link
        child = ends["child"]
        if child in parent_of:
            first = parent_of[child][1]
            fail(f"link {child!r} is the child of two joints ({first!r} and {name!r}): a URDF "
                 "is a tree, so cut the closed chain there — give the second joint a new "
                 "child link and close the loop in the spec ([[loops]] frames = [new link, "
                 f"{child!r}])")
        parent_of[child] = (ends["parent"], name)
        for tag, attr, n in _NUMBERS:
            el = j.find(tag)
            if el is not None and el.get(attr) is not None and not _numbers(el.get(attr, ""),
                                                                            n):
                fail(f"joint {name!r}: <{tag} {attr}=\"{el.get(attr)}\"> must be {n} "
                     f"number{'s' if n > 1 else ''}")
    roots = [lk for lk in links if lk not in parent_of]
    if len(roots) > 1:
        fail(f"{len(roots)} root links ({', '.join(repr(r) for r in roots[:6])}): every link "
             f"but one must be a joint's child; connect {roots[1]!r} to the tree with a joint")
    if not roots:
        fail("the joints form a cycle (every link is a joint's child): a URDF is a tree, so "
             "cut the closed chain and close it in the spec's [[loops]]")
    for child in parent_of:  # a cycle beside the tree: a link that never reaches the root
        path = [child]
        while path[-1] in parent_of and len(path) <= len(links):
            path.append(parent_of[path[-1]][0])
        if path[-1] != roots[0]:
            fail(f"the joints form a cycle through link {child!r}: a URDF is a tree, so cut "
                 "the closed chain and close it in the spec's [[loops]]")
    for name, j in names.items():
        m = j.find("mimic")
        if m is None:
            continue
        leader = m.get("joint")
        if leader is None:
            fail(f"joint {name!r}: <mimic> needs joint=\"...\" (the joint it follows)")
        if leader == name:
            fail(f"joint {name!r} mimics itself: name the joint it follows in <mimic joint>")
        if leader not in names:
            fail(f"joint {name!r} mimics {leader!r}, which is not a joint of this URDF; "
                 f"correct <mimic joint=\"...\"> (a revolute, continuous or prismatic joint)")
        kind = names[leader].get("type")
        if kind not in _MOVABLE:
            fail(f"joint {name!r} mimics {leader!r}, a {kind} joint; a mimic joint must follow "
                 "a revolute, continuous or prismatic joint")


def pinocchio_error(exc: Exception, root: ET.Element, file: str) -> URDFError:
    """The :class:`URDFError` for an error Pinocchio raised building the model of ``root``:
    said as what to change where it is known, Pinocchio's words otherwise."""
    text = str(exc)
    if "mimic" in text:
        pairs = []
        for j in root.findall("joint"):
            m = j.find("mimic")
            if m is not None:
                pairs.append((j.get("name"), m.get("joint")))
        which = ", ".join(f"{a!r} mimics {b!r}" for a, b in pairs) or "a mimic joint"
        return URDFError(file, f"Pinocchio cannot place the mimic joints ({which}): it builds "
                               "the tree depth first, and a mimic joint must come after the "
                               "joint it follows (below it, or on a branch reached first); "
                               "let the other joint mimic this one (multiplier 1/m, offset "
                               "−offset/m), or lock one of them in the spec's [locked]")
    return URDFError(file, f"Pinocchio cannot build a model: {text}")
