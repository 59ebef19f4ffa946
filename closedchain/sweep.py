"""Design sweeps: vary a mechanism's dimensions, scan each design, rank them.

Execution: a local process pool by default (``workers``, default the number of cores), or
Dask (``scheduler="tcp://host:port"`` or ``"local-cluster"``; ``pip install
closedchain[distributed]``). Designs go to the workers in batches of up to :data:`BATCH`,
and a worker advances a batch's designs in lock-step (:mod:`closedchain.lockstep`: their
curves and assemblies run as one batch, each design's record what it gives alone). Each
worker process loads the mechanism once per design of a batch and changes its Pinocchio
placements per design (no URDF re-parse).

Nothing is lost: every finished design is appended to ``DIR/sweep.sqlite`` at once (SQLite:
in the standard library, one transaction per row, readable while the sweep runs, and rows
are looked up by design for resuming -- a Parquet file would need rewriting to append). An
interrupted sweep loses at most the batches in flight; running the same command again skips
the stored ones. A design that fails is stored with its error and the sweep goes on. A
store made by a different sweep is refused, never mixed.

Nothing is left behind either: the local pool's workers exit when the sweep's process dies,
whatever killed it (SIGKILL included): each worker asks the kernel for a parent-death signal
(Linux ``prctl(PR_SET_PDEATHSIG)``) and also watches its parent's pid from a thread (every
other system, and a parent that died before the worker asked).
"""

from __future__ import annotations

import gc
import hashlib
import itertools
import json
import math
import sqlite3
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import FIRST_COMPLETED, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .exceptions import ClosedChainError, OutputError, ParameterError, SweepError
from .metrics import versions as metric_versions
from .processes import allowed_cores
from .progress import progress_bar
from .spec import MechanismSpec, load_spec

STORE = "sweep.sqlite"


@dataclass(frozen=True)
class Range:
    """A swept parameter: ``n`` values from ``lo`` to ``hi`` [m]."""

    name: str
    lo: float
    hi: float
    n: int

    def values(self) -> np.ndarray:
        return np.linspace(self.lo, self.hi, self.n)


def parse_param(text: str) -> Range:
    """Parse ``NAME=LO:HI:N`` (or ``NAME=VALUE``).

    Raises:
        ParameterError: Malformed.
    """
    name, sep, rest = text.partition("=")
    name = name.strip()
    if not sep or not name:
        raise ParameterError(text, "expected NAME=LO:HI:N (e.g. L2=0.5:1.5:21)")
    parts = rest.split(":")
    try:
        if len(parts) == 1:
            v = float(parts[0])
            return Range(name, v, v, 1)
        if len(parts) != 3:
            raise ValueError
        lo, hi, n = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise ParameterError(name, f"expected LO:HI:N with numbers and a whole N, got "
                                   f"{rest!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or n < 1:
        raise ParameterError(name, f"need finite bounds and N >= 1, got {rest!r}")
    if lo > hi:
        raise ParameterError(name, f"range {lo}:{hi} has min > max")
    return Range(name, lo, hi, n)


def check_ranges(spec: MechanismSpec, ranges: Sequence[Range]) -> None:
    """Refuse unknown parameters and ranges outside the spec's min/max."""
    known = {p.name: p for p in spec.parameters}
    for r in ranges:
        if r.name not in known:
            listed = ", ".join(known) or "(none: add a [parameters] table)"
            raise ParameterError(r.name, f"not a parameter of {spec.source}; parameters: "
                                         f"{listed}")
        p = known[r.name]
        if (p.min is not None and r.lo < p.min) or (p.max is not None and r.hi > p.max):
            raise ParameterError(r.name, f"range {r.lo}:{r.hi} is outside the spec's bounds "
                                         f"[{p.min}, {p.max}]")
    if len({r.name for r in ranges}) != len(ranges):
        raise ParameterError(ranges[0].name, "a parameter is given twice")


def grid(ranges: Sequence[Range]) -> list[dict[str, float]]:
    """Every combination (Cartesian product), in order."""
    return [dict(zip([r.name for r in ranges], map(float, vals), strict=True))
            for vals in itertools.product(*[r.values() for r in ranges])]


def random_designs(ranges: Sequence[Range], n: int, seed: int) -> list[dict[str, float]]:
    """``n`` designs drawn uniformly in the ranges."""
    rng = np.random.default_rng(seed)
    return [{r.name: float(rng.uniform(r.lo, r.hi)) for r in ranges} for _ in range(n)]


def design_key(params: dict[str, float]) -> str:
    """Canonical key of a design (exact float values)."""
    return json.dumps({k: float(params[k]).hex() for k in sorted(params)}, sort_keys=True)


# ---------------------------------------------------------------------------- store
class Store:
    """The SQLite results store of one sweep."""

    def __init__(self, folder: Path, signature: dict[str, Any] | None) -> None:
        self.path = folder / STORE
        try:
            folder.mkdir(parents=True, exist_ok=True)
            self.db = sqlite3.connect(self.path, timeout=30)
        except (OSError, sqlite3.Error) as exc:
            raise OutputError(str(folder), f"cannot hold the results store: {exc}") from None
        with self.db:
            self.db.execute("PRAGMA journal_mode=WAL")
            self.db.execute("CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT)")
            self.db.execute(
                "CREATE TABLE IF NOT EXISTS designs (key TEXT PRIMARY KEY, seq INTEGER, "
                "params TEXT, status TEXT, error TEXT, metrics TEXT, seconds REAL)")
        if signature is not None:
            row = self.db.execute("SELECT value FROM meta WHERE key='signature'").fetchone()
            text = json.dumps(signature, sort_keys=True)
            if row is None:
                with self.db:
                    self.db.execute("INSERT INTO meta VALUES ('signature', ?)", (text,))
            elif row[0] != text:
                old = json.loads(row[0])
                diff = sorted(k for k in set(old) | set(signature)
                              if old.get(k) != signature.get(k))
                raise SweepError(f"{folder}: holds the store of a different sweep (differs in "
                                 f"{', '.join(diff)}); use another --out, or delete {self.path}")

    def done(self) -> set[str]:
        return {r[0] for r in self.db.execute("SELECT key FROM designs")}

    def add(self, rec: dict[str, Any]) -> None:
        with self.db:  # one transaction per design: on disk when this returns
            self.db.execute("INSERT OR IGNORE INTO designs VALUES (?, ?, ?, ?, ?, ?, ?)", (
                rec["key"], rec["seq"], json.dumps(rec["params"]), rec["status"], rec["error"],
                json.dumps(rec["metrics"], allow_nan=False), rec["seconds"]))

    def records(self) -> list[dict[str, Any]]:
        rows = self.db.execute(
            "SELECT params, status, error, metrics, seq FROM designs ORDER BY seq")
        return [{"params": json.loads(p), "status": s, "error": e, "metrics": json.loads(m)}
                for p, s, e, m, _ in rows]

    def close(self) -> None:
        self.db.close()


def read_results(folder: str | Path) -> list[dict[str, Any]]:
    """The records of a sweep: ``{"params", "status", "error", "metrics"}`` per design.

    Raises:
        SweepError: No store in the folder.
    """
    folder = Path(folder)
    if not (folder / STORE).is_file():
        raise SweepError(f"{folder}: no sweep results here (no {STORE})")
    store = Store(folder, None)
    try:
        return store.records()
    finally:
        store.close()


# ---------------------------------------------------------------------------- evaluation
#: Per process and spec: one loaded mechanism per design of a batch (each changes only its
#: placements from design to design).
_CACHE: dict[str, list[Any]] = {}
#: Designs a worker advances together in lock-step (one task).
BATCH = 16


def evaluate_design(spec_path: str, params: dict[str, float], options: dict[str, Any],
                    metric_fn: Callable | None = None) -> dict[str, Any]:
    """Scan one design and compute its metrics (see :func:`evaluate_designs`)."""
    return evaluate_designs(spec_path, [params], options, metric_fn)[0]


def evaluate_designs(spec_path: str, designs: Sequence[dict[str, float]],
                     options: dict[str, Any], metric_fn: Callable | None = None
                     ) -> list[dict[str, Any]]:
    """Scan designs and compute their metrics (runs in a worker), advanced in lock-step
    (:mod:`closedchain.lockstep`: the designs' curves traced as one batch); each record is
    what the design gives alone. Each design has a mechanism of its own, loaded once per
    process and only its placements changed; a record's ``seconds`` is its share of the
    batch's wall time."""
    from . import lockstep
    from .mechanism import load

    t0 = time.perf_counter()
    mechs = _CACHE.setdefault(spec_path, [])
    while len(mechs) < len(designs):
        mechs.append(load(spec_path))
    if len(designs) == 1:
        recs = [_evaluate(mechs[0], designs[0], options, metric_fn)]
    else:
        recs = lockstep.run([lambda m=m, p=p: _evaluate(m, p, options, metric_fn)
                             for m, p in zip(mechs, designs, strict=False)])
    share = (time.perf_counter() - t0) / max(1, len(designs))
    return [{**r, "seconds": share} for r in recs]


def _evaluate(mech: Any, params: dict[str, float], options: dict[str, Any],
              metric_fn: Callable | None) -> dict[str, Any]:
    """One design's record, scanned on ``mech`` (its parameters set here)."""
    from .classify import generic_ranks
    from .holds import parse_holds
    from .metrics import design_metrics
    from .scan import scan

    rec: dict[str, Any] = {"params": params, "status": "ok", "error": None, "metrics": {}}
    try:
        defaults = {p.name: p.default for p in mech.spec.parameters}
        mech.set_parameters({**defaults, **params})
        generic = generic_ranks(mech, seed=options["seed"])
        holds = list(options.get("hold", ()))
        slices = options.get("slices")
        if slices is None:
            result = scan(mech, generic, resolution=options.get("resolution"),
                          seed=options["seed"], hold=parse_holds(holds, mech),
                          limits=options.get("limits", True))
            rec["metrics"] = design_metrics(mech, generic, result)
        else:
            result, rec["metrics"] = _worst_slice(mech, generic, holds, slices, options)
        if metric_fn is not None:
            rec["metrics"].update(metric_fn(mech, result))
    except ClosedChainError as exc:
        rec.update(status="failed", error=str(exc))
        rec["metrics"] = {"assembles": "cannot be assembled" not in str(exc)}
    except Exception as exc:  # a crashed design is stored, the sweep goes on
        rec.update(status="failed", error=f"{type(exc).__name__}: {exc}")
    rec["metrics"] = _clean(rec["metrics"])
    return rec


def _worst_slice(mech: Any, generic: Any, holds: list[str], slices: dict[str, Any],
                 options: dict[str, Any]) -> tuple[Any, dict[str, Any]]:
    """Scan a design on each slice of a stack (``sweep --slices``), one after the other in
    this worker; the design's record is its worst slice's.

    The worst slice is the one with the smallest ``free_radius`` [m] (as ``scan --slices``'
    stack free radius: slices without an actuator singularity, hence without a radius, and
    slices that cannot be scanned are passed over), or the first scanned slice if none has
    a radius. Its metrics are the record's, plus ``worst_slice`` (the stepped coordinate's
    value there [m or rad]) and ``slices_failed`` (how many slices could not be scanned);
    ``mode_free_radius`` is the smallest over the slices too (it may be another slice's).

    Raises:
        ClosedChainError: No slice could be scanned (the first slice's error).
    """
    from .holds import parse_holds
    from .metrics import design_metrics
    from .scan import scan
    from .scan.stack import SliceAxis, smallest

    axis = SliceAxis(slices["name"], slices["lo"], slices["hi"], slices["n"])
    scanned: list[tuple[float, Any]] = []
    first_error: ClosedChainError | None = None
    for v in axis.values():
        try:
            r = scan(mech, generic, resolution=options.get("resolution"), seed=options["seed"],
                     hold=parse_holds([*holds, f"{axis.name}={v!r}"], mech),
                     limits=options.get("limits", True))
        except ClosedChainError as exc:
            first_error = first_error or exc
            continue
        scanned.append((v, r))
    if not scanned:
        assert first_error is not None
        raise first_error
    radii = [(r.free_radius, i) for i, (_, r) in enumerate(scanned) if r.free_radius is not None]
    v, worst = scanned[min(radii)[1] if radii else 0]
    metrics = design_metrics(mech, generic, worst)
    metrics.update(worst_slice=v, slices_failed=axis.n - len(scanned))
    # the stack's, as free_radius
    metrics["mode_free_radius"] = smallest((r for _, r in scanned), "mode_free_radius")
    return worst, metrics


def _clean(m: dict[str, Any]) -> dict[str, Any]:
    return {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
            for k, v in m.items()}


# ---------------------------------------------------------------------------- runners
def batches(todo: Sequence[tuple[int, dict[str, float]]], workers: int,
            size: int = BATCH) -> list[list[tuple[int, dict[str, float]]]]:
    """The designs to run, in batches of at most ``size``, and, where there are fewer
    designs, at least four batches and two a worker (progress, and what an interruption
    loses, stay fine-grained: a batch's records are stored when it finishes; a batch's
    designs advance in lock-step, so one or two workers get batches of the same size and
    two workers do the work of one in half the time)."""
    n = max(1, min(size, math.ceil(len(todo) / max(4, 2 * max(1, workers)))))
    return [list(todo[k:k + n]) for k in range(0, len(todo), n)]


def _fill(pool, queue: list, in_flight: dict, attempts: dict[int, int], workers: int,
          args: tuple) -> None:
    """Submit queued batches: up to ``workers`` at once, a suspect (a design that was running
    when the pool broke, in a batch of its own) alone."""
    while queue:
        batch = queue[0]
        if any(attempts.get(j) for b in in_flight.values() for j, _ in b):
            break  # a suspect is running: it runs alone
        if any(attempts.get(i) for i, _ in batch) and in_flight:
            break  # a suspect waits for an idle pool
        if len(in_flight) >= workers:
            break
        queue.pop(0)
        in_flight[pool.submit(evaluate_designs, args[0], [p for _, p in batch], args[1],
                              args[2])] = batch


def _run_local(todo, spec, options, metric_fn, workers, on_result) -> None:
    """Run designs on a process pool, in batches (:func:`batches`, each advanced in
    lock-step by its worker) with at most ``workers`` in flight.

    When a worker dies the pool breaks and every running design fails with it; queued designs
    were not running and are never blamed. The running ones become suspects and are retried
    one at a time in a new pool, so a second death names its design unambiguously: it is
    stored as failed, the others run normally."""
    from .pool import LocalPool

    attempts: dict[int, int] = {}
    queue = batches(todo, workers)
    while queue:
        with LocalPool(workers) as pool:
            in_flight: dict[Any, list[tuple[int, dict[str, float]]]] = {}

            broken = False
            args = (spec, options, metric_fn)
            try:
                _fill(pool, queue, in_flight, attempts, workers, args)
                while in_flight and not broken:
                    done, _ = wait(set(in_flight), return_when=FIRST_COMPLETED)
                    for f in done:
                        batch = in_flight.pop(f)
                        try:
                            recs = f.result()
                        except BrokenProcessPool:
                            broken = True
                            in_flight[f] = batch  # handled with the others below
                            continue
                        for (i, _), rec in zip(batch, recs, strict=True):
                            on_result(i, rec)
                    if not broken:
                        _fill(pool, queue, in_flight, attempts, workers, args)
            except KeyboardInterrupt:  # the running batches are not waited for
                pool.stop()
                raise
            if broken:
                retry = []
                for f, batch in in_flight.items():  # the batches that were running
                    try:  # one may have finished just before the break: keep its results
                        for (i, _), rec in zip(batch, f.result(), strict=True):
                            on_result(i, rec)
                        continue
                    except BrokenProcessPool:
                        pass
                    for i, p in batch:
                        attempts[i] = attempts.get(i, 0) + 1
                        if attempts[i] >= 2:
                            on_result(i, {"params": p, "status": "failed", "metrics": {},
                                          "error": "the worker process died on this design "
                                                   "twice", "seconds": 0.0})
                        else:
                            retry.append([(i, p)])
                queue = retry + queue
                print("closedchain: a worker process died; restarting the pool",
                      file=sys.stderr)


#: The HTTP server of a cluster sweep starts (Dask runs one even without a dashboard): on
#: the loopback interface, at a free port -- Dask's default, port 8787, clashes with any
#: other cluster on the machine (a warning, or with threads a cluster that fails to start).
DASHBOARD = "127.0.0.1:0"


def _client(scheduler: str, workers: int):
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise SweepError("Dask is not installed: pip install 'closedchain[distributed]'"
                         ) from None
    if scheduler == "local-cluster":
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=DASHBOARD)
        return Client(cluster), cluster
    try:  # a tls:// address takes its certificates from Dask's configuration
        return Client(scheduler, timeout="5s"), None
    except TypeError:  # Dask's way of saying that TLS has no certificates
        if not scheduler.startswith("tls://"):
            raise
        message = (
            f"--scheduler {scheduler}: no TLS certificates are configured for Dask; set "
            "distributed.comm.tls.ca-file, .client.cert and .client.key in Dask's "
            "configuration (e.g. the environment variables DASK_DISTRIBUTED__COMM__TLS__CA_FILE, "
            "DASK_DISTRIBUTED__COMM__TLS__CLIENT__CERT and "
            "DASK_DISTRIBUTED__COMM__TLS__CLIENT__KEY)")
    except (OSError, TimeoutError, ValueError) as exc:
        message = f"--scheduler {scheduler}: cannot reach the Dask scheduler ({exc})"
    # The half-made Client lives on in reference cycles through the exception's traceback.
    # Left to the garbage collector, its __del__ closes its event loop from whichever thread
    # the collector happens to run in, and can deadlock there against a later Dask loop's
    # start (the shared loop runner's lock). Collect it here, in this thread, now.
    gc.collect()
    raise SweepError(message)


def _run_dask(todo, spec, options, metric_fn, scheduler, workers, on_result) -> None:
    from dask.distributed import as_completed

    client, cluster = _client(scheduler, workers)
    try:
        futs = {client.submit(evaluate_designs, spec, [p for _, p in b], options, metric_fn,
                              pure=False): b for b in batches(todo, workers)}
        try:
            for f in as_completed(futs):
                batch = futs[f]
                try:
                    recs = f.result()
                except Exception as exc:  # e.g. a worker killed mid-batch
                    recs = [{"params": p, "status": "failed", "metrics": {}, "seconds": 0.0,
                             "error": f"{type(exc).__name__}: {exc}"} for _, p in batch]
                for (i, _), rec in zip(batch, recs, strict=True):
                    on_result(i, rec)
        except KeyboardInterrupt:
            client.cancel(list(futs))
            raise
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


# ---------------------------------------------------------------------------- API
@dataclass(frozen=True)
class SweepResult:
    """Records of a finished (or resumed) sweep and where they are."""

    folder: Path
    records: list[dict[str, Any]]
    metric: str
    new: int

    def ranked(self, n: int = 10) -> list[dict[str, Any]]:
        """The best ``n`` successful designs by the metric (largest first)."""
        ok = [r for r in self.records if r["status"] == "ok"
              and isinstance(r["metrics"].get(self.metric), int | float)]
        return sorted(ok, key=lambda r: -r["metrics"][self.metric])[:n]


def sweep(spec: str | Path, params: Sequence[Range] | None = None, *,
          designs: Iterable[dict[str, float]] | Callable[[], Iterable[dict[str, float]]]
          | None = None, samples: int | None = None, seed: int = 0,
          metric: str = "free_fraction", metric_fn: Callable | None = None,
          workers: int | None = None, scheduler: str | None = None, out: str | Path,
          resolution: int | None = None, progress: bool = True,
          hold: Sequence[str] = (), slices: str | None = None, limits: bool = True
          ) -> SweepResult:
    """Run a design sweep (see the module docstring).

    Args:
        spec: Mechanism spec with a ``[parameters]`` table.
        params: Swept ranges (grid, or ``samples`` random designs in them).
        designs: Instead of ranges: the designs themselves (dicts of parameter values), or a
            callable returning them.
        samples: Draw this many random designs in the ranges instead of the grid.
        seed: Seed of the random designs and of each design's scan.
        metric: Metric to rank by.
        metric_fn: Extra metrics: ``f(mechanism, scan_result) -> dict`` (must be picklable,
            i.e. a module-level function, for the local pool).
        workers: Processes (default: the number of cores).
        scheduler: ``None`` (local pool), ``"local-cluster"`` (on 127.0.0.1) or the address
            of a Dask scheduler you trust (``tcp://host:port``, or ``tls://host:port`` with
            the certificates in Dask's configuration): Dask unpickles what it is sent, so the
            scheduler and its workers can run code in this process and the other way round.
        out: Results folder.
        resolution: Scan resolution per design.
        progress: Show a progress bar (on a terminal).
        hold: ``NAME=VALUE`` holds: each design's scan is of that slice (``free_radius``
            then ranks designs by their singularity-free disk, ``mode_free_radius`` by that
            disk in the nominal's mode: :mod:`closedchain.scan.zones`).
        slices: ``NAME=LO:HI:N`` (as ``scan --slices``, besides ``hold``): each design is
            scanned on those N slices and its record is its worst slice's: ``free_radius``
            is the smallest over the slices [m] (the radius of the singularity-free
            cylinder around the nominal pose along the stack), and so is
            ``mode_free_radius``, with ``worst_slice`` the value of NAME there and
            ``slices_failed`` the slices that could not be scanned.
        limits: Scan each design within the URDF joint limits (as ``scan``).

    Raises:
        ConfigurationError: Bad ``hold`` or ``slices`` (one message, before any design runs).
        ParameterError: Bad ranges or designs.
        SweepError: ``out`` holds the store of a different sweep.
    """
    spec = str(Path(spec).resolve())
    spec_obj = load_spec(spec)
    if designs is not None:
        design_list = list(designs() if callable(designs) else designs)
        names = {p.name for p in spec_obj.parameters}
        for d in design_list:
            for k in d:
                if k not in names:
                    raise ParameterError(k, f"not a parameter of {spec}")
    else:
        params = list(params or [])
        check_ranges(spec_obj, params)
        design_list = random_designs(params, samples, seed) if samples else grid(params)
    if not design_list:
        raise ParameterError("designs", "no designs to run")
    axis = None
    if slices is not None:
        from .scan.stack import parse_slices

        axis = parse_slices(slices)
    if hold or axis is not None:  # bad holds are one clear error here, not one per design
        from .holds import parse_holds
        from .mechanism import load

        # as scan --slices: the stepped name is checked with the holds (unknown, held twice)
        parse_holds([*hold, *([f"{axis.name}={axis.lo!r}"] if axis else [])], load(spec))
    stack = None if axis is None else {"name": axis.name, "lo": axis.lo, "hi": axis.hi,
                                       "n": axis.n}
    keys = [design_key(d) for d in design_list]
    signature = {
        "mechanism": spec_obj.name,
        "spec_sha1": hashlib.sha1(Path(spec).read_bytes()).hexdigest(),
        "urdf_sha1": hashlib.sha1(spec_obj.urdf_path.read_bytes()).hexdigest(),
        "designs_sha1": hashlib.sha1("\n".join(keys).encode()).hexdigest(),
        "resolution": resolution, "seed": seed,
        "metric_fn": getattr(metric_fn, "__qualname__", None),
        "metrics": metric_versions(),
        **({"hold": sorted(hold)} if hold else {}),
        **({"slices": stack} if stack else {}),
        **({} if limits else {"limits": False}),
    }
    folder = Path(out)
    store = Store(folder, signature)
    done = store.done()
    todo = [(i, d) for i, (d, k) in enumerate(zip(design_list, keys, strict=True))
            if k not in done]
    options = {"seed": seed, "resolution": resolution, "hold": list(hold), "slices": stack,
               "limits": limits}
    workers = workers or len(allowed_cores())
    bar = progress_bar(len(todo), "sweep", "design", quiet=not (progress and todo))

    def on_result(i: int, rec: dict[str, Any]) -> None:
        rec = {**rec, "key": keys[i], "seq": i}
        store.add(rec)
        if bar is not None:
            bar.update(1)

    try:
        if scheduler:
            _run_dask(todo, spec, options, metric_fn, scheduler, workers, on_result)
        else:
            _run_local(todo, spec, options, metric_fn, workers, on_result)
        records = store.records()
    finally:
        if bar is not None:
            bar.close()
        store.close()
    return SweepResult(folder, records, metric, len(todo))

