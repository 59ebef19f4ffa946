"""Independent jobs run in lock-step: the slices of a stack, the designs of a sweep's batch
traced together.

One lock-step of the tracer costs ≈ 1.2 ms of numpy calls whatever its width, plus ≈ 30 µs
a row (the 3-RPR slice, ``scripts/bench_scan.py``), and a slice's cover takes ≈ 100 of
them. Scanned one after the other, a stack's 21 slices pay the fixed part 21 times;
advanced together, once. :func:`run` does that without changing how a slice is scanned:

* Each job (one slice's :func:`closedchain.scan.scan`, one design's scan and metrics) runs
  in a thread of its own, and only one thread runs at a time -- it holds the baton until
  it finishes or calls a *mergeable kernel* -- so the jobs share a mechanism's Pinocchio
  workspace safely and nothing depends on the threads' timing.
* A mergeable kernel (:func:`closedchain.continuation.trace_linked`, the Levenberg–Marquardt
  of :func:`closedchain.assembly.assemble_batch`, a plain
  :func:`closedchain.continuation.newton_batch` -- the refinement's and the singular
  curves' starts) called inside a job hands its arguments
  to :func:`submit` and waits. When every job waits or has finished, the calls with the
  same key -- the same kernel and options, systems that differ only in the values they
  hold or in their mechanism's parameters (:class:`closedchain.continuation.TaggedSystem`)
  -- run as one call whose rows carry their job's tag, and each job gets its own rows
  back. Of several keys waited on, the one first seen earliest runs (an earlier step of
  the scan); the jobs at later steps wait for the others to catch up.
* A kernel's rows never interact across jobs (the tracer links heads of one group only,
  and each job's groups are its own), so each job gets what it would have got alone, up to
  round-off: a few-row batch takes Pinocchio's frame Jacobians where a wide one transforms
  the joints' (:data:`closedchain.constraints.SMALL_BATCH`).

Outside :func:`run` (``current()`` is ``None``) the kernels run as they always do.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass, field
from typing import Any, Generic, TypeVar

R = TypeVar("R")

#: A merged kernel: the payloads of the calls it merges -> their results, in order.
Merger = Callable[[list[Any]], list[Any]]


class _Aborted(BaseException):
    """Raised in a waiting job when :func:`run` stops early (not an ``Exception``: the job's
    own ``except`` clauses must not catch it)."""


@dataclass
class _Job(Generic[R]):
    fn: Callable[[], R]
    go: threading.Event = field(default_factory=threading.Event)
    done: bool = False
    result: Any = None
    error: BaseException | None = None
    #: (merger, key, payload) of the kernel call it waits on
    request: tuple[Merger, Hashable, Any] | None = None
    reply: tuple[Any, BaseException | None] | None = None


class _Scheduler:
    """One :func:`run`: the event the running job hands the baton back by, and whether the
    run is stopping."""

    def __init__(self) -> None:
        self.back = threading.Event()  # the running job handed the baton back
        self.aborted = False


_LOCAL = threading.local()


def current() -> tuple[_Scheduler, _Job[Any]] | None:
    """The lock-step run and job of this thread, or ``None`` outside :func:`run`."""
    return getattr(_LOCAL, "job", None)


def submit(merger: Merger, key: Hashable, payload: Any) -> Any:
    """From inside a job: wait until the kernel call ``payload`` has run, merged by
    ``merger`` with the other jobs' calls of the same ``key``, and return its result.

    Raises:
        Whatever the merged call raised.
    """
    here = current()
    assert here is not None, "submit outside lockstep.run"
    sched, job = here
    job.request = (merger, key, payload)
    _hand_back(sched, job)
    assert job.reply is not None
    out, err = job.reply
    job.reply = None
    if err is not None:
        raise err
    return out


def _hand_back(sched: _Scheduler, job: _Job[Any]) -> None:
    """Give the baton back and wait for it again."""
    job.go.clear()
    if sched.aborted:  # run is stopping: it may already have woken every job
        raise _Aborted
    sched.back.set()
    job.go.wait()
    if sched.aborted:
        raise _Aborted


def _thread(sched: _Scheduler, job: _Job[Any]) -> None:
    job.go.wait()
    _LOCAL.job = (sched, job)
    try:
        if not sched.aborted:
            job.result = job.fn()
    except _Aborted:
        pass
    except BaseException as exc:  # re-raised by run, in the caller's thread
        job.error = exc
    finally:
        job.done = True
        sched.back.set()


def run(fns: Sequence[Callable[[], R]], *,
        on_call: Callable[[str, int, float], None] | None = None) -> list[R]:
    """Run ``fns`` in lock-step (see the module docstring) and return their results in order.

    Args:
        fns: The jobs.
        on_call: Told of each merged call: the kernel's name, how many jobs' calls it
            merged and its wall time [s] (benchmarks print the split).

    Raises:
        The first job's exception (in job order), after every job has stopped.
    """
    sched = _Scheduler()
    jobs = [_Job(fn) for fn in fns]
    threads = [threading.Thread(target=_thread, args=(sched, j), daemon=True,
                                name=f"lockstep-{i}") for i, j in enumerate(jobs)]
    for t in threads:
        t.start()
    first: dict[tuple[Merger, Hashable], int] = {}  # when each call's key was first seen
    try:
        runnable = list(jobs)
        while runnable:
            for job in runnable:  # one at a time: each until it waits or finishes
                sched.back.clear()
                job.go.set()
                sched.back.wait()
            calls: dict[tuple[Merger, Hashable], list[_Job[Any]]] = {}
            for j in jobs:
                if not j.done and j.request is not None:
                    calls.setdefault((j.request[0], j.request[1]), []).append(j)
            if not calls:
                break
            # the call whose key came first in the run (an earlier step of the scan, by
            # program order): the others wait on, so that jobs that took a longer path --
            # one more cover round, say -- catch up and merge rather than run alone
            for k in calls:
                first.setdefault(k, len(first))
            (merger, _), runnable = min(calls.items(), key=lambda kv: first[kv[0]])
            payloads = [j.request[2] for j in runnable if j.request is not None]
            t0 = time.perf_counter()
            try:
                outs = merger(payloads)
                replies: list[tuple[Any, BaseException | None]] = [(o, None) for o in outs]
            except Exception as exc:  # each job raises it where it called the kernel
                replies = [(None, exc)] * len(runnable)
            for j, r in zip(runnable, replies, strict=True):
                j.request, j.reply = None, r
            if on_call is not None:
                on_call(getattr(merger, "__name__", type(merger).__name__), len(runnable),
                        time.perf_counter() - t0)
    finally:
        if not all(j.done for j in jobs):
            sched.aborted = True
            for j in jobs:
                j.go.set()
        for t in threads:
            t.join()
    for j in jobs:
        if j.error is not None:
            raise j.error
    return [j.result for j in jobs]
