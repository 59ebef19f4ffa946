#!/usr/bin/env python3
"""Benchmark ``sweep``: designs per second for a five-bar sweep with 1 and 2 workers.

    python scripts/bench_sweep.py [--designs-per-axis N] [--resolution R]

The per-design cost should be the analysis (scan + metrics), not process start-up or
serialisation: each worker loads the model once and changes placements per design. The
script prints the in-worker analysis time per design next to the wall time per design.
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
    args = ap.parse_args()
    n = args.designs_per_axis
    spec = ROOT / "models/five_bar/five_bar.toml"
    ranges = [Range("L2", 0.9, 1.2, n), Range("base", 1.1, 1.4, n)]
    print(f"five-bar sweep: {n * n} designs, scan resolution {args.resolution}")
    print(f"{'workers':>7} {'wall s':>8} {'designs/s':>10} {'analysis s/design':>18} "
          f"{'wall s/design':>14}")
    rates = {}
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            res = sweep(spec, ranges, out=tmp, workers=workers, resolution=args.resolution,
                        progress=False)
            wall = time.perf_counter() - t0
        rates[workers] = len(res.records) / wall
        analysis = _analysis_seconds(spec, ranges, args.resolution)
        print(f"{workers:>7} {wall:>8.2f} {rates[workers]:>10.2f} {analysis:>18.3f} "
              f"{wall * workers / len(res.records):>14.3f}")
    print(f"speed-up with 2 workers: {rates[2] / rates[1]:.2f}x")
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
