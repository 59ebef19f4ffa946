#!/usr/bin/env python3
"""Benchmark ``classify_batch``: configurations classified per second, one core, degenerate
test excluded, with the cost split into Jacobians (Pinocchio), linear algebra (batched
numpy) and the rest (Python: building the records).

    python scripts/bench_analyze.py [--n N]

Targets (issue #6): ≥ 20,000 configurations/s for the five-bar, ≥ 2,000/s for the Stewart
platform, and Talos in double support for scale.
"""

from __future__ import annotations

import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import argparse  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

import closedchain as cc  # noqa: E402
from closedchain.scan import scan  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
MODELS = ["five_bar/five_bar.toml", "stewart_gough/stewart_gough.toml",
          "talos_double_support/talos_double_support.toml"]


def configurations(mech: cc.Mechanism, n: int) -> np.ndarray:
    """Assembled configurations: the scan's cover for the five-bar, otherwise random guesses
    assembled."""
    if mech.name == "five_bar":
        Q = scan(mech).cover.q
    else:
        rng = np.random.default_rng(0)
        Q = []
        base = cc.assemble(mech, mech.nominal()).q
        for _ in range(200):
            v = rng.normal(size=mech.nv) * 0.05 / mech.v_scale
            r = cc.assemble(mech, mech.integrate(base, v))
            if r.is_closed():
                Q.append(r.q)
        Q = np.array(Q)
    reps = int(np.ceil(n / len(Q)))
    return np.tile(Q, (reps, 1))[:n]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=5000, help="configurations per model")
    args = ap.parse_args()
    print(f"{'model':<22} {'nv':>3} {'configs/s':>10} {'µs/config':>10} {'Jacobians':>10} "
          f"{'lin. alg.':>10} {'Python':>8}")
    for rel in MODELS:
        mech = cc.load(ROOT / "models" / rel)
        g = cc.generic_ranks(mech)
        Q = configurations(mech, args.n)
        cc.classify_batch(mech, Q[:50], g, degeneracy=False)  # warm-up
        t0 = time.perf_counter()
        cc.classify_batch(mech, Q, g, degeneracy=False, closure_tol=None)
        total = time.perf_counter() - t0
        t0 = time.perf_counter()
        k = cc.kinematics_batch(mech, Q, scaled=True)
        t_jac = time.perf_counter() - t0
        t0 = time.perf_counter()
        vt = np.linalg.svd(k.H, full_matrices=True)[2]
        T = np.swapaxes(vt[:, g.constraint:, :], 1, 2)
        np.linalg.svd(T[:, mech.actuated_v, :], compute_uv=False)
        if len(mech.outputs):
            np.linalg.svd(k.J_e @ T, compute_uv=False)
        t_lin = time.perf_counter() - t0
        n = len(Q)
        print(f"{mech.name:<22} {mech.nv:>3} {n / total:>10.0f} {1e6 * total / n:>10.1f} "
              f"{100 * t_jac / total:>9.0f}% {100 * t_lin / total:>9.0f}% "
              f"{100 * max(total - t_jac - t_lin, 0) / total:>7.0f}%")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
