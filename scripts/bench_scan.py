#!/usr/bin/env python3
"""Benchmark ``scan``: seconds and configurations evaluated per second, one core.

    python scripts/bench_scan.py [--repeat N] [--pairs P] [--only mobility-2|slices|stack]
    python scripts/bench_scan.py --only concurrency
    python scripts/bench_scan.py --only instructions

``--only concurrency``: what two busy processes get of this machine (two 11-slice stacks at
once; a pure-Python loop; the 21-slice stack's worker shares in its pool against alone) and
the whole 2-worker stack command with numpy's default BLAS threads against one.

For scale (issue #3): CuikSuite reports 2.5 s for a four-bar's position analysis and 325 s for
the C-space of a five-bar with all links 1.25 (Core i7, 2.9 GHz). Targets here: four-bar
< 0.5 s, five-bar < 5 s at the default resolution.

Slices (issue #10): the shipped 3-RPR at constant orientation (``--hold yaw=0.5``, target
< 1 s) and a 21-slice yaw stack on one worker (target < 10 s; CuikSuite: 157 s for the 3-RPR
workspace with its singularities on this machine class), each with the split of its time by
stage (from one profiled run: shares of the profiled total).

Profile (2026-12-15, session 8, cProfile, tottime, five-bar analysis 1.47 s profiled,
1.14–1.18 s not)::

    ncalls  tottime  function
       816    0.219  constraints._pass   (Pinocchio: computeJointJacobians + placements)
       278    0.161  numpy.linalg.svd    (stacked: tangents, frames, σ_min, pinv)
      1414    0.041  Mechanism.difference_batch
       615    0.040  Mechanism.coordinate_distances
        85    0.035  continuation._newton_batch

Session 9 (2026-12-21): the stack's slices advance in lock-step (closedchain.lockstep:
their tracer and assembly calls merged, 16 merged calls of 1-21 slices; the bench prints
their time by kernel), and a batch pass reads the joint placements from one live view of
Pinocchio's data.oMi. Stack 13.0-18.1 s (0.74x the session's starting code run back to
back, 3 pairs), slice 0.77-0.87 s (0.93x, 6 pairs), in an hour whose machine speed drifted
by up to 2x. The stack's remaining ~0.4 s a slice outside the merged calls is per-row work
(frames, detection, refinement, aspects), which merging does not shrink.

Session 10 (2026-12-21): position-only loop frames skip rotations and angular Jacobian rows,
only the detections the refinement keeps are refined, the tracer's met heads are trimmed in
batches, the aspects' slice edges measured in one call; results bit-identical.
``--only stack`` against the session's starting code, whole processes back to back
(alternated, 5 pairs, CPU): 0.89x (0.87-1.05), 17.2 s against 18.7 s median in a slow hour.

Session 11 (2026-12-21): the slices' refinement Newton merged too (lockstep), σ(H) and
null(H) from a QR of H's independent rows (linalg.right_singular), q_from_values, σ₁(J_e)
and the aspects' nearest chords cheaper; summaries unchanged. ``--only stack`` against
session 10's last commit (processes alternated, CPU, 2 calls of 5 pairs): 0.87x (0.85-0.91) and
0.92x (0.83-0.94), 14.8-16.0 s against 16.8-18.5 s median; in a faster hour 0.81x
(0.75-0.87, 4 pairs), the stack alone 11.2-13.3 s (10.9 s in one run of this script). With
2 workers 7.1 s, 1.54x (issue #13 asks 1.8x: each worker merges half the slices and loads
the model and generic ranks itself). Split of one run (thread CPU
time of the slices' own work, wall time of the merged calls; 15.0 s in all): merged
tracing 4.9 s, merged assembly 1.2 s, merged Newton 0.9 s; per slice (all 21) tangent
frames 2.1 s (kinematics 0.6, QR and σ 0.7, aligned bases 0.6), aspects 1.6 s, σ of
S_a T and J_e T 0.8 s, singular curves' branches 0.8 s, free radius 0.5 s, seeds near the
cover 0.4 s, detection 0.45 s. Tried and not kept: stacking the aspects' nearest-chord
blocks (compute-bound: no faster), stopping a refinement row that stops improving (more
refinements failed; the 0.25 s it saved not worth a missed detection).

Session 12 (2026-12-21): the batch pass forms every frame's Jacobian rows as one stacked
[I | -[p]x] product (it had cost more per row than Pinocchio's computeJointJacobians:
1.9 against 1.2 us a 3-RPR row). ``--only stack`` in one process against session 11's
last commit, alternately: 0.91x (0.83-0.94, 4 pairs) after that change, 0.96-0.97x
(0.93-0.99, 6 pairs) in later calls; a slow hour's 11.4-12.8 s, a fast hour's 6.6-7.1 s
(6.9-7.1 s for the old code in that hour). With 2 workers 1.63-1.68x the 1-worker run in
the bench (1.80-1.89x in a separate script alternating 1 and 2 workers: 21 slices split
11/10 cap it at 1.91x). Split of the fast hour's run (6.8 s): merged tracing 2.3 s,
merged Levenberg-Marquardt 0.5 s, merged Newton 0.4 s, the slices' own work ~3.5 s. Tried
and not kept: a one-sided Jacobi SVD in numpy for the 3x3 and 4x4 matrices (1.5x faster
at 4,000 rows, 2-10x slower at a few hundred: numpy's per-call cost); stopping the
assembly's Levenberg-Marquardt after 12 rejected steps instead of 30 (same records, no
faster).

Session 13 (2026-12-21): a yappi profile of the stack (all threads) put ~0.8 s in small
LAPACK SVDs (σ of each sample's 3 × 3 S_a T and J_e T and 4 × 4 R, the aligned bases'
polar factors, the aspects' sheet test) and ~0.45 s in per-curve loops (detection's
minima and sign changes, the runs, the aspects' along-curve edges): now the Gram matrix's
eigenvalues, a Newton-Schulz polar factor, Sylvester's criterion, and every curve at once;
the linking hook no longer measures pairs that one joint already puts out of reach (the
five-bar's 141,000 pair distances a scan: 3,800). Results bit-identical (the stack's
per-slice summaries; cover and branch samples of six models). ``--only stack`` against
session 12's last commit in one process, alternately (CPU): 0.89x (0.89-0.90, 4 pairs);
6.0-6.5 s at 22:41 UTC, 2 workers 1.58x (1.51-1.66x, 3 alternating pairs). Five-bar
analysis 0.91x (0.89-0.94), 0.48-0.50 s. Thread-time split of the stack's per-slice work
(8.0 s run, a slower minute): cover 1.38 s (of which tangent frames 0.88), aspects 0.89,
singular curves 0.60, σ and determinants 0.38, free radius 0.37, detection 0.2.

What changed in session 8 (profile above): a second-order predictor (the tangent bent by its
last turn: one corrector evaluation a step less), the bordered corrector summing its steps
on additive systems instead of differencing each iterate, a curve stepping onto a joint
limit instead of bisecting towards it (the 3-RPR slice, counted once with an instrumented
tracer: 607 rejected steps in 119 of its 143 lock-steps before, 156 in 73 of 114 after),
the free radius's foot of the perpendicular by Newton instead of 80 traced points, exact
angular-row derivatives of J_e (the 3-RPR's end-effector system batched), aspects' close
pairs on a principal-axes grid. What is left is spread thin: each configuration costs
≈ 6–7 µs through Pinocchio's Python bindings and ≈ 40 µs of tracer work all told
(corrector passes, Jacobian, tangent, frames), and each lock-step ≈ 3 ms of numpy calls
whatever its width (the 3-RPR slice still has ≈ 100; tracing the cover at 8× the step
first to seed it densely cut them to ≈ 30 but cost as much as it saved -- a one-off
trial, so it is not done). At ``--resolution 16`` (449 cover samples instead of 3950) a
slice takes 0.43 s; at the default, 1.04 s, and the 21-slice stack 21.7 s.

Session 17 (2026-12-23): a slice also measures its free disk in the nominal's mode
(closedchain/scan/zones.py: 36 rays followed by continuation, one Gauss-Newton batch, its
calls merged across a stack's slices). 8 % of the 3-RPR slice (0.59 s); ``bench_pair.py
c9df940 --jobs stack,scans --pairs 3``: the slice 1.12x (1.09-1.14), the stack 1.18x
(1.07-1.51; 7.8-9.8 s CPU, 68 merged calls of 1-20 slices, 0.4 s in them), identical
results. Kept: sectioning each ray's event (4 points a round, 8 rounds: 36 solver calls a
slice) instead of bisecting it (32 halvings: 144 calls), and refining the nearest event
before checking the scan's branches, so that they are marched to only when one is nearer
(the 3-RPR: never).

Session 18 (2026-12-24): the scan's random guesses drawn as one array
(``Mechanism.random_configurations``) and their held joints set with ``set_values_batch``
(21,000 ``q_from_values`` calls a 21-slice stack before), the same seeds: ``bench_pair.py
5a74e6c --jobs scans,stack --pairs 3`` 0.96-1.05x on the scans, 0.975x (0.84-1.09) on the
stack, identical results, in a slow hour (stack 12.5-14.3 s CPU). The finite-difference
extended systems (C-space and left forms) batched over rows: the Delta's held slice
(``--hold z=-0.35 --resolution 16 --no-plots``, processes alternated, 3 pairs) 0.58x, 22.9 s against
37.8 s; a cProfile of it had put 10.6 of 21.2 s in the refinement, 6.7 s of that in
row-by-row ``_evaluate`` calls. A Gough-Stewart slice near its singular base plane (z =
0.15 m, level, ``--resolution 24``) spent 54 of 77 s (profiled) refining 3,300 sigma
minima of which none converged (every sample there is near-singular): each failing row
ran 40 Newton iterations, a finite-difference Jacobian each. Their iterates leave the
refinement's 0.5 radius in the first step or two, so a row is now given up once it is 3.0
away (``detect.REFINE_REACH``; the farthest an accepted refinement went out, measured on
eight models' scans: 0.95, on the Delta): that slice 65 -> 30 s, every other result identical
(``bench_pair.py HEAD --jobs scans,stack``: 0.96-1.03x; the Delta's held slice the same
counts and radii). Session 11 had tried stopping rows that stop *improving*, which lost
detections; this stops only rows that go where they would be refused.

Session 19 (2026-12-24): a thread-time split of the stack (8.6 s wall) put 1.0 s in the
slices' own ``mode_free_radius`` and 0.75 s in its merged Gauss-Newton calls, 80 % of it
(a profiled slice) refining joint limits by three rounds of nine rays from the home. A
limit is now refined onto the curve where its joint stays at the bound, by the same
foot-of-the-perpendicular Newton as a singular locus (exact: the old rounds were 1e-7 m
off): ``bench_pair.py 52df828 --jobs stack,scans --pairs 4`` 0.96x (0.75-1.13, a slow
phase). The cover keeps its end-effector origins for the rays' step (a residual pass of
every sample less) and the rays' and aspects' actuator values take null(H) from a QR and
sigma(S_a T) from the Gram matrix, as the detection does (8.5 -> 5.2 us a 3-RPR row):
against 12d6a1d 0.88x (0.86-0.98, 4 pairs), identical summaries. Left as measured: the
stack is 7.3-11.6 s in this session's runs (02:50-03:30 UTC: one hour's drift, the
merged tracing alone 2.3-3.6 s); what remains is per row (about 60-100 us a cover sample
over tracing, frames, detection and aspects: numpy's per-matrix cost on 6 x 7 stacks), so
merging further does not shrink it. Tried and not kept: the feet of perpendiculars of a
slice batched (one secant-Newton over all its candidates): the same 0.5-0.6 s, results
equal to 1e-16, no faster in pairs.

Session 21 (2026-12-24, a faster VM from 05:50 UTC: AMD EPYC, AVX-512; the same code's
crank-rocker analysis 0.044 s against 0.10-0.16 s the day before). The special four-bars
missed the 0.05 s target (parallelogram, kite, rhombus 0.061-0.068 s with ``cc.load``).
Real-time split of the rhombus then (wrapped stage functions, 10 runs): cover tracing
35 ms (48 lock-steps, a width-2 tail of 15 from one seedless gap on the parallelogram
branch: the held grid's values there had assembled on other branches), branch switching
at the bifurcations 11 ms (tangent cones 3, Newton of 78 starts 3, their nearness to the
cover 5: float modulo in the angle wrap), aspects 6, the held-joint seeds' assemblies 6
(two Levenberg-Marquardt runs, one 46 passes long), branch typing 5. Changed: the seeds'
assemblies as one masked batch, 48 random seeds and the held grid at pi/12 (the main
trace 48 -> 20 lock-steps), a floor for the wrap, the tangent cone's zeros refined as one
batch, and the cone conditioned on the right obstructions (it had been degenerate at the
four-bars' crossings, so the 16 sphere seeds a crossing had done the work; now two lines,
and no sphere seeds where null(H) is a plane). ``bench_pair.py f3d01e1 --jobs scans``:
crank-rocker 0.84x, parallelogram 0.68x, kite 0.72x, rhombus 0.70x, slider-crank 0.65x;
the four-bars and slider-crank 0.029-0.049 s in this script's calls (06:37-06:50 UTC).

Session 22 (2026-12-24, same VM): ``--only concurrency`` showed that two busy processes left
to the scheduler shared one core for part of their run (two 11-slice stacks 1.23-1.25x
their wall time alone at the same CPU time; 1.01-1.03x bound to a core each). Local pools
with a worker a core now bind them (``processes.binds``), and the command and its workers
share one malloc arena (``processes.one_malloc_arena``: the lock-step threads' arenas had
kept what each freed; the stack's peak 405 -> 286 MiB). ``--only stack``: 1.73x (1.66-1.80)
after the binding, 1.79x (1.71-1.81) and 1.74x (1.68-1.78) after the arena, against 1.67x
(1.40-1.75) before (5 pairs each). What is left (``--only concurrency`` now prints the
first two): the stack in one process over its 11-slice share alone, the most 2 workers can
gain, 1.75x and 1.94x in two rounds (09:20 UTC, the machine drifting); each share in the
bound pool 1.04-1.14x its time alone; the pool's start and end 0.02-0.04 s (a timeline of
one run). Tried and not kept: the command's own process as one of the two workers
(1.69-1.80x against 1.65-1.77x, 4 alternating runs of a one-off script).

Session 28 (2026-12-24): ``--only instructions`` counts the stack's work with valgrind's
cachegrind, which the VM's noise does not reach: 45.76 G instructions in one process, its
2-worker shares 24.55 G (11 slices) and 23.18 G (10), the lock-step split 4.3 % dearer in
all: at most 1.86x on 2 cores. Contiguous halves (a one-off run): 23.52 G and 23.89 G,
1.91x, only because this model's positive-yaw slices cost more (2.65-3.52 G a slice alone).
After the limit boundaries (08bd510, a37e8f3): 49.88 G, shares 26.76 G and 25.54 G, the split
4.9 % dearer, still at most 1.86x.

Session 29 (2026-12-24, 23:13-23:33 UTC): ``--only stack`` 1.84x (1.70-1.93x, 5 pairs) and
1.79x (1.74-1.84x, 3 pairs); a 22-slice stack (split 11/11) 1.80x in a one-off script, no
better. Alternating the stack, its two shares alone and the pool in one script (4 rounds):
the stack 1.84-1.95x (median 1.85x) its 11-slice share, the wall-time ceiling the
instructions' 1.86x; a share in the pool 1.01-1.14x its time alone. With k identical
slices the lock-step's cost is about 0.2 s + 0.227 s k (yaw 0.5; 0.12 s of the fixed part
in the merged tracer's width-independent numpy calls, the rest spread over some 30
functions): the fixed part, paid once a worker, is what a 2-worker run repeats. Counted in
cProfile calls (one worker, default resolution): 1 slice 322 k, 11 slices 756 k, 21 slices
1,126 k -- about 280 k calls a lock-step run makes whatever its width, 40 k a slice.

Session 30 (2026-12-25): the Delta's default stack, its slices alone (CPU, from the lowest
up; two one-off scripts, not this one): 3.1-3.7, 6.8-6.9, 10.8-11.0, 15.2-16.4,
21.3-22.6 s, in proportion to their covers (1,582 to 11,443 samples), so every other slice
to a worker gives one 3 of 5 (36 of 58 s).
Profile of the dearest, z = -0.3309 (cProfile, tottime, 29.7 s profiled)::

    ncalls  tottime  cumtime  function
     13734    2.913    2.913  constraints._read_rows
      6157    2.491    2.646  constraints._frame_jacobians
     96078    1.093    1.833  Mechanism.coordinate_differences  (curve_distances: 46,253
    144073    1.011    1.693  Mechanism.coordinates              calls, 4.8 s cumulative)
        15    0.008   10.810  detect.refine_all (cumulative; 6.75 s in its first C-space
                              batch: 796 detections, 6 kept)

The curve distances are one batch per polyline set now (detect.polyline_distances): 20.6 s
profiled, 5.3 M calls instead of 10.0 M; ``bench_pair.py 31c1f29 --jobs delta`` 0.91x
(0.90-0.98x, 3 pairs), identical. What remains is refinement (8.9 of 20.7 s): the C-space
detections along the slice's near-singular stretches (sigma_cs 1e-3 to 1e-2), of which 37 of
796 converge and 6 within REFINE_RADIUS, each failing row taking ~20 Newton iterations with
a central-difference Jacobian (2 nv + 1 kinematics). A smaller REFINE_REACH would save most
of it (1.0: 4.8 -> 1.7 s on that batch, the same 6 kept) but is not safe: across
``scripts/snapshot.py`` kept refinements went as far as 2.49 from their start.

Session 32 (2026-12-25): the refinement gives up a row whose residual has levelled off far
from zero (continuation.STALL_RTOL: a local minimum of |F| that is not a zero, where the
failing rows of the dearest slice had spent up to 40 iterations each): ``bench_pair.py
c0e12f0 --jobs delta`` 0.85x (0.79-0.90x, 3 pairs), identical; the 3-RPR stack 0.92x.
``--only instructions`` now also scans 1 and 11 copies of one slice in lock-step: 3.88 G
and 27.65 G instructions, so 1.50 G a lock-step run (with the first scan's one-time work)
and 2.38 G a slice; the stack 51.48 G, its shares 27.59 G and 26.53 G: at most 1.87x.
Even with no fixed cost the 11/10 split allows 1.91x, and ``--only concurrency``'s
pure-Python loop, now bound to a core as the pool binds its workers, ran 1.04x its time
alone when both cores were busy (median of 5 rounds, 0.84-1.53x; 08:07 UTC).
A wall-clock profile (pyinstrument, not cProfile: its per-call cost had put 65 of 238
profiled seconds in the degenerate tracer's seed choice, which takes under 0.5 s)
of Solo-12's lowest slice at --resolution 16 (58 s): the free flyer's SE(3) logarithms
were 14 s of it, 8.6 s in the cover's and the refinement's nearness tests row by row
(CoverBuilder.near_many, detect._within). Mechanism.within now takes them only where the
legs' joints (a lower bound) leave a pair in doubt: 0.92x and 0.94x (2 alternating pairs,
whole processes), scan.json identical.
"""

from __future__ import annotations

import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")  # one core, as the targets say

import argparse  # noqa: E402
import math  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "scripts"))

from make_models import five_bar_point  # noqa: E402

import closedchain as cc  # noqa: E402
from closedchain.holds import parse_holds  # noqa: E402
from closedchain.processes import one_blas_thread, one_malloc_arena  # noqa: E402
from closedchain.scan import scan  # noqa: E402
from closedchain.scan.stack import SliceAxis, scan_stack, slice_options  # noqa: E402

#: The stages of a scan, by the function that does each (module, name).
STAGES = [("closedchain/assembly.py", "assemble_batch", "seeds (assembly)"),
          ("closedchain/scan/cover.py", "trace_seeds", "cover (tracing)"),
          ("closedchain/scan/cover.py", "add_curves", "cover (tangent frames)"),
          ("closedchain/scan/detect.py", "refine_all", "refinement"),
          ("closedchain/scan/detect.py", "singular_sets", "singular curves"),
          ("closedchain/scan/zones.py", "free_radius", "free radius"),
          ("closedchain/scan/zones.py", "mode_free_radius", "free radius in the mode"),
          ("closedchain/scan/detect.py", "sigmas_and_jacobians", "detection (sigma_min)"),
          ("closedchain/aspects.py", "aspect_graph", "aspects")]


def stage_split(run: Callable[[], Any]) -> str:
    """One profiled call of ``run``: each stage's share of the profiled total."""
    import cProfile
    import pstats

    pr = cProfile.Profile()
    pr.enable()
    run()
    pr.disable()
    st = pstats.Stats(pr).stats  # type: ignore[attr-defined]
    total = max(v[3] for v in st.values())
    parts = []
    for file, name, label in STAGES:
        cum = sum(v[3] for (f, _, fn), v in st.items() if f.endswith(file) and fn == name)
        if cum:
            parts.append(f"{label} {100 * cum / total:.0f} %")
    return ", ".join(parts)


def best_of(repeat: int, run: Callable[[], Any]) -> tuple[float, Any]:
    """Fastest wall time of ``repeat`` calls, and the last result."""
    best, out = math.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = run()
        best = min(best, time.perf_counter() - t0)
    return best, out


def bench_slices(repeat: int, pairs: int = 3) -> None:
    """The 3-RPR at constant orientation, one slice and a 21-slice stack (one worker)."""
    spec = ROOT / "models/three_rpr/three_rpr.toml"
    mech = cc.load(spec)
    hold = parse_holds(["yaw=0.5"], mech)
    dt, r = best_of(repeat, lambda: scan(mech, hold=hold))
    n = len(r.cover.q)
    print(f"\n3-RPR slice yaw=0.5: {dt:.2f} s, {n} cover samples, "
          f"{len(r.singular_branches)} branches, "
          f"free radius {r.free_radius:.4f} m, in the nominal's mode "
          f"{r.mode_free_radius:.4f} m")
    print(f"  split: {stage_split(lambda: scan(mech, hold=hold))}")
    dt, r = best_of(repeat, lambda: scan(mech, hold=hold, resolution=16))
    print(f"  at --resolution 16: {dt:.2f} s, {len(r.cover.q)} cover samples "
          "(what a slice costs beyond its samples: lock-steps and fixed work)")
    bench_stack(mech, spec, pairs)


def bench_stack(mech: cc.Mechanism, spec: Path, pairs: int = 3) -> None:
    """The 3-RPR's 21-slice yaw stack on one worker, with its merged calls by kernel; then,
    on two cores or more, ``pairs`` alternating runs on one and on two workers (issue #13:
    the ratio ≥ 1.8x), each pair's ratio taken from runs a few seconds apart (the machine's
    speed drifts by more than the effect over minutes)."""
    axis = SliceAxis("yaw", -1.0, 1.0, 21)
    calls: list[tuple[str, int, float]] = []
    dt, _ = best_of(1, lambda: scan_stack(mech, spec, [], axis, workers=1,
                                          on_call=lambda *c: calls.append(c)))
    print(f"3-RPR stack of 21 yaw slices, 1 worker: {dt:.1f} s "
          f"({dt / 21:.2f} s per slice)")
    for kernel in dict.fromkeys(k for k, _, _ in calls):
        mine = [(n, t) for k, n, t in calls if k == kernel]
        print(f"  merged {kernel.lstrip('_')}: {sum(t for _, t in mine):.1f} s in "
              f"{len(mine)} calls of {min(n for n, _ in mine)}-{max(n for n, _ in mine)} "
              "slices")
    if (os.cpu_count() or 1) < 2 or pairs < 1:
        return
    ones, twos = [], []
    for _ in range(pairs):
        ones.append(best_of(1, lambda: scan_stack(mech, spec, [], axis, workers=1))[0])
        twos.append(best_of(1, lambda: scan_stack(mech, spec, [], axis, workers=2))[0])
    ratios = sorted(a / b for a, b in zip(ones, twos, strict=True))
    print(f"  1 worker {min(ones):.1f}-{max(ones):.1f} s, 2 workers {min(twos):.1f}-"
          f"{max(twos):.1f} s: 2 workers {ratios[len(ratios) // 2]:.2f}x the speed of 1 "
          f"(median of {pairs} alternating pairs; {ratios[0]:.2f}-{ratios[-1]:.2f}x)")
    whole_stack_memory(spec)


#: Runs a command and prints the peak RSS of its largest process [kB] (a fresh parent, so
#: that no earlier child's peak counts).
PEAK = """
import resource, subprocess, sys
subprocess.run(sys.argv[1:], check=True, capture_output=True)
print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
"""


def whole_stack_memory(spec: Path) -> None:
    """The whole ``scan --slices yaw=-1:1:21 --no-plots`` with 1 and 2 workers: wall time
    and the peak RSS of its largest process."""
    import subprocess

    with tempfile.TemporaryDirectory() as tmp:
        for workers in (1, 2):
            cmd = [sys.executable, "-m", "closedchain.cli", "scan", str(spec), "--slices",
                   "yaw=-1:1:21", "--workers", str(workers), "--no-plots", "--quiet",
                   "--out", str(Path(tmp) / "out")]
            t0 = time.perf_counter()
            kb = int(subprocess.run([sys.executable, "-c", PEAK, *cmd], check=True,
                                    capture_output=True, text=True).stdout)
            print(f"  whole `scan --slices yaw=-1:1:21 --workers {workers} --no-plots`: "
                  f"{time.perf_counter() - t0:.2f} s, peak RSS of its largest process "
                  f"{kb / 1024:.0f} MiB", flush=True)


def stack11() -> int:
    """An 11-slice 3-RPR stack on one worker, after one run to warm up: prints its wall and
    CPU seconds (the unit of :func:`bench_concurrency`)."""
    spec = ROOT / "models/three_rpr/three_rpr.toml"
    mech = cc.load(spec)
    axis = SliceAxis("yaw", -1.0, 1.0, 11)
    scan_stack(mech, spec, [], axis, workers=1)
    w, c = time.perf_counter(), time.process_time()
    scan_stack(mech, spec, [], axis, workers=1)
    print(f"{time.perf_counter() - w:.3f} {time.process_time() - c:.3f}")
    return 0


#: The 3-RPR stack's slices as :func:`closedchain.scan.stack.scan_stack` runs them.
STACK_OPTIONS: dict[str, Any] = slice_options()


def stack_part(part: str) -> int:
    """One process of :func:`bench_instructions`: the imports, the 3-RPR loaded and its
    generic ranks measured (the baseline, ``none``), then ``part`` of the 21-slice yaw
    stack scanned: ``all`` (in one process) or ``share-K`` (worker K's share of 2). The
    stack's own worker function loads the spec and measures the ranks once more, as each
    worker of ``scan --slices ... --workers 2`` does."""
    from closedchain.classify import generic_ranks
    from closedchain.scan.stack import _scan_many, shares

    spec = str(ROOT / "models/three_rpr/three_rpr.toml")
    generic_ranks(cc.load(spec))
    jobs = [[f"yaw={v!r}"] for v in SliceAxis("yaw", -1.0, 1.0, 21).values()]
    if part == "all":
        _scan_many(spec, jobs, STACK_OPTIONS)
    elif part.startswith("same-"):  # K copies of one slice: the lock-step's fixed cost
        _scan_many(spec, [["yaw=0.5"]] * int(part[5:]), STACK_OPTIONS)
    elif part.startswith("share-"):
        _scan_many(spec, [jobs[i] for i in shares(len(jobs), 2)[int(part[6:])]],
                   STACK_OPTIONS)
    return 0


def bench_instructions() -> None:
    """Instructions, not seconds (valgrind's cachegrind, whose counts this VM's noise does
    not reach): the 21-slice 3-RPR stack in one process against each 2-worker share. Their
    ratio is the most 2 workers can gain on this work; the wall-time ratio of
    :func:`bench_stack` falls short of it by what the two processes take from each other
    (``--only concurrency``). Each count is of a whole process less one that only
    imports and loads the model (~30x slower than native: 3.5 minutes on 2 cores)."""
    import shutil
    import subprocess
    from concurrent.futures import ThreadPoolExecutor

    if shutil.which("valgrind") is None:
        print("instructions: valgrind is not installed")
        return

    def count(part: str) -> float:
        run = subprocess.run(["valgrind", "--tool=cachegrind", "--cache-sim=no",
                              "--cachegrind-out-file=/dev/null", sys.executable, __file__,
                              "--only", "stack-part", "--part", part],
                             capture_output=True, text=True, check=True)
        refs = next(line for line in run.stderr.splitlines() if "I   refs:" in line)
        return int(refs.rsplit(":", 1)[1].replace(",", "")) / 1e9

    with ThreadPoolExecutor(2) as pool:
        none, whole, a, b, one, eleven = pool.map(
            count, ["none", "all", "share-0", "share-1", "same-1", "same-11"])
    whole, a, b, one, eleven = (x - none for x in (whole, a, b, one, eleven))
    print(f"instructions (cachegrind): imports, the 3-RPR and its generic ranks {none:.2f} G; "
          f"the 21-slice stack in one process {whole:.2f} G ({whole / 21:.2f} G a slice)")
    print(f"  2-worker shares: 11 slices {a:.2f} G, 10 slices {b:.2f} G (splitting the "
          f"lock-step adds {100 * (a + b - whole) / whole:.1f} %): at most "
          f"{whole / max(a, b):.2f}x on 2 cores (21/11 = 1.91x without that loss)")
    per = (eleven - one) / 10
    print(f"  1 and 11 copies of the slice yaw=0.5 in lock-step: {one:.2f} G and "
          f"{eleven:.2f} G, so {one - per:.2f} G a lock-step run (its fixed cost, with the "
          f"first scan's one-time work) and {per:.2f} G a slice")


def bench_concurrency(rounds: int = 2) -> None:
    """What two busy processes get of this machine: an 11-slice stack in a process alone,
    then in two processes started together, left to the scheduler and bound to a core each,
    ``rounds`` times (issue #13's 2-worker target: independent jobs bound any 2-worker
    speed-up by the cores they really get)."""
    import subprocess

    cmd = [sys.executable, __file__, "--only", "stack11"]

    def parse(text: str) -> tuple[float, float]:
        wall, cpu = (float(x) for x in text.split())
        return wall, cpu

    def bound(core: int) -> Callable[[], None]:
        return lambda: os.sched_setaffinity(0, {core})

    cores = sorted(os.sched_getaffinity(0))
    ways = [("left free", [None, None])]
    if len(cores) >= 2:
        ways.append(("bound to a core each", [bound(c) for c in cores[:2]]))
    for _ in range(rounds):
        alone = parse(subprocess.run(cmd, capture_output=True, text=True, check=True).stdout)
        for label, pins in ways:
            procs = [subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True, preexec_fn=pin)
                     for pin in pins]
            try:
                both = [parse(p.communicate()[0]) for p in procs]
            finally:  # (one that failed, or an interrupt: leave no stack running)
                for p in procs:
                    if p.poll() is None:
                        p.kill()
                        p.wait()
            print(f"11-slice stack alone: {alone[0]:.2f} s wall ({alone[1]:.2f} s CPU); two "
                  f"at once, {label}: {both[0][0]:.2f} and {both[1][0]:.2f} s wall "
                  f"({both[0][1]:.2f}, {both[1][1]:.2f} s CPU): {both[0][0] / alone[0]:.2f}x "
                  f"and {both[1][0] / alone[0]:.2f}x the wall time alone", flush=True)


def _loop_seconds(n: int = 20_000_000, core: int | None = None) -> tuple[float, float]:
    """A pure-Python loop (its data in the caches), on ``core`` if given: wall and CPU
    seconds."""
    if core is not None:
        os.sched_setaffinity(0, {core})
    w, c = time.perf_counter(), time.process_time()
    x = 0
    for i in range(n):
        x += i
    return time.perf_counter() - w, time.process_time() - c


def _share_seconds(spec: str, jobs: list[list[str]], options: dict[str, Any]
                   ) -> tuple[float, float]:
    """A stack's share of slices scanned here (in a pool worker: that worker's share):
    wall and CPU seconds."""
    from closedchain.scan.stack import _scan_many

    w, c = time.perf_counter(), time.process_time()
    _scan_many(spec, jobs, options)
    return time.perf_counter() - w, time.process_time() - c


def bench_concurrency_parts(rounds: int = 2) -> None:
    """What else two busy processes lose on this machine: a pure-Python loop alone and two
    at once; the 21-slice stack in one process against its larger share alone (the most two
    workers can gain); its two worker shares alone and in its 2-worker pool, bound and left
    free; and the whole 2-worker stack command with numpy's default BLAS threads (2)
    against the one the command sets (``processes.one_blas_thread``), and with its workers
    left free (``processes.binds``)."""
    import subprocess
    from concurrent.futures import ProcessPoolExecutor

    from closedchain.pool import LocalPool

    cores = sorted(os.sched_getaffinity(0))[:2]
    loops = []
    for _ in range(max(rounds, 5)):  # bound to a core each, as the stack's pool binds them
        alone = [_loop_seconds(60_000_000, c)[0] for c in cores]
        with ProcessPoolExecutor(len(cores)) as pool:
            both = list(pool.map(_loop_seconds, [60_000_000] * len(cores), cores))
        loops.append(max(w for w, _ in both) / statistics.mean(alone))
        print("pure-Python loop alone on each core: "
              + ", ".join(f"{a:.2f} s" for a in alone) + "; two at once: "
              + ", ".join(f"{w:.2f} s wall ({c:.2f} CPU)" for w, c in both)
              + f": {loops[-1]:.2f}x", flush=True)
    print(f"  two busy processes on this machine: the slower {statistics.median(loops):.2f}x "
          f"its time alone (median of {len(loops)} rounds, {min(loops):.2f}-"
          f"{max(loops):.2f}x)", flush=True)
    spec = str(ROOT / "models/three_rpr/three_rpr.toml")
    options = STACK_OPTIONS
    jobs = [[f"yaw={v!r}"] for v in SliceAxis("yaw", -1.0, 1.0, 21).values()]
    shares = [jobs[0::2], jobs[1::2]]
    _share_seconds(spec, shares[1], options)  # warm-up
    for _ in range(rounds):
        alone = [_share_seconds(spec, sh, options) for sh in shares]
        whole = _share_seconds(spec, jobs, options)
        print(f"21-slice stack in one process: {whole[1]:.2f} s CPU; its 11-slice share "
              f"alone {alone[0][1]:.2f} s: at most {whole[1] / alone[0][1]:.2f}x from 2 "
              "workers", flush=True)
        for label, bind in (("bound", True), ("left free", False)):
            with LocalPool(2, bind=bind) as pool:
                pooled = list(pool.map(_share_seconds, [spec] * 2, shares, [options] * 2))
            print(f"21-slice stack's shares (11, 10 slices) in its 2-worker pool, {label}: "
                  + ", ".join(f"{p[0]:.2f} s wall ({p[1]:.2f} CPU) against {a[0]:.2f} s "
                              f"alone: {p[0] / a[0]:.2f}x"
                              for p, a in zip(pooled, alone, strict=True)), flush=True)
    cmd = [sys.executable, "-m", "closedchain.cli", "scan", spec, "--slices",
           "yaw=-1:1:21", "--workers", "2", "--no-plots", "--quiet"]
    # the same command with the pool's workers never bound (processes.binds)
    free = [sys.executable, "-c", "import sys, closedchain.processes as p; p.binds = lambda "
            "*a: False; from closedchain.cli import main; sys.exit(main(sys.argv[1:]))",
            *cmd[3:]]
    base = {k: v for k, v in os.environ.items()
            if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(rounds):
            times = {}
            for label, env, run in (("numpy's default (2 BLAS threads)",
                                     {**base, "OPENBLAS_NUM_THREADS": "2"}, cmd),
                                    ("the command's one BLAS thread", base, cmd),
                                    ("one BLAS thread, workers left free", base, free)):
                t0 = time.perf_counter()
                subprocess.run([*run, "--out", str(Path(tmp) / "out")], env=env, check=True,
                               capture_output=True)
                times[label] = time.perf_counter() - t0
            print("whole `scan --slices yaw=-1:1:21 --workers 2 --no-plots`: "
                  + ", ".join(f"{k} {v:.2f} s" for k, v in times.items()), flush=True)


def five_bar_variant(tmp: Path, name: str, l1: float, l2: float, l3: float, l4: float,
                     base: float) -> Path:
    """The shipped five-bar's spec on a five-bar of other lengths [m] (``make_models``'s
    argument order: left proximal, left distal, right distal, right proximal, base), written
    in ``tmp`` without the nominal pose; its spec's path."""
    (tmp / f"{name}.urdf").write_text(five_bar_point(name, l1, l2, l3, l4, base).text())
    spec = (ROOT / "models/five_bar/five_bar.toml").read_text()
    spec = spec.replace('name = "five_bar"', f'name = "{name}"').replace(
        'urdf = "five_bar.urdf"', f'urdf = "{name}.urdf"')
    spec = spec[: spec.index("[nominal]")]
    (tmp / f"{name}.toml").write_text(spec)
    return tmp / f"{name}.toml"


def equal_links_five_bar(tmp: Path) -> Path:
    """The five-bar with all links (and the base) 1.25 m, CuikSuite's benchmark case."""
    return five_bar_variant(tmp, "five_bar_125", 1.25, 1.25, 1.25, 1.25, 1.25)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="runs per model (best is reported)")
    ap.add_argument("--pairs", type=int, default=3,
                    help="alternating 1- and 2-worker runs of the stack (0: none)")
    ap.add_argument("--only", choices=["mobility-2", "slices", "stack", "concurrency",
                                       "instructions", "stack11", "stack-part"],
                    help="one part of the bench (stack: the 21-slice stack alone; "
                         "concurrency: what two processes at once get of this machine; "
                         "instructions: the stack's 2-worker shares counted by valgrind)")
    ap.add_argument("--part", default="none", help=argparse.SUPPRESS)
    args = ap.parse_args()
    # as the command and its pool's workers run: the in-process 1-worker stack otherwise
    # gives each lock-step thread a malloc arena of its own, unlike the 2-worker pool
    one_blas_thread()
    one_malloc_arena()
    if args.only == "stack11":  # one process of --only concurrency
        return stack11()
    if args.only == "stack-part":  # one process of --only instructions
        return stack_part(args.part)
    if args.only == "instructions":
        bench_instructions()
        return 0
    if args.only == "concurrency":
        bench_concurrency()
        bench_concurrency_parts()
        return 0
    if args.only == "slices":
        bench_slices(args.repeat, args.pairs)
        return 0
    if args.only == "stack":
        spec = ROOT / "models/three_rpr/three_rpr.toml"
        bench_stack(cc.load(spec), spec, args.pairs)
        return 0
    with tempfile.TemporaryDirectory() as tmp:
        specs = [ROOT / "models/four_bar/crank_rocker.toml",
                 ROOT / "models/four_bar/parallelogram.toml",
                 ROOT / "models/four_bar/kite.toml",
                 ROOT / "models/four_bar/rhombus.toml",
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
    if args.only is None:
        bench_slices(args.repeat, args.pairs)
    import resource

    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # Linux: KiB
    print(f"\npeak resident memory of this process: {peak:.0f} MiB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
