#!/usr/bin/env python3
"""Benchmark ``sweep``: designs per second for a five-bar sweep with 1 and 2 workers.

    python scripts/bench_sweep.py [--designs-per-axis N] [--resolution R] [--pairs P]
    python scripts/bench_sweep.py --four-bar-1000 [--workers N]

The per-design cost should be the analysis (scan + metrics), not process start-up or
serialisation: each worker loads the model once per design of a batch and changes
placements per design, and advances a batch's designs in lock-step (closedchain.lockstep).
The script prints the analysis time of a design alone (in this process) next to the wall
time per design of the sweep.

``--four-bar-1000`` (issue #13, points 5 and 6): the crank-rocker swept over a 40 × 25
grid of crank and ground lengths at the default resolution, with 2 workers; it prints the
wall time, designs/s and the peak resident memory of this process and of its largest
worker (target: under a minute, 500 MB).

Session 12 (2026-12-21): a batch's designs share one kinematics pass in their merged calls
(constraints.kinematics_rows; before, each design's few rows paid ~60 numpy calls of fixed
cost per evaluation), the free_fraction region's cells are rounded in numpy, and the
tangent frames embed the tracer's tangents in one call. ``--four-bar-1000`` against the
session's starting code, run back to back in a fast hour: 60.5 s against 69.9 s and 45.2 s
against 56.1 s (45.2-60.5 s in four runs of the new code; the starting code took 110-128 s
in the morning's slow hour); in one process, 4 x 64 crank-rocker designs in batches of 16:
0.81-0.88x (medians of 4 pairs, three calls), records identical. Split of 64 designs
(thread CPU of the designs' own work, wall of the merged calls; 7.8 s): merged tracing
2.3 s, merged Levenberg-Marquardt 1.5 s (the free_fraction region's assemblies and the
seeds'), the region's own bookkeeping 1.5 s, the cover's own work 0.9 s, aspects 0.5 s.

Session 13 (2026-12-21): the 2-worker speed-up is the median of alternating 1- and
2-worker sweeps (``--pairs``): 1.64x (1.63-1.66x, 3 pairs, 22:43 UTC) for the default 16
five-bar designs, whose 2-worker batches hold 2 designs against the 1-worker run's 4
(``sweep.batches``: at least four a worker); with ``--designs-per-axis 12`` (144 designs,
full batches of 16 on both sides) 1.72x. Two independent processes on this VM each get
about 0.9 of a core (``bench_scan.py --only concurrency``: two 11-slice stacks at once
take 1.09-1.16x their wall time alone, the same CPU time), which caps any 2-worker run
near 1.8x. ``--four-bar-1000``: 37.0 s.

Session 21 (2026-12-24, a faster VM): ``sweep.batches`` now gives one and two workers
batches of one size (at least four batches and two a worker; before, four a worker, so
two workers ran batches of 2 designs against one worker's 4): 1.90x (1.80-1.96x, 4 pairs)
and 1.81x (1.56-1.82x, 3 pairs) against 1.66x (1.60-1.75x) with the old rule in the same
hour. ``--four-bar-1000``: 19.4 s, peak 92 MiB, largest worker 173 MiB.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from closedchain.sweep import Range, sweep  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--designs-per-axis", type=int, default=4)
    ap.add_argument("--resolution", type=int, default=32)
    ap.add_argument("--four-bar-1000", action="store_true",
                    help="1,000 crank-rocker designs instead (time and memory)")
    ap.add_argument("--workers", type=int, default=2, help="workers for --four-bar-1000")
    ap.add_argument("--pairs", type=int, default=3,
                    help="alternating 1- and 2-worker sweeps (the speed-up is their median)")
    args = ap.parse_args()
    if args.four_bar_1000:
        return four_bar_1000(args.workers)
    n = args.designs_per_axis
    spec = ROOT / "models/five_bar/five_bar.toml"
    ranges = [Range("L2", 0.9, 1.2, n), Range("base", 1.1, 1.4, n)]
    print(f"five-bar sweep: {n * n} designs, scan resolution {args.resolution}")
    print(f"{'workers':>7} {'wall s':>8} {'designs/s':>10} {'analysis s/design':>18} "
          f"{'wall s/design':>14}")
    analysis = _analysis_seconds(spec, ranges, args.resolution)
    ratios = []
    for _ in range(args.pairs):  # alternately: the machine's speed drifts over minutes
        rates = {}
        for workers in (1, 2):
            with tempfile.TemporaryDirectory() as tmp:
                t0 = time.perf_counter()
                res = sweep(spec, ranges, out=tmp, workers=workers,
                            resolution=args.resolution, progress=False)
                wall = time.perf_counter() - t0
            rates[workers] = len(res.records) / wall
            print(f"{workers:>7} {wall:>8.2f} {rates[workers]:>10.2f} {analysis:>18.3f} "
                  f"{wall * workers / len(res.records):>14.3f}", flush=True)
        ratios.append(rates[2] / rates[1])
    ratios.sort()
    print(f"speed-up with 2 workers: {ratios[len(ratios) // 2]:.2f}x (median of "
          f"{len(ratios)} alternating pairs; {ratios[0]:.2f}-{ratios[-1]:.2f}x)")
    return 0


def four_bar_1000(workers: int) -> int:
    """1,000 crank-rocker designs: wall time and peak memory."""
    import resource

    spec = ROOT / "models/four_bar/crank_rocker.toml"
    ranges = [Range("crank", 0.2, 1.2, 40), Range("ground", 0.4, 1.2, 25)]
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        res = sweep(spec, ranges, out=tmp, workers=workers, progress=False)
        wall = time.perf_counter() - t0
    ok = sum(1 for r in res.records if r.get("status", "ok") == "ok")
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # Linux: KiB
    kids = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    print(f"four-bar sweep: {len(res.records)} designs ({ok} ok), {workers} workers: "
          f"{wall:.1f} s, {len(res.records) / wall:.1f} designs/s")
    print(f"peak resident memory: this process {own:.0f} MiB, largest worker {kids:.0f} MiB")
    return 0


def _analysis_seconds(spec: Path, ranges, resolution: int) -> float:
    """Mean time of the analysis itself (in this process, model loaded once)."""
    from closedchain.sweep import evaluate_design, grid

    designs = grid(ranges)
    evaluate_design(str(spec), designs[0], {"seed": 0, "resolution": resolution})  # warm
    t = [evaluate_design(str(spec), d, {"seed": 0, "resolution": resolution})["seconds"]
         for d in designs[:4]]
    return statistics.mean(t)


if __name__ == "__main__":
    raise SystemExit(main())
