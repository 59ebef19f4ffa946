#!/usr/bin/env python3
"""Benchmark ``scan``: seconds and configurations evaluated per second, one core.

    python scripts/bench_scan.py [--repeat N]

For scale (issue #3): CuikSuite reports 2.5 s for a four-bar's position analysis and 325 s for
the C-space of a five-bar with all links 1.25 (Core i7, 2.9 GHz). Targets here: four-bar
< 0.5 s, five-bar < 5 s at the default resolution.
"""

from __future__ import annotations

import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")  # one core, as the targets say

import argparse  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "scripts"))

from make_models import five_bar_point  # noqa: E402

import closedchain as cc  # noqa: E402
from closedchain.scan import scan  # noqa: E402


def equal_links_five_bar(tmp: Path) -> Path:
    """The five-bar with all links (and the base) 1.25 m, CuikSuite's benchmark case."""
    (tmp / "five_bar_125.urdf").write_text(
        five_bar_point("five_bar_125", 1.25, 1.25, 1.25, 1.25, 1.25).text())
    spec = (ROOT / "models/five_bar/five_bar.toml").read_text()
    spec = spec.replace('name = "five_bar"', 'name = "five_bar_125"').replace(
        'urdf = "five_bar.urdf"', 'urdf = "five_bar_125.urdf"')
    spec = spec[: spec.index("[nominal]")]
    (tmp / "five_bar_125.toml").write_text(spec)
    return tmp / "five_bar_125.toml"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="runs per model (best is reported)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        specs = [ROOT / "models/four_bar/crank_rocker.toml",
                 ROOT / "models/four_bar/parallelogram.toml",
                 ROOT / "models/slider_crank/slider_crank.toml",
                 ROOT / "models/five_bar/five_bar.toml",
                 equal_links_five_bar(Path(tmp))]
        scan(cc.load(specs[0]))  # warm-up: imports, caches
        print(f"{'model':<24} {'seconds':>8} {'configs':>8} {'configs/s':>10} "
              f"{'points':>7} {'branches':>8}")
        for spec in specs:
            mech = cc.load(spec)
            best = None
            for _ in range(args.repeat):
                t0 = time.perf_counter()
                generic = cc.generic_ranks(mech)
                r = scan(mech, generic)
                dt = time.perf_counter() - t0
                best = dt if best is None else min(best, dt)
            n = len(r.cover.q) + sum(len(b.configurations) for b in r.singular_branches)
            print(f"{mech.name:<24} {best:>8.3f} {n:>8d} {n / best:>10.0f} "
                  f"{len(r.singular_points):>7d} {len(r.singular_branches):>8d}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
