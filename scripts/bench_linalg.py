#!/usr/bin/env python3
"""Benchmark the corrector's pseudo-inverse: ``np.linalg.pinv`` (an SVD a matrix) against
:func:`closedchain.linalg.full_rank_pinv` (LU or QR), µs a matrix, one core.

    python scripts/bench_linalg.py [--n N] [--repeat R]

Shapes: the Delta's extended systems, bordered (36 × 36) and plain (35 × 36), and the
3-RPR's bordered (18 × 14) and plain (17 × 14, rank-deficient: the SVD fallback, the
QR's cost on top), random Gaussian stacks of N (the first three of full rank).
2026-12-23, three runs: 36 × 36 203–222 against 35–39 µs (0.17–0.18×), 35 × 36 190–203
against 83–91 µs (0.44–0.45×), 18 × 14 33–39 against 13–16 µs (0.38–0.42×), 17 × 14
32–38 against 45–55 µs (1.42–1.47×).
"""

from __future__ import annotations

import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")  # one core, as the targets say

import argparse  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402

import numpy as np  # noqa: E402

from closedchain.linalg import full_rank_pinv  # noqa: E402


def per_matrix(f: Callable[[np.ndarray], np.ndarray], A: np.ndarray, repeat: int) -> float:
    """The best of ``repeat`` calls of ``f`` on the stack ``A``, µs a matrix."""
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        f(A)
        best = min(best, time.perf_counter() - t)
    return 1e6 * best / len(A)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=500, help="matrices a stack (default 500)")
    ap.add_argument("--repeat", type=int, default=5, help="runs, the best kept (default 5)")
    a = ap.parse_args()
    rng = np.random.default_rng(0)
    print(f"{'shape':>8} {'pinv µs':>9} {'full_rank_pinv µs':>18} {'ratio':>6}")
    for m, n, rank in ((36, 36, 36), (35, 36, 35), (18, 14, 14), (17, 14, 13)):
        A = rng.normal(size=(a.n, m, rank)) @ rng.normal(size=(a.n, rank, n))
        ts, tq = per_matrix(np.linalg.pinv, A, a.repeat), per_matrix(full_rank_pinv, A,
                                                                     a.repeat)
        print(f"{m:>3} × {n:<3} {ts:9.1f} {tq:18.1f} {tq / ts:6.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
