#!/usr/bin/env python3
"""Paired speed comparison of this tree against another revision, in one process.

    python scripts/bench_pair.py REV [--jobs scans,stack,classify,solo,solo8,sololow,solo24,delta]
        [--pairs N]
    python scripts/bench_pair.py --base-path DIR [...]

The other revision (a git revision, checked out into a temporary worktree that is removed
afterwards, or an existing checkout ``DIR``) is imported under another package name
(``ccbase``) next to this tree's ``closedchain``. Each job then runs alternately on the
base (A) and on this tree (B), ``--pairs`` times, and the script prints the median and
range of the CPU-time ratio B/A (``time.process_time``: every thread of this process),
and whether the two give the same results:

* ``scans``: ``scan`` of the four-bars, the slider-crank, the five-bars, the parallelogram
  arm and a 3-RPR slice
  (``--hold yaw=0.5``): identical cover samples, branch samples and point counts;
* ``stack``: the 21-slice 3-RPR yaw stack on one worker: identical per-slice summaries
  (cover samples, branches, points, free radius, and the free radius in the nominal's mode
  where both revisions have it);
* ``classify``: ``classify_batch`` of 4,000 Gough–Stewart and TALOS configurations: the
  same types, and the largest relative difference of the σ_min;
* ``solo``: Solo-12 standing, the middle slice of its default stack (``--hold roll=0
  --hold pitch=0 --hold yaw=0 --hold z=0.1721``) at ``--resolution 16``, a free flyer and
  singular curves where two singular sets coincide: as ``scans``. Not in the default jobs
  (about 20-40 s a run);
* ``solo8``: the level slice z = 0.172 at ``--resolution 8`` (``tests/test_detect.py``'s
  128 arcs, a bent knee's two signs closer than 2h): as ``scans``, 15-25 s a run;
* ``sololow``: Solo-12's lowest slice of its default stack, z = 0.0281 (its dearest: about
  half the 2-worker stack's time) at ``--resolution 16``: as ``scans``, 40-60 s a run;
* ``solo24``: Solo-12's second slice of its default stack, z = 0.1001, at the stack's own
  ``--resolution 24`` (degenerate straight-leg curves traced in rounds, detections
  measured against their polylines): as ``scans``, 60-90 s a run;
* ``delta``: the Delta's dearest slice of its default stack, z = -0.3309 at ``--resolution
  24`` (hundreds of detections and branches, limit boundaries): as ``scans``, 20-30 s a
  run.

Profiles behind the held jobs' speed-ups (pyinstrument, wall-clock sampling; cProfile's
per-call cost inflates the many small SE(3) calls), 2026-12-25, sessions 33 and 34::

    delta, before 075f9d4 (21.4 s profiled)     refine_all 4.44 s, of which the extended
      systems' central differences (_fd_batch) 2.70; boundary_detections' refinement 3.02,
      _fd_batch 1.25 -- in all 4.8 s for 17,785 C-space rows, 37 kinematics each
    delta, after (16.8 s)                       the brackets' derivatives 0.77 + 0.31 s
    sololow, before 838f0d5 (54.1 s)            _rejoined's full SE(3) distances 3.65 s in
      the cover, 0.92 s in the singular curves; cover_sheets_at's distances 2.12 s
    sololow, session 34 (46.9 s, at 21592ec)    Mechanism.within's row_distances 10,484
      calls of 1.3 rows (1.45 s, counted by a wrapper) in the nearness tests
    solo24, session 34 (75.2 s, at 799e9a3)     polyline_distances 10.7 s (_trace_degenerate
      5.1, _traced_sets 5.7: every (row, vertex) pair's SE(3) logarithm); within 7.9 s in
      near_many and cover_sheets_at (the joints' bound of every pair 6.6 s); np.array of
      the cover's row list 1.4 s

Why: this project's machine is a shared VM whose speed drifts by up to 2x within an hour,
so two timings minutes apart compare hours, not code. Runs a few seconds apart, in one
process, with the same inputs, compare code; the median of the pairs' ratios is what the
git log quotes. (Whole processes: run the two commands alternately.)
"""

from __future__ import annotations

import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")  # one core, as the targets say

import argparse  # noqa: E402
import contextlib  # noqa: E402
import dataclasses  # noqa: E402
import importlib  # noqa: E402
import importlib.util  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable, Iterator  # noqa: E402
from pathlib import Path  # noqa: E402
from types import ModuleType  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
import closedchain  # noqa: E402

#: ``scans``: (model spec under models/, holds).
SCANS = [("four_bar/crank_rocker.toml", []), ("four_bar/parallelogram.toml", []),
         ("four_bar/kite.toml", []), ("four_bar/rhombus.toml", []),
         ("slider_crank/slider_crank.toml", []), ("five_bar/five_bar_weld.toml", []),
         ("parallelogram_arm/parallelogram_arm.toml", []), ("five_bar/five_bar.toml", []),
         ("three_rpr/three_rpr.toml", ["yaw=0.5"])]
JOBS = ("scans", "stack", "classify", "solo", "solo8", "sololow", "solo24", "delta")
#: ``solo``, ``solo8``, ``sololow``, ``solo24`` and ``delta``: (spec under models/, holds,
#: resolution).
HELD = {"delta": ("delta/delta.toml", ["z=-0.3309"], 24),
        "solo": ("solo12_stance/solo12_stance.toml", ["roll=0", "pitch=0", "yaw=0",
                                                      "z=0.1721"], 16),
        "solo8": ("solo12_stance/solo12_stance.toml", ["roll=0", "pitch=0", "yaw=0",
                                                       "z=0.172"], 8),
        "sololow": ("solo12_stance/solo12_stance.toml", ["roll=0", "pitch=0", "yaw=0",
                                                         "z=0.0281"], 16),
        "solo24": ("solo12_stance/solo12_stance.toml", ["roll=0", "pitch=0", "yaw=0",
                                                        "z=0.1001"], 24)}


def load_base(path: Path, name: str = "ccbase") -> ModuleType:
    """The ``closedchain`` package of the checkout ``path``, imported as ``name``."""
    spec = importlib.util.spec_from_file_location(
        name, path / "closedchain" / "__init__.py",
        submodule_search_locations=[str(path / "closedchain")])
    if spec is None or spec.loader is None:
        raise SystemExit(f"bench_pair: no closedchain package under {path}")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


@contextlib.contextmanager
def worktree(rev: str) -> Iterator[Path]:
    """A temporary detached worktree of ``rev`` (removed afterwards)."""
    with tempfile.TemporaryDirectory(prefix="bench-pair-") as tmp:
        path = Path(tmp) / "base"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "-q",
                        str(path), rev], check=True)
        try:
            yield path
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force",
                            str(path)], check=False)


def cpu(run: Callable[[], Any]) -> tuple[float, Any]:
    """CPU seconds of one call (every thread), and its result."""
    t0 = time.process_time()
    out = run()
    return time.process_time() - t0, out


def paired(label: str, run_a: Callable[[], Any], run_b: Callable[[], Any], pairs: int,
           same: Callable[[Any, Any], str]) -> float:
    """Alternate A and B ``pairs`` times after one warm-up each; print and return the
    median B/A CPU-time ratio."""
    ra, rb = run_a(), run_b()
    verdict = same(ra, rb)
    ratios, times = [], []
    for _ in range(pairs):
        a, _ = cpu(run_a)
        b, _ = cpu(run_b)
        ratios.append(b / a)
        times.append(b)
    med = statistics.median(ratios)
    print(f"{label:<38} B/A {med:.3f} ({min(ratios):.3f}-{max(ratios):.3f}), "
          f"B {min(times):.3f}-{max(times):.3f} s CPU; {verdict}", flush=True)
    return med


def _scan_same(ra: Any, rb: Any) -> str:
    ok = (np.array_equal(np.asarray(ra.cover.q), np.asarray(rb.cover.q))
          and len(ra.singular_points) == len(rb.singular_points)
          and len(ra.singular_branches) == len(rb.singular_branches)
          and all(np.array_equal(x.q, y.q) for x, y in
                  zip(ra.singular_branches, rb.singular_branches, strict=True)))
    return "identical" if ok else "DIFFERENT results"


def _scan_runs(A: ModuleType, rel: str, holds: list[str], **options: Any
               ) -> list[Callable[[], Any]]:
    """``scan`` of the spec ``rel`` (under models/) with ``holds`` and ``options``, as a
    call of the base revision ``A`` and one of this tree (each loads its own mechanism)."""
    runs = []
    for pkg in (A, closedchain):
        mech = pkg.load(ROOT / "models" / rel)
        generic = pkg.generic_ranks(mech)
        scan = importlib.import_module(f"{pkg.__name__}.scan.run").scan
        hold = importlib.import_module(f"{pkg.__name__}.holds").parse_holds(holds, mech)
        runs.append(lambda s=scan, m=mech, g=generic, h=hold: s(m, g, hold=h, **options))
    return runs


def job_scans(A: ModuleType, pairs: int, models: list[str] | None = None) -> list[float]:
    """``scan`` of each model in :data:`SCANS` (or those whose spec contains one of
    ``models``)."""
    out = []
    for rel, holds in SCANS:
        if models and not any(m in rel for m in models):
            continue
        runs = _scan_runs(A, rel, holds)
        label = rel.split("/")[-1].removesuffix(".toml") + (f" {' '.join(holds)}"
                                                             if holds else "")
        out.append(paired(label, runs[0], runs[1], pairs, _scan_same))
    return out


def job_held(A: ModuleType, pairs: int, job: str = "solo") -> float:
    """The held slice ``HELD[job]``."""
    rel, holds, resolution = HELD[job]
    runs = _scan_runs(A, rel, holds, resolution=resolution)
    return paired(f"{Path(rel).stem} {holds[-1]} --resolution {resolution}", runs[0], runs[1],
                  pairs, _scan_same)


def job_stack(A: ModuleType, pairs: int) -> float:
    """The 21-slice 3-RPR yaw stack, one worker."""
    spec = ROOT / "models/three_rpr/three_rpr.toml"
    runs = []
    for pkg in (A, closedchain):
        st = importlib.import_module(f"{pkg.__name__}.scan.stack")
        mech = pkg.load(spec)
        axis = st.SliceAxis("yaw", -1.0, 1.0, 21)
        runs.append(lambda st=st, m=mech, a=axis: st.scan_stack(m, spec, [], a, workers=1))

    def same(sa: Any, sb: Any) -> str:
        # mode_free_radius where both revisions have it (a base from before 2026-12-23 does
        # not)
        both = all(hasattr(s, "mode_free_radius") for st in (sa, sb) for s in st.slices
                   if not isinstance(s, str))

        def summary(stack: Any) -> list[Any]:
            return [(len(s.cover.q), len(s.singular_branches), len(s.singular_points),
                     s.free_radius, *([s.mode_free_radius] if both else []))
                    if not isinstance(s, str) else s for s in stack.slices]
        a, b = summary(sa), summary(sb)
        if a == b:
            return "identical summaries"
        diffs = [f"slice {i}: {x} -> {y}" for i, (x, y) in enumerate(zip(a, b, strict=True))
                 if x != y]
        counts = all(isinstance(x, str) or x[:3] == y[:3] for x, y in zip(a, b, strict=True))
        return (f"{'same counts, ' if counts else ''}DIFFERENT summaries "
                f"({len(diffs)} slices, e.g. {diffs[0]})")

    return paired("3-RPR stack, 21 slices", runs[0], runs[1], pairs, same)


def job_classify(A: ModuleType, pairs: int) -> list[float]:
    """``classify_batch`` of 4,000 configurations near the nominal pose."""
    out = []
    for rel in ("stewart_gough/stewart_gough.toml",
                "talos_double_support/talos_double_support.toml"):
        mb = closedchain.load(ROOT / "models" / rel)
        rng = np.random.default_rng(0)
        base = closedchain.assemble(mb, mb.nominal()).q
        Q = [r.q for r in (closedchain.assemble(mb, mb.integrate(
            base, rng.normal(size=mb.nv) * 0.05 / mb.v_scale)) for _ in range(200))
            if r.is_closed()]
        Q = np.tile(np.array(Q), (-(-4000 // len(Q)), 1))[:4000]
        runs = []
        for pkg in (A, closedchain):
            mech = pkg.load(ROOT / "models" / rel)
            generic = pkg.generic_ranks(mech)
            cb = importlib.import_module(f"{pkg.__name__}.classify").classify_batch
            runs.append(lambda c=cb, m=mech, g=generic, q=Q: c(m, q, g, degeneracy=False))

        def same(ra: Any, rb: Any) -> str:
            if [x.types for x in ra] != [y.types for y in rb]:
                return "DIFFERENT types"
            dev = 0.0
            for x, y in zip(ra, rb, strict=True):
                for a, b in zip(dataclasses.astuple(x.sigma_min),
                                dataclasses.astuple(y.sigma_min), strict=True):
                    if isinstance(a, float) and isinstance(b, float) and a == a:
                        dev = max(dev, abs(a - b) / max(abs(a), 1e-300))
            return f"the same types, sigma_min within {dev:.1e} relative"

        out.append(paired(f"classify_batch {rel.split('/')[0]}", runs[0], runs[1], pairs,
                          same))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("rev", nargs="?", help="the base revision (git)")
    ap.add_argument("--base-path", type=Path, help="an existing checkout as the base instead")
    ap.add_argument("--jobs", default="scans,stack,classify",
                    help=f"comma-separated, of {', '.join(JOBS)}")
    ap.add_argument("--models", default="",
                    help="scans: only the models whose spec path contains one of these")
    ap.add_argument("--pairs", type=int, default=4, help="alternating runs per job")
    args = ap.parse_args(argv)
    jobs = [j.strip() for j in args.jobs.split(",") if j.strip()]
    bad = [j for j in jobs if j not in JOBS]
    if bad or (args.rev is None) == (args.base_path is None) or args.pairs < 1:
        ap.error(f"give REV or --base-path, --pairs >= 1, jobs of {', '.join(JOBS)}"
                 + (f" (not {', '.join(bad)})" if bad else ""))
    with contextlib.ExitStack() as stack:
        path = args.base_path or stack.enter_context(worktree(args.rev))
        A = load_base(path.resolve())
        print(f"A = {args.rev or path}, B = this tree ({ROOT}); {args.pairs} pairs, CPU time")
        models = [m for m in args.models.split(",") if m]
        if "scans" in jobs:
            job_scans(A, args.pairs, models)
        if "stack" in jobs:
            job_stack(A, args.pairs)
        if "classify" in jobs:
            job_classify(A, args.pairs)
        for job in HELD:
            if job in jobs:
                job_held(A, args.pairs, job)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
