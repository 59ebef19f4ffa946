"""A scan's files: the output formats (a registry), atomic writes, and reading scan.json.

``write_results`` writes every registered output format, then the pictures, then
``scan.json`` -- last and atomically, so a folder holding a ``scan.json`` is complete.

Adding an output format is one module (a subclass of :class:`OutputFormat` decorated with
:func:`register_format`, imported in ``closedchain/scan/__init__.py``) and its test.
"""

from __future__ import annotations

import csv
import io
import json
import os
import tempfile
from abc import ABC, abstractmethod
from collections.abc import Callable
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from ..classify import TYPES
from ..exceptions import ConfigurationError, OutputError
from ..mechanism import Mechanism
from .detect import value_matrix, values_of_rows
from .results import ScanResult
from .stack import SliceStack

SCAN_JSON = "scan.json"


class OutputFormat(ABC):
    """One file a scan writes beside ``scan.json``.

    Class attributes:
        filename: The file's name in the output folder.
    """

    filename: ClassVar[str]

    @abstractmethod
    def render(self, result: ScanResult, mech: Mechanism) -> str:
        """The file's text."""


_FORMATS: list[OutputFormat] = []


def register_format(cls: type[OutputFormat]) -> type[OutputFormat]:
    """Class decorator: write this format on every scan."""
    if any(f.filename == cls.filename for f in _FORMATS) or cls.filename == SCAN_JSON:
        raise ValueError(f"output file {cls.filename!r} registered twice")
    _FORMATS.append(cls())
    return cls


def formats() -> list[OutputFormat]:
    """The registered output formats, in registration order."""
    return list(_FORMATS)


@register_format
class CoverCSV(OutputFormat):
    """``cover.csv``: every cover sample with its curve, joint values [rad, m], σ_min per
    matrix and the manipulability volume."""

    filename = "cover.csv"

    def render(self, result: ScanResult, mech: Mechanism) -> str:
        buf = io.StringIO()
        w = csv.writer(buf)
        names = mech.joint_names
        kinds = [k for k in TYPES if k in result.cover.sigma]
        extra = ["manipulability"] if "manipulability" in result.cover.sigma else []
        w.writerow(["curve", *names, *[f"sigma_{k}" for k in kinds], *extra])
        cols = [*kinds, *extra]
        if mech.scalar_joints:  # numbers only: one format string a row (csv's own text)
            X = value_matrix(mech, result.cover.q)
            S = np.column_stack([np.asarray(result.cover.sigma[k], dtype=float) for k in cols]
                                ) if cols else np.zeros((len(X), 0))
            line = ",".join(["%d", *["%.10g"] * X.shape[1], *["%.6g"] * len(cols)]) + "\r\n"
            buf.write("".join(line % (c, *x, *v) for c, x, v in zip(
                np.asarray(result.cover.curve, dtype=int).tolist(), X.tolist(), S.tolist(),
                strict=True)))
            return buf.getvalue()
        for i, vals in enumerate(values_of_rows(mech, result.cover.q)):
            w.writerow([int(result.cover.curve[i]), *[_csv(vals[n]) for n in names],
                        *[f"{result.cover.sigma[k][i]:.6g}" for k in cols]])
        return buf.getvalue()


def _csv(v: Any) -> str:
    return " ".join(f"{x:.10g}" for x in v) if isinstance(v, list) else f"{v:.10g}"


def prepare_output(out: Path) -> Path:
    """Create ``out`` and check it is writable, before any work is done.

    Raises:
        OutputError: It cannot be created or written.
    """
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = tempfile.NamedTemporaryFile(dir=out, prefix=".write-test.", delete=True)
        probe.close()
    except OSError as exc:
        raise OutputError(str(out), f"cannot write the results here: {exc.strerror or exc}"
                          ) from None
    return out


def write_results(result: ScanResult, mech: Mechanism, out: Path,
                  plots: Callable[[Path], list[Path]] | None = None) -> list[Path]:
    """Write every output format, the pictures (``plots(out)``) and ``scan.json`` into
    ``out``.

    ``scan.json`` is written last and atomically, so a folder holding one is complete; a
    stale ``scan.json`` from an earlier run is removed first.
    """
    prepare_output(out)
    (out / SCAN_JSON).unlink(missing_ok=True)
    written = [atomic_write(out / f.filename, f.render(result, mech)) for f in _FORMATS]
    if plots is not None:
        written += plots(out)
    text = json.dumps(result.to_json(mech), indent=1, allow_nan=False)
    written.append(atomic_write(out / SCAN_JSON, text + "\n"))
    return written


def write_stack(stack: SliceStack, mech: Mechanism, out: Path,
                plots: Callable[[Path], list[Path]] | None = None) -> list[Path]:
    """Write a stack's pictures, then its ``scan.json`` (last, atomically)."""
    prepare_output(out)
    (out / SCAN_JSON).unlink(missing_ok=True)
    written = plots(out) if plots is not None else []
    text = json.dumps(stack.to_json(mech), indent=1, allow_nan=False)
    written.append(atomic_write(out / SCAN_JSON, text + "\n"))
    return written


def atomic_write(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` through a temporary file and a rename (readers never see
    a half-written file), with the permissions a plain ``open`` would give."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def _read_json(path: Path, where: str) -> object:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ConfigurationError(where, f"cannot read: {exc.strerror}") from None
    except json.JSONDecodeError as exc:
        raise ConfigurationError(where, f"not valid JSON ({exc.msg} at line "
                                        f"{exc.lineno})") from None
    except UnicodeDecodeError:
        raise ConfigurationError(where, "not a text file (not valid UTF-8)") from None


def _scan_record(d: object, mech: Mechanism, where: str) -> ScanResult:
    """One scan.json document (or a stack's slice record) as a :class:`ScanResult`."""
    if not isinstance(d, dict) or "singular_points" not in d or "singular_branches" not in d:
        raise ConfigurationError(where, "not a closedchain scan.json (no "
                                        "singular_points / singular_branches)")
    if d.get("mechanism") != mech.name or d.get("joints", mech.joint_names) != mech.joint_names:
        raise ConfigurationError(
            where, f"is a scan of {d.get('mechanism')!r}, not of {mech.name!r}")
    if "generic_ranks" not in d:
        raise ConfigurationError(where, "was written by an older closedchain (no "
                                        "generic_ranks): scan again")
    try:
        return ScanResult.from_json(d, mech)
    except ConfigurationError as exc:
        raise ConfigurationError(where, exc.reason) from None
    except (KeyError, TypeError, ValueError, AttributeError, IndexError) as exc:
        raise ConfigurationError(where, f"malformed scan.json ({type(exc).__name__}: {exc})"
                                 ) from None


def read_scan(path: str | Path, mech: Mechanism, where: str = "scan.json") -> ScanResult:
    """Read a ``scan.json`` of ``mech`` back into a :class:`ScanResult` (see
    :meth:`ScanResult.from_json`: the cover holds its summary only).

    Args:
        path: The file.
        mech: The mechanism it was scanned from.
        where: How to name the source in error messages (e.g. ``--from FILE``).

    Raises:
        ConfigurationError: The file cannot be read, is not JSON, is not a closedchain
            scan.json, or is the scan of another mechanism.
    """
    return _scan_record(_read_json(Path(path), where), mech, where)


def is_stack(path: str | Path, where: str = "scan.json") -> bool:
    """Whether a ``scan.json`` is a stack's (``scan --slices``: it has ``slices``).

    Raises:
        ConfigurationError: The file cannot be read or is not JSON.
    """
    d = _read_json(Path(path), where)
    return isinstance(d, dict) and "slices" in d


def read_stack(path: str | Path, mech: Mechanism, where: str = "scan.json") -> SliceStack:
    """Read a stack's ``scan.json`` (``scan --slices``) of ``mech`` back into a
    :class:`SliceStack` (each slice as :func:`read_scan` reads a scan).

    Args:
        path: The file.
        mech: The mechanism it was scanned from.
        where: How to name the source in error messages (e.g. ``--from FILE``).

    Raises:
        ConfigurationError: The file cannot be read, is not JSON, is not a stack's
            scan.json, is the scan of another mechanism, or is malformed: an axis that is
            not ``NAME=LO:HI:N``, a number of slices other than N, a slice that holds
            another value of NAME, or a slice record that is not a scan.
    """
    from .stack import parse_slices

    d = _read_json(Path(path), where)
    if not isinstance(d, dict) or not isinstance(d.get("slices"), list):
        raise ConfigurationError(where, "not the scan.json of a stack (no slices)")
    if d.get("mechanism") != mech.name or d.get("joints", mech.joint_names) != mech.joint_names:
        raise ConfigurationError(
            where, f"is a scan of {d.get('mechanism')!r}, not of {mech.name!r}")
    a = d.get("slices_along")
    try:
        if not isinstance(a, dict):
            raise TypeError("slices_along is not an object")
        axis = parse_slices(f"{a['name']}={float(a['lo'])!r}:{float(a['hi'])!r}:{int(a['n'])}",
                            "slices_along")
    except ConfigurationError as exc:
        raise ConfigurationError(where, f"malformed stack ({exc})") from None
    except (KeyError, TypeError, ValueError) as exc:
        raise ConfigurationError(where, f"malformed stack (slices_along: "
                                        f"{type(exc).__name__}: {exc})") from None
    recs = d["slices"]
    if len(recs) != axis.n:
        raise ConfigurationError(where, f"malformed stack: {len(recs)} slice records for "
                                        f"{axis.n} slices along {axis.name}")
    slices: list[ScanResult | str] = []
    for k, (v, rec) in enumerate(zip(axis.values(), recs, strict=True)):
        at = f"{where} slice {k} ({axis.name}={v:g})"
        if isinstance(rec, dict) and isinstance(rec.get("error"), str):
            slices.append(rec["error"])
            continue
        s = _scan_record(rec, mech, at)
        held = {h.name: h.value for h in s.hold}
        if axis.name not in held or abs(held[axis.name] - v) > 1e-9 * max(1.0, abs(v)):
            raise ConfigurationError(at, f"malformed stack: the slice holds "
                                         f"{axis.name}={held.get(axis.name)!r}, not {v!r}")
        slices.append(s)
    return SliceStack(axis, tuple(slices))
