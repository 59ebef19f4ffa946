#!/usr/bin/env python3
"""Benchmark start-up: ``closedchain info`` on a shipped model as a whole process, and its
split by stage measured inside one process (CPU seconds, one core); and the whole
``closedchain scan`` of the crank-rocker and of the five-bar (``--models``; ``all``: every
shipped model of mobility 1 or 2) with its pictures and without them: CPU seconds of the
process (the figure that holds on a busy machine) and wall seconds (what a user waits),
min / median / max of ``--runs``.

    python scripts/bench_startup.py [--runs N] [--spec SPEC] [--models all|SPEC,...]

Stages: the interpreter with numpy and Pinocchio imported (the floor no closedchain change
moves), closedchain's own imports (``closedchain.cli``: the scan, sweep, modes and picture
machinery are imported on first use), loading the spec and building the model, the generic
ranks (33 assemblies) and the report. Target (issue #13): ``closedchain info`` ≤ 0.4 s.

Every process runs with Python's bytecode caches, as an installed closedchain does
(``pip install .`` compiles them; an editable install writes them on first import): the
variable ``PYTHONDONTWRITEBYTECODE`` is removed from the children's environment and one
unmeasured ``info`` and ``scan`` write the caches first. With it set (as on the
workplace's machines) every process compiles closedchain's ~60 modules from source:
+0.08 s for ``info``, +0.15–0.2 s for a whole ``scan``.

History: until session 20 the pictures were matplotlib PNGs, and a pictures' process
forked at start-up imported matplotlib (0.4 s) on the second core while the analysis ran
(session 14: the crank-rocker's whole scan with pictures 0.89 s wall, 1.2–1.6 s CPU). The
SVG pictures (:mod:`closedchain.viz.svg`) cost a few milliseconds in the command's own
process: a scan with pictures is now its ``--no-plots`` time plus ≈ 0.02–0.1 s.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

STAGES = r"""
import time, sys
t0 = time.process_time()
import numpy, pinocchio
t1 = time.process_time()
import closedchain.cli
t2 = time.process_time()
from closedchain import generic_ranks, load, describe
from closedchain.report import info_text
m = load(sys.argv[1])
t3 = time.process_time()
g = generic_ranks(m)
t4 = time.process_time()
info_text(describe(m, g))
t5 = time.process_time()
mods = sorted(n for n in sys.modules if n.split(".")[0] in ("matplotlib", "meshcat", "dask",
              "scipy", "mujoco", "yaml", "xacrodoc"))
heavy = ",".join(sorted({n.split(".")[0] for n in mods}))
print(t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4, heavy)
"""


def spread(xs: list[float]) -> str:
    """min / median / max, to 0.01."""
    return f"{min(xs):.2f} / {statistics.median(xs):.2f} / {max(xs):.2f}"


def timed(cmd: list[str], env: dict[str, str], cwd: str | Path = "/"
          ) -> tuple[float, float, float]:
    """Run ``cmd`` to completion (its output kept from the terminal): its wall, user CPU and
    system CPU seconds, its children's included [s]."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True, cwd=cwd, env=env)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, after.ru_utime - before.ru_utime, after.ru_stime - before.ru_stime


def _scan_specs(models: str) -> list[str]:
    """The specs ``--models`` names (``all``: those of mobility 1 or 2, measured)."""
    if models != "all":
        return [str(ROOT / "models" / m.strip()) for m in models.split(",") if m.strip()]
    sys.path.insert(0, str(ROOT))
    import closedchain as cc

    return [str(p) for p in sorted((ROOT / "models").glob("*/*.toml"))
            if cc.generic_ranks(cc.load(p)).mobility <= 2]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--spec", default=str(ROOT / "models" / "five_bar" / "five_bar.toml"))
    ap.add_argument("--models", default="four_bar/crank_rocker.toml,five_bar/five_bar.toml",
                    help="the specs (under models/) whose whole scan is timed, comma-separated;"
                         " 'all': every shipped model of mobility 1 or 2")
    args = ap.parse_args()
    walls, splits = [], []
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    with tempfile.TemporaryDirectory() as tmp:  # the bytecode caches, as installed
        subprocess.run([sys.executable, "-m", "closedchain.cli", "scan", args.spec, "--quiet",
                        "--out", tmp], check=True, capture_output=True, cwd="/", env=env)
    for _ in range(args.runs):
        walls.append(timed([sys.executable, "-m", "closedchain.cli", "info", args.spec],
                           env)[0])
        out = subprocess.run([sys.executable, "-c", STAGES, args.spec], check=True,
                             capture_output=True, text=True, cwd="/", env=env).stdout.split()
        splits.append([float(x) for x in out[:5]])
        extra = out[5] if len(out) > 5 else "(none)"
    print(f"closedchain info {Path(args.spec).name}: wall {min(walls):.3f} / "
          f"{statistics.median(walls):.3f} / {max(walls):.3f} s (min / median / max, "
          f"{args.runs} runs)")
    names = ["numpy + pinocchio", "closedchain imports", "load spec + model",
             "generic ranks", "report"]
    for k, n in enumerate(names):
        col = [s[k] for s in splits]
        print(f"  {n:<22} {statistics.median(col):.3f} s CPU (median)")
    print(f"  heavy packages imported by info: {extra}")
    for spec in _scan_specs(args.models):
        for flags in ([], ["--no-plots"]):
            cpu, wall = [], []
            with tempfile.TemporaryDirectory() as tmp:
                for _ in range(args.runs):
                    w, user, system = timed([sys.executable, "-m", "closedchain.cli", "scan",
                                             spec, "--quiet", "--out", tmp, *flags], env)
                    wall.append(w)
                    cpu.append(user + system)
            what = " ".join(flags) or "(with pictures)"
            print(f"closedchain scan {Path(spec).name} {what}: {spread(cpu)} s CPU, "
                  f"{spread(wall)} s wall")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
