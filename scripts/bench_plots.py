#!/usr/bin/env python3
"""Benchmark the pictures of ``closedchain scan``: CPU seconds to write the five-bar's four
SVGs (:func:`closedchain.viz.plots.plot_all`), one core.

    python scripts/bench_plots.py [--runs N] [--spec SPEC] [--profile]

The model is scanned once; then the pictures are written into a temporary folder: the first
call in the process (what ``closedchain scan`` pays: the picture modules' import), the best
of ``--runs`` later calls, each picture alone (best of ``--runs``), a 21-slice 3-RPR stack's
two pictures, and the split of one call by stage (shares of a cProfile'd call).
``--profile`` prints the profile's top lines. Target (issue #13): ≤ 0.3 s for the
five-bar's pictures. Also checked: no plotting library is imported by any command.

History. Until session 20 the pictures were PNGs drawn by matplotlib (Agg): 0.64–0.65 s a
call after two sessions of trimming (1.10–1.18 s before), + 0.4–0.5 s ``import
matplotlib.pyplot``, and a pictures' process forked at start-up to hide the import behind
the analysis (``closedchain/viz/painter.py``). Its profile (2026-12-15, cumulative)::

    1.499  plot_all
    1.146  savefig (4 calls)            -- of which Agg draw 0.98, PNG encode 0.16
    0.330  Text.draw (185)              -- matplotlib 3.11 draws text glyph by glyph in
                                           Python (~150 µs a glyph)
    0.253  ticks (axis._update_ticks)   -- 60 Tick objects built
    0.181  legends (3)

A bare 2-D picture (one line, a title, two axis labels, a one-entry legend) cost 85–95 ms,
so four already took 0.35 s: the target was out of matplotlib's reach. Session 20 writes
the pictures as SVG text (:mod:`closedchain.viz.svg`): the viewer draws the glyphs.

Session 20 (2026-12-24, SVG, this script, 5 runs, two calls): ``plot_all`` of the five-bar
0.07–0.12 s CPU (first call 0.07–0.15 s), 576 kB in four files; the split is string
formatting of the marks' vertices (the cover's 6,000 samples, the manipulability's
coloured dots) and ``ee_poses`` of the cover.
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
import sys
import closedchain.cli, closedchain.scan, closedchain.viz.plots, closedchain.viz.sweep_plots
print(any(n.split(".")[0] == "matplotlib" for n in sys.modules))
"""

#: Stages of a call, by the function that does each (file suffix, function name, label).
STAGES = [("closedchain/holds.py", "ee_poses", "output coordinates (ee_poses)"),
          ("closedchain/viz/svg.py", "_draw_mark", "marks to SVG text"),
          ("closedchain/viz/svg.py", "_ticks", "ticks"),
          ("closedchain/viz/svg.py", "_legend_svg", "legends"),
          ("closedchain/scan/io.py", "atomic_write", "writing the files")]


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
    shares["the rest (layout, text)"] = total - sum(shares.values())
    if top:
        stats.sort_stats("cumulative").print_stats(top)
    return ", ".join(f"{k} {100 * v / total:.0f} %" for k, v in shares.items())


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--spec", default=str(ROOT / "models" / "five_bar" / "five_bar.toml"))
    ap.add_argument("--profile", action="store_true", help="print the profile's top lines")
    args = ap.parse_args()

    heavy = subprocess.run([sys.executable, "-c", IMPORT], check=True, capture_output=True,
                           text=True, cwd="/").stdout.split()
    print(f"matplotlib imported by closedchain's command and picture modules: "
          f"{'YES' if heavy == ['True'] else 'no'}")

    import closedchain as cc
    from closedchain.scan import scan

    mech = cc.load(args.spec)
    t0 = time.process_time()
    r = scan(mech)
    print(f"scan {Path(args.spec).name}: {time.process_time() - t0:.2f} s CPU, "
          f"{len(r.cover.q)} cover samples on {r.cover.branches} curves, "
          f"{len(r.singular_branches)} singular branches, {len(r.singular_points)} points")

    t0 = time.process_time()
    from closedchain.viz import plots
    print(f"import closedchain.viz.plots here: {time.process_time() - t0:.3f} s")
    axes = plots.default_axes(mech, r.mobility)
    with tempfile.TemporaryDirectory() as tmp:
        out_dir = Path(tmp)
        t0 = time.process_time()
        files = plots.plot_all(mech, r, out_dir, axes)
        first = time.process_time() - t0
        best = best_of(args.runs, lambda: plots.plot_all(mech, r, out_dir, axes))
        print(f"plot_all ({len(files)} SVGs, "
              f"{sum(f.stat().st_size for f in files) / 1e3:.0f} kB): first call "
              f"{first:.3f} s CPU, then {best:.3f} s (best of {args.runs})")
        pictures: list[tuple[str, Callable[[], Any]]] = [
            ("cspace", lambda: plots.plot_cspace(mech, r, axes, out_dir / "cspace.svg")),
            ("actuator_space",
             lambda: plots.plot_actuator_space(mech, r, out_dir / "actuator_space.svg")),
            ("workspace", lambda: plots.plot_workspace(mech, r, out_dir / "workspace.svg")),
            ("manipulability",
             lambda: plots.plot_manipulability(mech, r, out_dir / "manipulability.svg"))]
        for name, run in pictures:
            print(f"  {name + '.svg':<20} {best_of(args.runs, run):.3f} s CPU (best)")
        split = stage_split(lambda: plots.plot_all(mech, r, out_dir, axes),
                            40 if args.profile else 0)
        print(f"  split (one profiled call): {split}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
