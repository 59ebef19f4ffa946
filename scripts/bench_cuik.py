#!/usr/bin/env python3
"""Benchmark against CuikSuite (issue #13): each of its jobs and closedchain's as whole
processes, on the same mechanisms.

    python scripts/bench_cuik.py [--runs N] [--cuik-bin DIR --cuik-jobs DIR]

closedchain's side runs anywhere: the whole ``closedchain scan`` of each mechanism (with
its pictures and ``--no-plots``), wall and CPU seconds, min / median / max of ``--runs``
after one unmeasured run, and what the scan found. One scan answers every job of a
mechanism at once: its C-space (traced), its singular sets of every type and its aspects.

CuikSuite's side (``--cuik-bin``: CuikSuite 3.1's ``bin`` folder; ``--cuik-jobs``: a folder
with one subfolder of input files a job, named as in :data:`CUIK_JOBS`) runs each job's
command chain in a fresh copy of its folder, alternating with closedchain's runs, with
glibc's malloc tuned (:data:`CUIK_MALLOC`; ``--cuik-malloc plain``: glibc's defaults, under
which its four-bar and five-bar runs spend about as long in the kernel as in the solver:
0.98 s of user and 1.18 s of system CPU for the four-bar) and one OpenMP
thread, and prints its user and system CPU seconds too. The inputs are CuikSuite's
own examples (GPLv3; not shipped here):

* ``four_bar``: ``examples/FourBars`` (``FourBars.world``, ``FourBars.param``; all links
  1.25): the whole C-space.
* ``five_bar_type2``, ``five_bar_type1_left``, ``five_bar_type1_right``: the output of
  ``cuikequations FiveBars`` (``examples/FiveBars``, all links 1.25, ``REPRESENTATION =
  LINKS`` added to its ``.param``) with one equation appended to ``[SYSTEM EQS]``: the
  distal links collinear (``link3_u_x*link4_u_z-link3_u_z*link4_u_x = 0``), or a leg's two
  links (``link2``/``link3``, ``link4``/``link5``) -- the way CuikSuite's own sticky-bot
  example states its singular set. The three sets are the five-bar's singular curves.
* ``sticky_bot``: ``examples/FiveBars/FiveBars_sing.cuik`` with ``FiveBars.param``: the
  sticky-bot five-bar's Type II set (base 6.3, legs 4.3 / 10 and 10 / 10.6).
* ``three_rpr``: ``examples/SingFree/3RPR_sing.cuik`` and ``.param``: the 3-RPR of
  Innocenti and Parenti-Castelli with leg 1 held at 14.98, its Type II locus.
* ``five_bar_cspace``: ``examples/FiveBars`` as above (SIGMA 0.05): the five-bar's whole
  C-space (about 100,000 boxes; 1.5-3.5 min a run).

closedchain's mechanisms are the same, in metres (CuikSuite's lengths ÷ 10 for the
sticky-bot and the 3-RPR): the shipped rhombus four-bar and 3-RPR (``--hold p1=1.498``),
and the five-bars written here from the shipped five-bar's spec.

The two answers differ in kind: CuikSuite's is a cover by boxes no wider than its SIGMA,
which an interval method proves contains every solution; closedchain's is a traced and
refined set, not proved complete (a branch no seed reached would be missed), with its
C-space and every type of singularity in one run.

2026-12-24, 2-core AMD EPYC VM, one core each; CuikSuite built Release (-O3) from
Logan-Shi/CuikSuite 0cef44b (3.1.0), its malloc tuned (plain glibc malloc in brackets), 5
runs of each job over two calls (08:00-08:30 UTC); closedchain's whole ``scan`` with its
pictures (``--no-plots`` in brackets), 4 runs; the ratio paired, 2 alternating pairs:

* four-bar, all links 1.25, its C-space: CuikSuite 0.86-1.02 s (2.04-2.06 s); closedchain
  0.29-0.30 s (0.25-0.27 s), with its singular points and branches: 3.6-3.7x faster.
* five-bar, all links 1.25, its three singular sets: CuikSuite 1.21-1.43 s each (2.6-2.9
  s); closedchain 0.46-0.48 s (0.42 s) for all three and its C-space: 2.7-3.2x a set.
* sticky-bot five-bar, its Type II set: CuikSuite 25.2-30.3 s (41.6-44.2 s); closedchain
  0.50-0.51 s (0.46-0.47 s): 52x.
* 3-RPR with leg 1 held, its Type II locus: CuikSuite 8.5-10.6 s (8.5-10.2 s); closedchain
  0.63-0.64 s (0.58-0.59 s): 17x.
* five-bar, all links 1.25, its C-space at SIGMA 0.05: CuikSuite 95.7 s (210.3 s), one run
  each (08:27-08:33 UTC, the same commands through the build's own timing script);
  closedchain's five-bar scan above traces it.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "scripts"))

from bench_scan import equal_links_five_bar, five_bar_variant  # noqa: E402
from bench_startup import spread, timed  # noqa: E402

#: CuikSuite's malloc tuning (glibc): no trimming of the heap, no mmap for its boxes.
CUIK_MALLOC = ("glibc.malloc.trim_threshold=134217728:glibc.malloc.top_pad=16777216:"
               "glibc.malloc.mmap_threshold=33554432")

#: Each job: CuikSuite's job folder, its command chain (run in a copy of that folder),
#: and the closedchain mechanism that answers it.
CUIK_JOBS = [
    ("four_bar", "cuikequations FourBars && cuik FourBars", "rhombus"),
    ("five_bar_type2", "cuik FiveBars_typeII", "five_bar_125"),
    ("five_bar_type1_left", "cuik FiveBars_typeI_leg1", "five_bar_125"),
    ("five_bar_type1_right", "cuik FiveBars_typeI_leg2", "five_bar_125"),
    ("sticky_bot", "cuik FiveBars_sing", "sticky_bot"),
    ("three_rpr", "cuik 3RPR_sing", "three_rpr"),
    ("five_bar_cspace", "cuikequations FiveBars && cuik FiveBars", "five_bar_125"),
]


def mechanisms(tmp: Path) -> dict[str, list[str]]:
    """closedchain's ``scan`` arguments for each mechanism of :data:`CUIK_JOBS`."""
    return {
        "rhombus": [str(ROOT / "models/four_bar/rhombus.toml")],
        "five_bar_125": [str(equal_links_five_bar(tmp))],
        "sticky_bot": [str(five_bar_variant(tmp, "five_bar_sticky", 0.43, 1.0, 1.06, 1.0,
                                            0.63))],
        "three_rpr": [str(ROOT / "models/three_rpr/three_rpr.toml"), "--hold", "p1=1.498"],
    }


def found(out: Path) -> str:
    """What a scan found, from its scan.json: C-space samples, singular points and branches
    per type."""
    data = json.loads((out / "scan.json").read_text())
    counts = ", ".join(f"{t} {c['points']} points {c['branches']} branches"
                       for t, c in data["counts"].items())
    return f"{data['cover']['configurations']} C-space samples; {counts}"


def cuik_run(bin_dir: Path, jobs_dir: Path, job: str, chain: str, tmp: Path, tuned: bool
             ) -> tuple[float, float, float]:
    """One run of CuikSuite's job ``job`` in a fresh copy of its folder (cuik resumes from
    a leftover ``.state`` file and keeps its ``.sol``: neither may be there): wall, user and
    system seconds."""
    run = tmp / "cuik_run"
    shutil.rmtree(run, ignore_errors=True)
    shutil.copytree(jobs_dir / job, run,
                    ignore=shutil.ignore_patterns("*.sol", "*.state", "*.log"))
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    if tuned:
        env["GLIBC_TUNABLES"] = CUIK_MALLOC
    steps = " && ".join(f"{bin_dir}/{s.strip()}" for s in chain.split("&&"))
    return timed(["bash", "-c", steps], env, run)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--cuik-bin", type=Path, help="CuikSuite's bin folder")
    ap.add_argument("--cuik-jobs", type=Path, help="a folder of CuikSuite job folders")
    ap.add_argument("--cuik-malloc", choices=["tuned", "plain"], default="tuned",
                    help="CuikSuite's malloc: tuned (CUIK_MALLOC) or glibc's defaults")
    args = ap.parse_args()
    if (args.cuik_bin is None) != (args.cuik_jobs is None):
        ap.error("--cuik-bin and --cuik-jobs go together")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t)
        mechs = mechanisms(tmp)
        cc = [sys.executable, "-m", "closedchain.cli", "scan"]
        for name, argv in mechs.items():
            out = tmp / f"scan-{name}"
            for flags in ([], ["--no-plots"]):
                cmd = [*cc, *argv, "--quiet", "--out", str(out), *flags]
                timed(cmd, env, tmp)  # the bytecode caches, as installed
                runs = [timed(cmd, env, tmp) for _ in range(args.runs)]
                what = " ".join(flags) or "with pictures"
                print(f"closedchain scan {name} ({what}): wall {spread([r[0] for r in runs])}"
                      f" s, CPU {spread([r[1] + r[2] for r in runs])} s (min / median / max,"
                      f" {args.runs} runs)", flush=True)
            print(f"  found: {found(out)}", flush=True)
        if args.cuik_bin is None:
            return 0
        for job, chain, mech in CUIK_JOBS:
            if not (args.cuik_jobs / job).is_dir():
                print(f"CuikSuite {job}: no folder {args.cuik_jobs / job}, skipped")
                continue
            cuik, ours = [], []
            cmd = [*cc, *mechs[mech], "--quiet", "--out", str(tmp / "pair")]
            for _ in range(max(1, args.runs // 2)):
                cuik.append(cuik_run(args.cuik_bin, args.cuik_jobs, job, chain, tmp,
                                     args.cuik_malloc == "tuned"))
                ours.append(timed(cmd, env, tmp))
            ratios = sorted(c[0] / o[0] for c, o in zip(cuik, ours, strict=True))
            print(f"CuikSuite {job} ({args.cuik_malloc} malloc): wall "
                  f"{spread([r[0] for r in cuik])} s (user {spread([r[1] for r in cuik])}, "
                  f"system {spread([r[2] for r in cuik])} s); closedchain scan {mech}: "
                  f"{spread([r[0] for r in ours])} s; CuikSuite / closedchain "
                  f"{statistics.median(ratios):.1f}x ({ratios[0]:.1f}-{ratios[-1]:.1f}x)",
                  flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
