"""Snapshot what closedchain outputs for every shipped model, to compare two versions.

Runs ``info --json``, ``analyze --json`` at the assembled nominal pose, ``scan --json``
(``scan.json`` and ``cover.csv``; sampled models at a low resolution) and the scan's text
summary for every spec under ``models/``, plus a small four-bar sweep, and writes one file
per output into a folder. Refactors that must leave behaviour unchanged are checked with::

    python scripts/snapshot.py /tmp/before        # on the old tree
    python scripts/snapshot.py /tmp/after         # on the new tree
    python scripts/snapshot.py --compare /tmp/before /tmp/after

``--compare`` reports every file that differs; numbers are compared to a relative 1e-9
(the linear algebra may be regrouped), everything else exactly. Keys added by the newer
version are listed with ``--allow-new KEY``.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
#: Mobility ≥ 3 models are scanned as stacks of slices (sampled where they cannot be
#: sliced); a low resolution keeps the snapshot quick, but not too low: at 8 a slice's
#: tracer steps (π/4) jump between branches, and the Gough-Stewart's old default stack took
#: 40 minutes (2026-12-24; at 12 its stack takes 14 s).
SAMPLED_RESOLUTION = "12"


def _run(argv: list[str]) -> tuple[int, str]:
    from closedchain.cli import main

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main(argv)
    return rc, buf.getvalue().replace(str(ROOT), "<ROOT>")  # trees in other folders compare


def snapshot(out: Path, pattern: str = "*") -> None:
    """Write every output of every shipped model whose spec's stem matches ``pattern`` (a
    glob) into ``out``."""
    import closedchain as cc

    out.mkdir(parents=True, exist_ok=True)
    for spec in sorted((ROOT / "models").glob(f"*/{pattern}.toml")):
        tag = spec.stem
        print(f"snapshot: {tag}", file=sys.stderr, flush=True)
        rc, text = _run(["info", str(spec), "--json"])
        (out / f"{tag}.info.json").write_text(text)
        mech = cc.load(spec)
        q = cc.assemble(mech, mech.nominal(), hold=mech.actuated).q
        values = json.dumps(mech.q_to_values(q))
        rc, text = _run(["analyze", str(spec), "--q", values, "--json"])
        (out / f"{tag}.analyze.json").write_text(f"rc={rc}\n{text}")
        m = cc.generic_ranks(mech).mobility
        with tempfile.TemporaryDirectory() as d:
            argv = ["scan", str(spec), "--out", d, "--quiet"]
            if m >= 3:
                argv += ["--resolution", SAMPLED_RESOLUTION]
            rc, text = _run(argv)
            summary = "\n".join(line for line in text.splitlines()
                                if not line.startswith("wrote "))
            (out / f"{tag}.scan.txt").write_text(f"rc={rc}\n{summary}\n")
            (out / f"{tag}.scan.json").write_text((Path(d) / "scan.json").read_text())
            if (Path(d) / "cover.csv").exists():  # a stack of slices writes none
                (out / f"{tag}.cover.csv").write_text((Path(d) / "cover.csv").read_text())
    with tempfile.TemporaryDirectory() as d:
        spec = ROOT / "models" / "four_bar" / "crank_rocker.toml"
        rc, text = _run(["sweep", str(spec), "--param", "crank=0.2:1.2:3", "--param",
                         "ground=0.4:1.2:2", "--out", d, "--workers", "1", "--quiet",
                         "--resolution", "64"])
        rc, text = _run(["sweep-results", d, "--json"])
        (out / "sweep.four_bar.json").write_text(text)


def _close(a: object, b: object, path: str, diffs: list[str], new: frozenset[str]) -> None:
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a and k in new:
                continue
            if k not in a or k not in b:
                diffs.append(f"{path}.{k}: only in {'after' if k in b else 'before'}")
            else:
                _close(a[k], b[k], f"{path}.{k}", diffs, new)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            diffs.append(f"{path}: length {len(a)} -> {len(b)}")
        else:
            for i, (x, y) in enumerate(zip(a, b, strict=True)):
                _close(x, y, f"{path}[{i}]", diffs, new)
    elif isinstance(a, float) and isinstance(b, float):
        if not (math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12)
                or (math.isnan(a) and math.isnan(b))):
            diffs.append(f"{path}: {a!r} -> {b!r}")
    elif a != b:
        diffs.append(f"{path}: {a!r} -> {b!r}")


def _parse(text: str) -> object:
    """JSON where it is JSON (after an ``rc=`` line), CSV cells as floats, else lines."""
    lines = text.splitlines()
    head = []
    if lines and lines[0].startswith("rc="):
        head, lines = lines[:1], lines[1:]
    body = "\n".join(lines)
    try:
        return [head, json.loads(body)]
    except json.JSONDecodeError:
        pass
    rows = []
    for line in lines:
        cells: list[object] = []
        for c in line.replace(",", " ").split():
            try:
                cells.append(float(c))
            except ValueError:
                cells.append(c)
        rows.append(cells)
    return [head, rows]


def compare(a: Path, b: Path, new: frozenset[str] = frozenset()) -> int:
    """Print the differences between two snapshots; 0 when they agree."""
    bad = 0
    names = sorted({p.name for p in a.iterdir()} | {p.name for p in b.iterdir()})
    for n in names:
        if not (a / n).exists() or not (b / n).exists():
            print(f"{n}: only in {'after' if (b / n).exists() else 'before'}")
            bad += 1
            continue
        diffs: list[str] = []
        _close(_parse((a / n).read_text()), _parse((b / n).read_text()), n, diffs, new)
        if diffs:
            bad += 1
            print(f"{n}: {len(diffs)} differences, e.g.")
            for d in diffs[:5]:
                print(f"    {d}")
    print(f"{len(names) - bad} of {len(names)} outputs agree")
    return 1 if bad else 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder", type=Path, nargs="+")
    ap.add_argument("--compare", action="store_true", help="compare two snapshot folders")
    ap.add_argument("--models", default="*", metavar="GLOB",
                    help="only the specs whose stem matches (e.g. 'five_bar*'; default all)")
    ap.add_argument("--allow-new", action="append", default=[], metavar="KEY",
                    help="a JSON key the newer version adds (repeatable)")
    a = ap.parse_args()
    if a.compare:
        if len(a.folder) != 2:
            ap.error("--compare takes two folders")
        return compare(a.folder[0], a.folder[1], frozenset(a.allow_new))
    snapshot(a.folder[0], a.models)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
