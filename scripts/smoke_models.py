#!/usr/bin/env python3
"""Run every shipped model's default ``closedchain scan`` as a user would, and say which fail.

    python scripts/smoke_models.py [--models GLOB] [--skip GLOB] [--no-plots]

Each spec under ``models/`` is scanned by its own ``closedchain scan SPEC`` process with
the command's defaults -- resolution, workers, the stack of slices a mobility ≥ 3 robot
gets -- and pictures unless ``--no-plots``: what ``scripts/snapshot.py`` does not cover,
since it scans mobility ≥ 3 models at resolution 12 to stay quick. Prints each model's
exit status, wall time [s] and the peak resident memory of its largest process [MiB];
exits 1 if any exits non-zero or prints a traceback. Minutes, not seconds: the Delta's
default stack takes 30-75 s, Solo-12's about 2 minutes (107 s at e7b016c; 2 cores,
2026-12-25).

Why: on 2026-12-25 the Delta's default stack (``scan models/delta/delta.toml``) stopped
with a traceback in its top slice (an empty batch of the kinematics pass), which neither
the tests nor the snapshot's resolution reached.
"""

from __future__ import annotations

import argparse
import fnmatch
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def smoke(spec: Path, out: Path, plots: bool) -> tuple[int, float, float, str]:
    """One ``closedchain scan`` of ``spec`` into ``out``: (exit status, wall time [s], peak
    RSS of its largest process -- the command or a pool worker it waited for [MiB], its
    stderr)."""
    argv = [sys.executable, "-m", "closedchain.cli", "scan", str(spec), "--out", str(out),
            "--quiet", *([] if plots else ["--no-plots"])]
    with tempfile.TemporaryFile("w+") as err:
        t0 = time.perf_counter()
        proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=err, cwd=ROOT)
        # wait4: this child's own usage, its reaped descendants' folded in (not the
        # largest child of this script so far, as RUSAGE_CHILDREN would give)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t0
        proc.returncode = os.waitstatus_to_exitcode(status)
        err.seek(0)
        text = err.read()
    return proc.returncode, wall, usage.ru_maxrss / 1024, text  # Linux: KiB


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", default="*", metavar="GLOB",
                    help="spec stems to scan (default: all)")
    ap.add_argument("--skip", default="", metavar="GLOB", help="spec stems to leave out")
    ap.add_argument("--no-plots", action="store_true", help="scan without the pictures")
    args = ap.parse_args(argv)
    specs = [p for p in sorted((ROOT / "models").glob(f"*/{args.models}.toml"))
             if not (args.skip and fnmatch.fnmatch(p.stem, args.skip))]
    if not specs:
        print(f"smoke_models: no spec matches --models {args.models!r}", file=sys.stderr)
        return 2
    failed = []
    with tempfile.TemporaryDirectory() as tmp:
        for spec in specs:
            rc, wall, peak, err = smoke(spec, Path(tmp) / spec.stem, not args.no_plots)
            bad = rc != 0 or "Traceback" in err
            if bad:
                failed.append(spec.stem)
            print(f"{spec.relative_to(ROOT)!s:<50} rc {rc}  {wall:7.2f} s  "
                  f"peak {peak:6.0f} MiB{'  FAILED' if bad else ''}", flush=True)
            if bad:
                print("    " + "\n    ".join(err.strip().splitlines()[-6:]), flush=True)
    print(f"{len(specs) - len(failed)} of {len(specs)} default scans completed"
          + (f"; failed: {', '.join(failed)}" if failed else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
