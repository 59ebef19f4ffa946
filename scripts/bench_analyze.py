#!/usr/bin/env python3
"""Benchmark ``classify_batch``: configurations classified per second, one core, degenerate
test excluded, with the cost split into Jacobians (``kinematics_batch``), the share of it
spent inside Pinocchio, the batched linear algebra and the rest (Python: building the
records); and the columnar ``classify_arrays``.

    python scripts/bench_analyze.py [--n N] [--repeat R]

Targets (issue #13): ≥ 100,000 configurations/s for the five-bar, ≥ 10,000/s for the
Gough–Stewart platform, ≥ 5,000/s for TALOS in double support, with the share spent inside
Pinocchio printed.

Columns (each time the best of ``--repeat`` runs over the same N configurations):

* ``configs/s``, ``µs/config``: ``classify_batch(..., degeneracy=False)``.
* ``arrays/s``: ``classify_arrays`` (the same numbers, no records).
* ``Jacobians``: ``kinematics_batch``'s share of ``classify_batch``.
* ``Pinocchio``: the share of a plain loop of the Pinocchio calls the kinematics makes over
  the same configurations: ``computeJointJacobians`` and the joint placement reads, plus
  ``getFrameJacobian`` of each frame for mechanisms with mimic joints and the ``evaluate``
  of loop types that are evaluated one configuration at a time (TALOS: two welds, whose
  ``evaluate`` also does two small numpy products: an upper bound there).
* ``lin. alg.``: ``classify_arrays`` minus the kinematics (stacked SVDs of H, S_a T,
  J_e T and J_e, the manipulability's solve and eigenvalues).
* ``Python``: ``classify_batch`` minus ``classify_arrays`` (building the records).
* ``σ(SaT)svd``, ``σ(SaT)``: the singular values of S_a T (µs a configuration) by
  LAPACK's SVD against :func:`closedchain.linalg.singular_values` (a closed form for 2 × 2,
  the Gram matrix's eigenvalues for 3 × 3 to 6 × 6).
* ``SVD(H)µs``, ``QR(H)µs``: a full SVD of the configurations' nondimensional H against
  :func:`closedchain.linalg.right_singular`, which gives the classifier and the scan's
  tangent frames the same σ(H) and null spaces (µs a configuration).

Measured (2 shared cores, OPENBLAS_NUM_THREADS=1, N = 5000, --repeat 3; range over 3 runs):

    model                 configs/s      arrays/s       Jacobians  Pinocchio  lin. alg.  Python
    five_bar              41,400-41,900  62,000-62,500  26-27 %    12 %       40-41 %    32-34 %
    stewart_gough          7,330-7,380    7,950-8,000   22 %        4 %       70-71 %     7-8 %
    talos_double_support   4,330-4,380    4,680-4,720   24-25 %    19 %       68-69 %     7-8 %

Session 12 (2026-12-21): σ of 2 × 2 matrices in closed form (linalg.singular_values) and
the full SVDs of S_a T and J_e T only at singular rows. Against the previous commit in one
process, alternately (4,000 configurations, 11 pairs, a noisy hour): five-bar 0.71x the
time (0.58-0.87), Gough-Stewart 0.91x (0.68-1.21), TALOS 0.79x (0.72-0.99). Two runs of
this script right after: five-bar 54,000-58,000/s (arrays 124,000-135,000/s: the records
are now 56-57 % of classify_batch), Gough-Stewart 9,200/s, TALOS 5,300-8,900/s. Then the
regular records' fields written into their __dict__: 0.83x (0.60-1.24) for the five-bar,
0.97x and 1.00x; two runs of this script in a fast hour: five-bar 121,300-121,900/s
(arrays 226,000-233,000/s, records 46-48 %), Gough-Stewart 15,700-17,000/s, TALOS
8,300-8,400/s: issue #13's three rates, met in that hour.

Session 13 (2026-12-21): the singular values of 3 × 3 to 6 × 6 matrices from their Gram
matrices (LAPACK's syevd, about 0.45x the SVD's cost a matrix; rows with σ_min < 1e-2 σ₁
keep the SVD's values). Against session 12's last commit in one process, alternately
(4,000 configurations, 7 pairs, CPU): Gough-Stewart 0.94x (0.86-1.06), TALOS 0.92x
(0.81-1.01), the same types everywhere and σ_min within 3.4e-15 relative. The new σ(SaT)
columns (23:31 UTC): five-bar 0.68 -> 0.03 µs (2 × 2 closed form), Gough-Stewart 4.43 ->
2.39 µs (6 × 6, Gram matrix), TALOS 15.8 -> 15.7 µs (larger than 6: the SVD either way;
its gain is J_e T's). This script at
22:42 UTC (a fast hour): five-bar 119,900/s (arrays 201,700/s), Gough-Stewart 18,700/s,
TALOS 10,700/s.

Before issue #13 (the previous ``classify_batch`` measured the same way, in one process with
the new one): 33,200-33,400, 6,910-6,930 and 1,900-1,910 configurations/s, the records then
46 %, 13 % and 60 % of the time (TALOS: ``q_to_values`` row by row).

The targets are not reached and cannot be with these numbers: the kinematics and the linear
algebra alone, before any record, cost about 16, 125 and 212 µs a configuration (the
``arrays/s`` column bounds ``configs/s``: ≈ 62,000, 8,000 and 4,700/s). The stacked SVDs
are most of it, and they are the classification's numbers: the reduced or values-only SVDs
give different last bits here, so they are not used. Pinocchio itself is ≈ 3 µs a
configuration for the five-bar and ≈ 5 µs for the Stewart platform: it does not dominate.
For TALOS it is ≤ 43 µs, of which ``computeJointJacobians`` 3.5 µs and the two welds'
one-configuration ``evaluate`` (``loops/weld.py``: placements, LOCAL frame Jacobians,
log6, Jlog6 through Boost.Python, two small numpy products) 36 µs.

Session 9 (2026-12-21): the weld loops are batched in numpy (loops/weld.py) and a batch
pass reads joint placements from one live view of data.oMi. Two runs in a noisy hour gave
five-bar 31,700-33,700/s, Stewart 5,700-9,100/s and TALOS 3,850-6,000/s; TALOS against the
session's starting code, run back to back (3 x 4,000 configurations, 5 pairs): 0.86-1.44x
as fast, median 1.39x. The table above is session 8's.

Session 11 (2026-12-21): σ(H) and null(H) from a QR of H's independent rows
(``linalg.right_singular``; the last two columns: 0.66-0.99x, median ≈ 0.7, a full SVD's
time over four runs), σ₁(J_e) from its Gram matrix. This script run four times alternately
with session 10's, configs/s (median ratio, range of the pairs; a noisy hour): five-bar
38,800-71,100/s (1.10x, 0.89-2.10), Stewart 7,400-11,900/s (1.34x, 0.84-1.92), TALOS
5,800-6,800/s (1.33x, 1.05-1.88).

Profile of ``classify_batch`` (cProfile, the largest tottimes, N = 5000):

    five_bar:  numpy svd (4 calls) 44 ms, classify._records 35 ms, constraints._pass 18 ms,
               ndarray.tolist 15 ms (the garbage collector's passes over the new records
               land here: 1 ms with gc disabled), _values' dicts 8 ms
    stewart:   numpy svd 466 ms, constraints._pass 124 ms, _records 34 ms,
               kinematics_batch 30 ms, _values' dicts 17 ms, eigvalsh 17 ms
    talos:     numpy svd 768 ms, weld.evaluate (10,000 calls) 152 ms, constraints._pass
               124 ms, classify._analyze 74 ms, solve 58 ms, _records 37 ms,
               loops.base.jacobians 30 ms
"""

from __future__ import annotations

import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import argparse  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402

import closedchain as cc  # noqa: E402
from closedchain import linalg  # noqa: E402
from closedchain.classify import DEFAULT_TOL  # noqa: E402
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


def pinocchio_calls(mech: cc.Mechanism) -> Callable[[np.ndarray], None]:
    """A plain loop over configurations of the Pinocchio calls ``kinematics_batch`` makes
    for ``mech`` (see the module docstring)."""
    model, data = mech.model, mech.workspace()
    batched = [lp for lp in mech.loops if lp.kind.batched]
    single = [lp for lp in mech.loops if not lp.kind.batched]
    fids = [f for lp in batched for f in lp.frame_ids]
    if mech.ee_frame_id is not None:
        fids.append(mech.ee_frame_id)
    frames = list(dict.fromkeys(fids))
    joints = [j for j in dict.fromkeys(model.frames[f].parentJoint for f in frames) if j > 0]
    refs = [data.oMi[j] for j in joints]
    exact = bool(mech.mimics)
    jac, frame_jac, lwa = pin.computeJointJacobians, pin.getFrameJacobian, pin.LOCAL_WORLD_ALIGNED

    def run(Q: np.ndarray) -> None:
        for q in Q:
            jac(model, data, q)
            [m.homogeneous for m in refs]
            if exact:
                for f in frames:
                    frame_jac(model, data, f, lwa)
            for lp in single:
                lp.kind.evaluate(model, data, *lp.frame_ids)

    return run


def best(repeat: int, f: Callable[..., object], *args: object, **kwargs: object) -> float:
    """The shortest of ``repeat`` wall-clock times of ``f(*args, **kwargs)`` [s]."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f(*args, **kwargs)
        times.append(time.perf_counter() - t0)
    return min(times)


def row(mech: cc.Mechanism, n: int, repeat: int) -> str:
    """One model's line of the table."""
    g = cc.generic_ranks(mech)
    Q = configurations(mech, n)
    n = len(Q)
    cc.classify_batch(mech, Q[:50], g, degeneracy=False)  # warm-up
    total = best(repeat, cc.classify_batch, mech, Q, g, degeneracy=False, closure_tol=None)
    t_arr = best(repeat, cc.classify_arrays, mech, Q, g, closure_tol=None)
    t_jac = best(repeat, cc.kinematics_batch, mech, Q, scaled=True)
    t_pin = best(repeat, pinocchio_calls(mech), Q)
    H = cc.kinematics_batch(mech, Q, scaled=True).H  # σ(H) and null(H): the SVD it replaces
    t_svd = best(repeat, np.linalg.svd, H, full_matrices=True)
    t_qr = best(repeat, linalg.right_singular, H, g.constraint, DEFAULT_TOL)
    # σ of S_a T: LAPACK's SVD against linalg.singular_values (closed form or Gram matrix)
    A = linalg.null_space(np.linalg.svd(H, full_matrices=True)[2], g.constraint)[
        :, mech.actuated_v, :]
    t_sv_lapack = best(repeat, np.linalg.svd, A, compute_uv=False)
    t_sv_ours = best(repeat, linalg.singular_values, A)

    def share(t: float, width: int = 10) -> str:
        return f"{100 * max(t, 0.0) / total:>{width - 1}.0f}%"

    return (f"{mech.name:<22} {mech.nv:>3} {n / total:>10.0f} {1e6 * total / n:>10.1f} "
            f"{n / t_arr:>9.0f} {share(t_jac)} {share(t_pin)} {share(t_arr - t_jac)} "
            f"{share(total - t_arr, 8)} {1e6 * t_svd / n:>8.1f} {1e6 * t_qr / n:>8.1f} "
            f"{1e6 * t_sv_lapack / n:>9.2f} {1e6 * t_sv_ours / n:>8.2f}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=5000, help="configurations per model")
    ap.add_argument("--repeat", type=int, default=3,
                    help="runs of each measurement; the best is kept (a noisy machine)")
    args = ap.parse_args()
    print(f"{'model':<22} {'nv':>3} {'configs/s':>10} {'µs/config':>10} {'arrays/s':>9} "
          f"{'Jacobians':>10} {'Pinocchio':>10} {'lin. alg.':>10} {'Python':>8} "
          f"{'SVD(H)µs':>8} {'QR(H)µs':>8} {'σ(SaT)svd':>9} {'σ(SaT)':>8}")
    for rel in MODELS:
        print(row(cc.load(ROOT / "models" / rel), args.n, args.repeat), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
