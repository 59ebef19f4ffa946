#!/usr/bin/env python3
"""Benchmark the pictures of ``closedchain scan``: CPU seconds to write the five-bar's four
PNGs (:func:`closedchain.viz.plots.plot_all`: the CLI's pictures, drawn in turn), one core.

    python scripts/bench_plots.py [--runs N] [--spec SPEC] [--profile]

The model is scanned once; then the pictures are written into a temporary folder: the first
call in the process (what ``closedchain scan`` pays: fonts and first-figure caches load), the
best of ``--runs`` later calls, each picture alone (best of ``--runs``), the wall time of
the two picture groups drawn side by side by the pictures' processes, as ``closedchain
scan`` draws them (:mod:`closedchain.viz.painter`; best of ``--runs``), and the split of one
call by stage (shares of a cProfile'd call). The matplotlib import is timed apart, in fresh
interpreters (best of ``--runs``): commands that draw nothing must not pay it, which is
checked too. ``--profile`` prints the profile's top lines. Target (issue #13): ≤ 0.3 s for
the five-bar's pictures, matplotlib imported only by commands that draw.

Profile before (2026-12-15, 2 shared cores, cProfile, cumulative; 1.10–1.18 s per call
unprofiled, 1.26 s the first call, + 0.52 s ``import matplotlib.pyplot``)::

    2.006  plot_all
    1.512  savefig (4 calls)            -- of which Agg draw 1.27, PNG encode 0.24
    1.110  Axes.draw (5)                -- ticks (axis.draw) 0.53, 138 Tick objects built 0.26
    0.662  plot_manipulability          -- 5852 coloured markers + a colorbar
    0.635  plot_cspace                  -- 3-D: 72 Line3D segments (0.18, each one
                                           re-autoscaling the 3-D axes), 5852-point scatter
    0.437  plot_workspace
    0.272  plot_actuator_space
    0.213  _draw (singular sets: one ``plot`` per segment between angle wraps)
    0.105  ee_poses (11 calls: the cover's outputs computed twice)

Profile after (same machine and hour; 0.64–0.65 s per call, 0.66–0.67 s the first;
``closedchain scan`` of the five-bar 9.4–9.5 s CPU against 10.0–10.2 s before and 8.1 s
with ``--no-plots``)::

    1.499  plot_all
    1.146  savefig (4 calls)            -- of which Agg draw 0.98, PNG encode 0.16
    0.330  Text.draw (185)              -- matplotlib 3.11 draws text glyph by glyph in
                                           Python (~150 µs a glyph): titles, tick labels,
                                           legends
    0.253  ticks (axis._update_ticks)   -- 60 Tick objects built (3-D axes, the sheet, the
                                           colour bar)
    0.181  legends (3)
    0.118  3-D grid lines
    0.075  ee_poses (the cover's outputs, once)

The target is not met: a bare 2-D picture (one line, a title, two axis labels, a one-entry
legend) costs 85–95 ms here, so four of them already take 0.35 s; text is the largest part.
"""

from __future__ import annotations

import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")  # one core, as the targets say

import argparse  # noqa: E402
import cProfile  # noqa: E402
import math  # noqa: E402
import pstats  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent

IMPORT = r"""
import time, sys
import numpy, pinocchio
import closedchain.cli, closedchain.scan
lazy = not any(n.split(".")[0] == "matplotlib" for n in sys.modules)
t0 = time.process_time()
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot
print(time.process_time() - t0, lazy)
"""

#: Stages of a call, by the function that does each (file suffix, function name, label).
STAGES = [("closedchain/holds.py", "ee_poses", "output coordinates (ee_poses)"),
          ("matplotlib/figure.py", "add_subplot", "figure and axes set-up"),
          ("matplotlib/figure.py", "subplots", "figure and axes set-up"),
          ("matplotlib/figure.py", "colorbar", "figure and axes set-up"),
          ("matplotlib/backends/backend_agg.py", "draw", "Agg rendering"),
          ("PIL/Image.py", "save", "PNG encoding")]


def best_of(runs: int, run: Callable[[], Any]) -> float:
    """Fastest CPU time (time.process_time) of ``runs`` calls."""
    best = math.inf
    for _ in range(runs):
        t0 = time.process_time()
        run()
        best = min(best, time.process_time() - t0)
    return best


def stage_split(run: Callable[[], Any], top: int) -> str:
    """One profiled call of ``run``: each stage's share of the profiled total (``top`` > 0:
    also print the profile's top lines, cumulative)."""
    pr = cProfile.Profile()
    pr.enable()
    run()
    pr.disable()
    stats = pstats.Stats(pr)
    st = stats.stats  # type: ignore[attr-defined]
    total = max(v[3] for v in st.values())
    shares: dict[str, float] = {}
    for file, name, label in STAGES:
        cum = sum(v[3] for (f, _, fn), v in st.items() if f.endswith(file) and fn == name)
        shares[label] = shares.get(label, 0.0) + cum
    shares["the rest (artists, legends, labels)"] = total - sum(shares.values())
    if top:
        stats.sort_stats("cumulative").print_stats(top)
    return ", ".join(f"{k} {100 * v / total:.0f} %" for k, v in shares.items())


def side_by_side(runs: int, mech: Any, result: Any, out: Path, axes: list[str]
                 ) -> float | None:
    """Best wall time of ``runs`` jobs of :class:`closedchain.viz.painter.Painter` drawing
    the scan's picture groups side by side (``None`` where it cannot fork)."""
    from closedchain.viz import painter, plots

    best = math.inf
    for _ in range(runs):
        with painter.Painter(lambda job: plots.plot_parts(mech, job, out, axes),
                             warm=lambda: None) as paint:
            if not paint.forked:  # (not Linux, one processor, ...): nothing side by side
                return None
            time.sleep(0.5)  # the child prepared, as after a scan's analysis
            t0 = time.perf_counter()
            paint(result)
            best = min(best, time.perf_counter() - t0)
    return best


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--spec", default=str(ROOT / "models" / "five_bar" / "five_bar.toml"))
    ap.add_argument("--profile", action="store_true", help="print the profile's top lines")
    args = ap.parse_args()

    imports, lazy = [], True
    for _ in range(args.runs):
        out = subprocess.run([sys.executable, "-c", IMPORT], check=True, capture_output=True,
                             text=True, cwd="/").stdout.split()
        imports.append(float(out[0]))
        lazy = lazy and out[1] == "True"
    print(f"import matplotlib (Agg, pyplot): {min(imports):.3f} / {max(imports):.3f} s CPU "
          f"(best / worst of {args.runs} fresh interpreters); "
          f"closedchain.cli and closedchain.scan import it: {'no' if lazy else 'YES'}")

    import closedchain as cc
    from closedchain.scan import scan

    mech = cc.load(args.spec)
    t0 = time.process_time()
    r = scan(mech)
    print(f"scan {Path(args.spec).name}: {time.process_time() - t0:.2f} s CPU, "
          f"{len(r.cover.q)} cover samples on {r.cover.branches} curves, "
          f"{len(r.singular_branches)} singular branches, {len(r.singular_points)} points")

    t0 = time.process_time()
    import matplotlib.pyplot  # noqa: F401

    from closedchain.viz import plots
    print(f"import matplotlib + closedchain.viz.plots here: {time.process_time() - t0:.3f} s")
    axes = plots.default_axes(mech, r.mobility)
    with tempfile.TemporaryDirectory() as tmp:
        out_dir = Path(tmp)
        t0 = time.process_time()
        files = plots.plot_all(mech, r, out_dir, axes)
        first = time.process_time() - t0
        best = best_of(args.runs, lambda: plots.plot_all(mech, r, out_dir, axes))
        print(f"plot_all ({len(files)} PNGs, "
              f"{sum(f.stat().st_size for f in files) / 1e3:.0f} kB): first call "
              f"{first:.3f} s CPU, then {best:.3f} s (best of {args.runs})")
        pictures: list[tuple[str, Callable[[], Any]]] = [
            ("cspace", lambda: plots.plot_cspace(mech, r, axes, out_dir / "cspace.png")),
            ("actuator_space",
             lambda: plots.plot_actuator_space(mech, r, out_dir / "actuator_space.png")),
            ("workspace", lambda: plots.plot_workspace(mech, r, out_dir / "workspace.png")),
            ("manipulability",
             lambda: plots.plot_manipulability(mech, r, out_dir / "manipulability.png"))]
        for name, run in pictures:
            print(f"  {name + '.png':<20} {best_of(args.runs, run):.3f} s CPU (best)")
        side = side_by_side(args.runs, mech, r, out_dir, axes)
        if side is not None:
            print(f"  what scan waits for: the two groups {plots.PICTURE_GROUPS} drawn side by "
                  f"side by the pictures' processes (closedchain.viz.painter, each forked "
                  f"from a process with matplotlib imported): {side:.3f} s wall (best of "
                  f"{args.runs})")
        split = stage_split(lambda: plots.plot_all(mech, r, out_dir, axes),
                            40 if args.profile else 0)
        print(f"  split (one profiled call): {split}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
