#!/usr/bin/env python3
"""Benchmark ``modes``: seconds of CPU and the modes found, one core.

    python scripts/bench_modes.py

The cases of the README's ``closedchain modes`` section: assembly modes of the five-bar,
the crank-rocker and the 3-RPR (nominal leg lengths: 2 modes; 2.0, 1.9, 1.7 m: 6), and the
3-RRR's working modes at its nominal platform pose (8); and Solo-12's working modes with
its body at the nominal stance (256: each leg's hip abduction and knee two ways, the legs'
solutions multiplied by ``closedchain.subchains``; 188 before, from the released slice's
curves alone).
"""

from __future__ import annotations

import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")  # one core

import time  # noqa: E402
from pathlib import Path  # noqa: E402

import closedchain as cc  # noqa: E402
from closedchain.holds import ee_poses  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def main() -> int:
    cases = []
    for spec in ("five_bar/five_bar.toml", "four_bar/crank_rocker.toml",
                 "three_rpr/three_rpr.toml"):
        mech = cc.load(ROOT / "models" / spec)
        values = mech.q_to_values(cc.assemble_nominal(mech).q)
        cases.append((mech, {n: values[n] for n in mech.actuated}))
    rpr = cc.load(ROOT / "models/three_rpr/three_rpr.toml")
    cases.append((rpr, {"p1": 2.0, "p2": 1.9, "p3": 1.7}))
    rrr = cc.load(ROOT / "models/three_rrr/three_rrr.toml")
    p = ee_poses(rrr, cc.assemble_nominal(rrr).q)[0]
    cases.append((rrr, {"x": p[0], "y": p[1], "yaw": p[5]}))
    solo = cc.load(ROOT / "models/solo12_stance/solo12_stance.toml")
    cases.append((solo, {"x": 0.0, "y": 0.0, "z": 0.235, "roll": 0.0, "pitch": 0.0,
                         "yaw": 0.0}))
    print(f"{'model':<24} {'hold':<34} {'cpu s':>6} {'modes':>5} {'poses':>5} complete",
          flush=True)
    for mech, hold in cases:
        t0 = time.process_time()
        r = cc.modes(mech, hold)
        dt = time.process_time() - t0
        held = " ".join(f"{k}={v:.3g}" for k, v in hold.items())
        print(f"{mech.name:<24} {held:<34} {dt:>6.2f} {r.count:>5d} "
              f"{r.distinct_outputs!s:>5} {r.complete}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
