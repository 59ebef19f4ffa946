#!/usr/bin/env python3
"""Benchmark ``connect`` on the five-bar: seconds of CPU per stage, one core.

    python scripts/bench_connect.py [--repeat N] [--resolution R]

The README's example: from the nominal assembly mode at (j1, j5) = (1.74, 1.32) to
(2.2, 1.6) in the same aspect (a path), and the two assembly modes at (1.9, 2.0)
(separated). Stages: the scan (cover, detection, refinement, singular curves), the aspect
graph, and the search with the path's densification.
"""

from __future__ import annotations

import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")  # one core

import argparse  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import closedchain as cc  # noqa: E402
from closedchain.aspects import aspect_graph, connect  # noqa: E402
from closedchain.assembly import assemble_request  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--resolution", type=int, default=32)
    args = ap.parse_args()
    mech = cc.load(ROOT / "models/five_bar/five_bar.toml")
    generic = cc.generic_ranks(mech)
    q1 = assemble_request(mech, {"j1": 1.74, "j5": 1.32}, "from").q
    q2 = assemble_request(mech, {"j1": 2.2, "j5": 1.6}, "to").q
    modes = cc.modes(mech, {"j1": 1.9, "j5": 2.0}).configurations
    print(f"five_bar, resolution {args.resolution}: CPU seconds")
    print(f"{'scan':>6} {'graph':>6} {'path':>6} {'apart':>6} {'total':>6}  aspects samples")
    for _ in range(args.repeat):
        t0 = time.process_time()
        r = cc.scan(mech, generic, resolution=args.resolution)
        t1 = time.process_time()
        g = aspect_graph(mech, r)
        t2 = time.process_time()
        c = connect(mech, r, q1, q2, graph=g)
        t3 = time.process_time()
        apart = connect(mech, r, modes[0], modes[1], graph=g)
        t4 = time.process_time()
        assert c.connected and not apart.connected
        print(f"{t1 - t0:6.2f} {t2 - t1:6.2f} {t3 - t2:6.2f} {t4 - t3:6.2f} "
              f"{t3 - t0:6.2f}  {g.count:>7} {len(c.path):>7}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
