#!/usr/bin/env python3
"""Benchmark the Gough–Stewart homotopy of ``closedchain modes``: CPU seconds by stage, one
core.

    python scripts/bench_dietmaier.py [--runs N]

Dietmaier's platform at his leg lengths (40 real modes) and the shipped Gough–Stewart at its
home leg lengths (8 platform poses). Stages: ``recognise`` (the mechanism as a six-leg
platform), ``track`` (the 128 paths), ``refine`` (Newton on the endpoints, real poses),
``convert`` (each pose to a joint configuration), ``classify`` (the mechanism's classifier);
``total`` is one ``cc.modes`` call (with the generic ranks measured beforehand, as the CLI
does).
"""

from __future__ import annotations

import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")  # one core

import argparse  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

import closedchain as cc  # noqa: E402
from closedchain import stewart_fk  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
DIETMAIER = {"p1": 1.0, "p2": 0.645275, "p3": 1.086284, "p4": 1.503439, "p5": 1.281933,
             "p6": 0.771071}


def stages(mech: cc.Mechanism, hold: dict[str, float], generic: cc.GenericRanks
           ) -> tuple[dict[str, float], int, stewart_fk.FKResult]:
    """CPU seconds of each stage, run one after the other as ``modes`` does."""
    t = [time.process_time()]
    plat = stewart_fk.recognise(mech)
    assert plat is not None
    t.append(time.process_time())
    fk = stewart_fk.solve(plat.base, plat.platform, plat.lengths(hold))
    t.append(time.process_time())
    Q = [stewart_fk.configuration(mech, plat, R, tr, hold) for R, tr in fk.poses]
    t.append(time.process_time())
    cc.classify_batch(mech, np.array([q for q in Q if q is not None]), generic)
    t.append(time.process_time())
    out = {"recognise": t[1] - t[0], "track": fk.cpu["track"], "refine": fk.cpu["refine"],
           "convert": t[3] - t[2], "classify": t[4] - t[3]}
    return out, sum(q is not None for q in Q), fk


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    args = ap.parse_args()
    sg = cc.load(ROOT / "models/stewart_gough/stewart_gough.toml")
    v = sg.q_to_values(cc.assemble_nominal(sg).q)
    cases = [(cc.load(ROOT / "models/dietmaier/dietmaier.toml"), DIETMAIER),
             (sg, {n: v[n] for n in sg.actuated})]
    names = ["recognise", "track", "refine", "convert", "classify", "total"]
    print(f"{'model':<14} {'run':>3} " + " ".join(f"{n:>9}" for n in names)
          + "  paths finite inf failed real modes poses complete")
    for mech, hold in cases:
        generic = cc.generic_ranks(mech)
        for run in range(args.runs):
            cpu, _, fk = stages(mech, hold, generic)
            t0 = time.process_time()
            r = cc.modes(mech, hold, generic)
            cpu["total"] = time.process_time() - t0
            print(f"{mech.name:<14} {run:>3} " + " ".join(f"{cpu[n]:>9.3f}" for n in names)
                  + f"  {fk.paths:>5} {fk.finite:>6} {fk.at_infinity:>3} {fk.failed:>6} "
                  f"{len(fk.poses):>4} {r.count:>5} {r.distinct_outputs!s:>5} {r.complete}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
