"""Robot descriptions as they come: what a URDF (with a Gepetto ``robot.yaml`` beside it), an
MJCF file or a xacro file already says about its closed chain.

A *reader* turns one kind of description into a :class:`Description`: a URDF that Pinocchio
can build (the file itself, or one generated into the cache), plus the spec tables the source
implies (``loops``, ``actuation``, ``end_effector``, ``nominal``) and two lists of lines for
the user: what was inferred and what could not be. ``closedchain init`` writes those tables
as an editable spec; a spec whose ``urdf`` names such a source, or a source given in place of
a spec, uses them directly for every table the spec leaves out.

Adding a kind of description is one module with a :class:`Reader` subclass registered with
:func:`register` and its test.
"""

from __future__ import annotations

import hashlib
import os
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..exceptions import SpecError

#: Suffixes of description files that may stand in place of a spec (``closedchain info X``).
DESCRIPTION_SUFFIXES: tuple[str, ...] = (".urdf", ".xml", ".mjcf", ".xacro")


@dataclass(frozen=True)
class Description:
    """What a robot description says about its closed chain.

    Attributes:
        source: The file the user named.
        kind: ``"urdf"``, ``"urdf+robot.yaml"``, ``"mjcf"`` or ``"xacro"``.
        urdf_path: A URDF file Pinocchio builds (the source itself, or generated).
        package_dirs: Folders that resolve ``package://`` mesh URIs.
        tables: Spec tables implied by the source (TOML spec keys: ``loops``, ``actuation``,
            ``end_effector``, ``nominal``, ``locked``); absent keys are not implied.
        inferred: One line per fact read from the source (for ``init``'s report).
        unresolved: One line per thing the source does not say or that could not be used.
        origins: Where each table entry was read: spec key prefix (``loops[0]``,
            ``actuation.joints``) -> (file, entry there), so errors name the right file.
    """

    source: Path
    kind: str
    urdf_path: Path
    package_dirs: tuple[Path, ...]
    tables: Mapping[str, Any] = field(default_factory=dict)
    inferred: tuple[str, ...] = ()
    unresolved: tuple[str, ...] = ()
    origins: Mapping[str, tuple[str, str]] = field(default_factory=dict)


class Reader(ABC):
    """One kind of robot description."""

    #: Short name (``"urdf"``, ``"mjcf"``, ...).
    name: str = ""

    @abstractmethod
    def accepts(self, path: Path, root_tag: str | None) -> bool:
        """Whether this reader reads ``path`` (``root_tag``: its XML root element, if XML)."""

    @abstractmethod
    def read(self, path: Path) -> Description:
        """Read the description.

        Raises:
            SpecError: Naming the file and the entry at fault.
        """


_READERS: list[Reader] = []


def register(reader: Reader) -> Reader:
    """Register a reader (the first that accepts a file reads it)."""
    _READERS.append(reader)
    return reader


def _root_tag(path: Path) -> str | None:
    """The XML root element's tag without reading the whole file, or ``None``."""
    import xml.etree.ElementTree as ET

    try:
        for _event, elem in ET.iterparse(str(path), events=("start",)):
            return str(elem.tag)
    except (ET.ParseError, OSError):
        return None
    return None


#: Reader modules, in the order they are asked (each registers its reader on import).
BUILTIN = ("urdf", "mjcf", "xacro")


def _load_builtin() -> None:
    import importlib

    if not _READERS:
        for mod in BUILTIN:
            try:
                importlib.import_module(f"{__name__}.{mod}")
            except ModuleNotFoundError as exc:  # pragma: no cover - not in this build
                if exc.name != f"{__name__}.{mod}":
                    raise


def read_description(path: str | Path) -> Description:
    """Read a robot description with the first reader that accepts it.

    Raises:
        SpecError: The file is missing, of no known kind, or wrong (naming the entry).
    """
    _load_builtin()
    p = Path(path).resolve()
    if not p.is_file():
        raise SpecError(str(path), None, "robot description not found")
    tag = _root_tag(p) if p.suffix.lower() != ".xacro" else None
    for r in _READERS:
        if r.accepts(p, tag):
            return r.read(p)
    # anything else is taken as a URDF, whose checks say what is wrong with it
    return next(r for r in _READERS if r.name == "urdf").read(p)


def default_name(path: Path) -> str:
    """A mechanism's name for a description file: its stem (``robot.urdf.xacro`` ->
    ``robot``), or its folder's name for the generic stems Gepetto and Menagerie use
    (``robot.urdf``, ``scene.xml``)."""
    stem = path.stem.removesuffix(".urdf")
    return path.resolve().parent.name if stem in ("robot", "model", "scene") else stem


def cache_dir() -> Path:
    """Folder for generated URDFs: ``$CLOSEDCHAIN_CACHE``, else ``$XDG_CACHE_HOME/closedchain``
    (``~/.cache/closedchain``)."""
    env = os.environ.get("CLOSEDCHAIN_CACHE")
    if env:
        return Path(env)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "closedchain"


def write_generated(source: Path, text: str, suffix: str = ".urdf") -> Path:
    """Write a generated file into the cache, named by its source and content hash (so
    every process that regenerates it finds the same file), atomically."""
    d = cache_dir()
    d.mkdir(parents=True, exist_ok=True)
    digest = hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]
    out = d / f"{source.stem}-{digest}{suffix}"
    if not out.is_file():
        tmp = out.with_name(f".{out.name}.{os.getpid()}.tmp")
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, out)
    return out
