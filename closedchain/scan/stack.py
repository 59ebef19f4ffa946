"""Stacks of slices (``scan --slices NAME=LO:HI:N``): the same holds plus one more
coordinate stepped over N values, the records kept in order.

Each slice is scanned as on its own, and the slices of a process advance in lock-step
(:mod:`closedchain.lockstep`): their covers, seeds and singular curves are traced as one
batch, so the tracer's fixed cost per step is paid once, not once a slice. With
``workers`` the slices are shared out among processes (every ``workers``-th slice to one),
each advancing its share in lock-step.

A slice that cannot be scanned (its value out of reach, say) is recorded with its error;
the others go on. The stack's ``free_radius`` is the smallest over its slices: the radius
of the largest singularity-free cylinder around the nominal pose along the stack; its
``mode_free_radius`` likewise, in the nominal's mode (:mod:`closedchain.scan.zones`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..classify import DEFAULT_TOL
from ..exceptions import ClosedChainError, ConfigurationError
from ..mechanism import Mechanism
from ..processes import allowed_cores, counting, tick
from ..progress import follow, progress_bar
from .results import ScanResult


@dataclass(frozen=True)
class SliceAxis:
    """``NAME=LO:HI:N``: N values of NAME from LO to HI [m or rad]."""

    name: str
    lo: float
    hi: float
    n: int

    def values(self) -> list[float]:
        """The slice values, in order."""
        return np.linspace(self.lo, self.hi, self.n).tolist() if self.n > 1 else [self.lo]


def parse_slices(text: str, option: str = "--slices") -> SliceAxis:
    """Parse ``NAME=LO:HI:N``.

    Raises:
        ConfigurationError: Malformed, not finite, LO > HI or N < 1.
    """
    where = f"{option} {text}"
    name, sep, rest = text.partition("=")
    parts = rest.split(":")
    if not sep or not name.strip() or len(parts) != 3:
        raise ConfigurationError(where, "expected NAME=LO:HI:N, e.g. yaw=-0.5:0.5:21")
    try:
        lo, hi, n = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise ConfigurationError(where, "LO and HI must be numbers and N a whole number"
                                 ) from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ConfigurationError(where, "LO and HI must be finite")
    if lo > hi:
        raise ConfigurationError(where, f"LO {lo:g} > HI {hi:g}")
    if n < 1:
        raise ConfigurationError(where, f"N must be at least 1, got {n}")
    return SliceAxis(name.strip(), lo, hi, n)


def smallest(slices: Iterable[ScanResult | str], key: str) -> float | None:
    """The smallest ``key`` (``free_radius``, ``mode_free_radius``) [m] over the scanned
    slices that have one; ``None`` if none has."""
    r = [getattr(s, key) for s in slices
         if isinstance(s, ScanResult) and getattr(s, key) is not None]
    return min(r) if r else None


@dataclass(frozen=True)
class SliceStack:
    """The slices of a stack, in order.

    Attributes:
        axis: The stepped coordinate.
        slices: Per value: the slice's scan, or the error that stopped it (a string).
    """

    axis: SliceAxis
    slices: tuple[ScanResult | str, ...]

    @property
    def free_radius(self) -> float | None:
        """The smallest free radius over the slices that have one [m]."""
        return smallest(self.slices, "free_radius")

    @property
    def mode_free_radius(self) -> float | None:
        """The smallest free radius in the nominal's mode over the slices that have one
        [m]."""
        return smallest(self.slices, "mode_free_radius")

    def to_json(self, mech: Mechanism) -> dict[str, Any]:
        """The stack's ``scan.json``: the mechanism, the axis and the per-slice records."""
        recs: list[dict[str, Any]] = []
        for v, s in zip(self.axis.values(), self.slices, strict=True):
            if isinstance(s, ScanResult):
                recs.append(s.to_json(mech))
            else:
                recs.append({"slice": {self.axis.name: v}, "error": s})
        return {"mechanism": mech.name, "joints": mech.joint_names,
                "slices_along": {"name": self.axis.name, "lo": self.axis.lo,
                                 "hi": self.axis.hi, "n": self.axis.n},
                "free_radius": self.free_radius, "mode_free_radius": self.mode_free_radius,
                "slices": recs}


_MECH: dict[str, Mechanism] = {}
#: Per process: the generic ranks of each loaded mechanism, by (spec, tol, seed) -- every
#: slice of a stack shares them (its parameters never change here).
_GENERIC: dict[tuple[str, float, int], Any] = {}


def _scan_one(spec: str, holds: Sequence[str], options: dict[str, Any]
              ) -> dict[str, Any] | str:
    """Scan one slice in a worker (the mechanism loaded once per process); the JSON record,
    or the error message."""
    from ..classify import generic_ranks
    from ..holds import parse_holds
    from ..mechanism import load
    from .run import scan

    mech = _MECH.get(spec)
    if mech is None:
        mech = _MECH[spec] = load(spec)
    try:
        hold = parse_holds(holds, mech)
        key = (spec, options["tol"], options["seed"])  # one mechanism, one measurement
        generic = _GENERIC.get(key)
        if generic is None or generic.stamp != mech.stamp:
            generic = _GENERIC[key] = generic_ranks(mech, tol=options["tol"],
                                                    seed=options["seed"])
        return scan(mech, generic, hold=hold, **options).to_json(mech)
    except ClosedChainError as exc:
        return str(exc)
    finally:
        tick()  # (the caller's progress: a slice done, scanned or not)


def _scan_many(spec: str, jobs: Sequence[Sequence[str]], options: dict[str, Any],
               on_call: Callable[[str, int, float], None] | None = None
               ) -> list[dict[str, Any] | str]:
    """:func:`_scan_one` of every job, advanced in lock-step (:mod:`closedchain.lockstep`:
    the slices' curves traced together; ``on_call`` as there)."""
    from .. import lockstep

    return lockstep.run([lambda j=j: _scan_one(spec, j, options) for j in jobs],
                        on_call=on_call)


def shares(n: int, workers: int) -> list[list[int]]:
    """The slices (by index) each of ``workers`` processes scans: every ``workers``-th one,
    so that each share spans the stepped range (no share holds only its dear end)."""
    return [list(range(w, n, workers)) for w in range(workers)]


def slice_options(*, resolution: int | None = None, seed: int = 0, limits: bool = True,
                  tol: float = DEFAULT_TOL) -> dict[str, Any]:
    """The options each slice of a stack is scanned with (:func:`scan_stack`'s, as its
    workers get them; the defaults are its defaults)."""
    return {"resolution": resolution, "seed": seed, "limits": limits, "tol": tol}


def scan_stack(mech: Mechanism, spec: str | Path, hold: Sequence[str], axis: SliceAxis, *,
               workers: int | None = None, resolution: int | None = None, seed: int = 0,
               limits: bool = True, tol: float = DEFAULT_TOL,
               on_call: Callable[[str, int, float], None] | None = None,
               progress: bool = False) -> SliceStack:
    """Scan N slices: ``hold`` plus ``axis.name`` at each of ``axis.values()``.

    Args:
        mech: The mechanism (as loaded here: results are read back onto it).
        spec: Its spec file (each worker loads it once).
        hold: The other holds, as ``NAME=VALUE`` texts.
        axis: The stepped coordinate.
        workers: Processes (default: one a core this process may use; 1 runs here).
        resolution: Scan resolution per slice.
        seed: Random seed of every slice.
        limits: Respect the joint limits.
        tol: Relative singular-value tolerance.
        on_call: With one worker, told of each lock-step merged call
            (:func:`closedchain.lockstep.run`).
        progress: A progress bar of the slices done, on a terminal (the slices of a
            lock-step share finish close together, so it moves in steps; its clock runs).

    Raises:
        ConfigurationError: ``axis.name`` is also in ``hold``.
    """
    if any(t.partition("=")[0].strip() == axis.name for t in hold):
        raise ConfigurationError(f"--slices {axis.name}", f"{axis.name!r} is also held with "
                                                          "--hold")
    spec = str(Path(spec).resolve())
    options = slice_options(resolution=resolution, seed=seed, limits=limits, tol=tol)
    jobs = [[*hold, f"{axis.name}={v!r}"] for v in axis.values()]
    workers = min(workers or len(allowed_cores()), len(jobs))
    bar = progress_bar(len(jobs), "scan: slices of the stack", "slice", quiet=not progress)
    counter = None
    if bar is not None:  # the slices done, here or in the pool's workers
        import multiprocessing

        counter = multiprocessing.Value("i", 0)
    if workers <= 1:
        with follow(bar, counter), counting(counter):
            out = _scan_many(spec, jobs, options, on_call)
    else:  # each worker advances its share of the slices in lock-step
        from ..pool import LocalPool

        split = shares(len(jobs), workers)
        with follow(bar, counter), LocalPool(workers, counter=counter) as pool:
            try:
                parts = list(pool.map(_scan_many, [spec] * workers,
                                      [[jobs[i] for i in idx] for idx in split],
                                      [options] * workers))
            except KeyboardInterrupt:
                pool.stop()
                raise
        got = {i: o for idx, part in zip(split, parts, strict=True)
               for i, o in zip(idx, part, strict=True)}
        out = [got[i] for i in range(len(jobs))]
    return SliceStack(axis, tuple(ScanResult.from_json(o, mech) if isinstance(o, dict) else o
                                  for o in out))


#: Slices of an automatic stack (``scan`` of a mobility ≥ 3 robot without ``--hold``).
AUTO_SLICES = 5


@dataclass(frozen=True)
class StackPlan:
    """The slices ``scan`` chooses for a mobility ≥ 3 robot: holds and the stepped axis, or
    why it cannot (then it samples)."""

    hold: tuple[str, ...]
    axis: SliceAxis | None
    reason: str


def default_stack(mech: Mechanism, mobility: int, *, samples: int = 40, seed: int = 0,
                  n: int = AUTO_SLICES, limits: bool = True) -> StackPlan:
    """Slices for a robot of mobility ≥ 3, as the field reads them (Merlet 2006).

    Mobility 3: slices of the output that is not a position (a planar robot's yaw), or of
    z for a translational robot (a Delta); mobility > 3: the orientation held at the
    nominal pose, x–y free, slices of z. The stepped coordinate spans the range the
    nominal's mode reaches along it from the nominal pose (:func:`closedchain.scan.zones.
    mode_range`: up to the first singularity, rim or joint limit, with ``limits``; 5 % in
    from each end), so that every slice holds the robot in use; where that cannot be
    followed (no assembled, regular nominal pose), 5 % to 95 % of its values over
    ``samples`` assembled random configurations.
    """
    from ..assembly import assemble, assemble_nominal
    from ..classify import generic_ranks
    from ..holds import OUTPUT_POSE, POSE_COORDINATES, ee_poses, parse_holds, slice_mobility
    from .cover import JointLimits
    from .zones import mode_range

    outs = mech.outputs
    if mech.ee_frame_id is None or not outs:
        return StackPlan((), None, "no [end_effector] to slice along")
    rot = [OUTPUT_POSE[o] for o in outs if o.startswith("r")]
    if mobility == 3:
        if rot:
            axis, held = rot[0], list[str]()
        elif "z" in outs:
            axis, held = "z", []
        else:
            return StackPlan((), None, "no orientation output and no z to slice along")
    else:
        if len(rot) < 3 or "z" not in outs:
            return StackPlan((), None, "slices need the outputs z, rx, ry, rz")
        axis, held = "z", ["roll", "pitch", "yaw"]
    nominal = ee_poses(mech, assemble_nominal(mech).q)[0]
    coords = POSE_COORDINATES
    hold = tuple(f"{c}={round(float(nominal[coords.index(c)]), 10)!r}" for c in held)
    generic = generic_ranks(mech, seed=seed)
    ms = slice_mobility(mech, generic, parse_holds([*hold, f"{axis}=0"], mech), seed=seed)
    if ms not in (1, 2):
        return StackPlan((), None, f"holding {', '.join([*held, axis])} leaves slice mobility "
                                   f"{ms}; give --hold / --slices")
    tail = f", {', '.join(held)} held at the nominal pose" if held else ""
    span = mode_range(mech, generic, parse_holds(hold, mech), axis,
                      JointLimits(mech) if limits else None)
    if span is not None and span[1] - span[0] > 1e-6:
        pad = 0.05 * (span[1] - span[0])
        return StackPlan(hold, SliceAxis(axis, round(span[0] + pad, 4),
                                         round(span[1] - pad, 4), n),
                         f"mobility {mobility}: {n} slices along {axis} over the range the "
                         f"nominal's mode reaches{tail}")
    rng = np.random.default_rng(seed)
    k = POSE_COORDINATES.index(axis)
    vals = [ee_poses(mech, r.q)[0, k] for r in (assemble(mech, g)
                                         for g in mech.random_configurations(rng, samples))
            if r.is_closed()]
    if len(vals) < 3:
        return StackPlan((), None, "too few assembled samples to find the range of " + axis)
    lo, hi = (float(x) for x in np.quantile(vals, [0.05, 0.95]))
    return StackPlan(hold, SliceAxis(axis, round(lo, 4), round(hi, 4), n),
                     f"mobility {mobility}: {n} slices along {axis} over its reachable range"
                     + tail)
