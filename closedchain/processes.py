"""How closedchain's processes run: the command's and its pool workers' settings (one BLAS
thread, one malloc arena, the cores allowed), and workers that die with their parent
(sweeps and stacks of slices; the pool itself is :class:`closedchain.pool.LocalPool`,
imported only by the commands that start one).

A SIGKILLed parent runs no clean-up, and a pool worker blocked on its task queue would then
live on, reparented to init. Each worker therefore asks the kernel for a parent-death
signal (Linux ``prctl(PR_SET_PDEATHSIG)``) and also watches its parent's pid from a thread
(every other system, and a parent that died before the worker asked): :func:`worker_init`.
A pool with a worker for each core this process may use binds each worker to a core of its
own (:func:`binds`).
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator, Sequence
from typing import Any

#: ``prctl`` option: deliver a signal to this process when its parent thread dies (Linux).
PR_SET_PDEATHSIG = 1
#: Seconds between a worker's checks that its parent is alive.
WATCH_PERIOD = 0.5


def _parent_death_signal(sig: int) -> bool:
    """Ask the kernel to send ``sig`` to this process when its parent dies (Linux only).

    Returns:
        Whether the request was accepted.
    """
    if not sys.platform.startswith("linux"):
        return False
    import ctypes

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(PR_SET_PDEATHSIG, int(sig), 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


def _alive(pid: int) -> bool:
    """Whether process ``pid`` exists (a zombie counts: its children are reparented)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _orphaned(sweep_pid: int, ppid: int) -> bool:
    """Whether this worker lost its parent process: reparented since it started (its parent
    is the pool's process with ``fork``, a fork server with ``forkserver``) or gone."""
    return os.getppid() != ppid or not _alive(sweep_pid)


def _watch_parent(sweep_pid: int, ppid: int, period: float) -> None:
    """Kill this process once it is orphaned (runs in a daemon thread)."""
    while not _orphaned(sweep_pid, ppid):
        time.sleep(period)
    os.kill(os.getpid(), signal.SIGKILL)


#: The BLAS thread-count variables: where the user has set none, closedchain's processes run
#: one BLAS thread (:func:`one_blas_thread`).
BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def blas_threads_chosen() -> bool:
    """Whether the user chose a BLAS thread count (one of :data:`BLAS_THREADS` is set)."""
    return any(v in os.environ for v in BLAS_THREADS)


def one_blas_thread() -> None:
    """One BLAS thread for this process and the libraries and processes it starts, unless
    the user chose a count. For the command and the local pools' workers.

    closedchain's linear algebra is stacks of small matrices, which a multithreaded BLAS
    does not speed up, and two workers each running numpy's default of a thread a core
    oversubscribe the machine: the 21-slice 3-RPR stack with 2 workers took 3.2-4.2 s
    against 2.1-2.6 s with one BLAS thread (2-core VM, 2026-12-24; ``scripts/bench_scan.py
    --only concurrency``). numpy is loaded by
    now, so its BLAS is limited at run time (threadpoolctl); the variables reach the
    libraries loaded later and the processes started (a sweep's Dask cluster)."""
    if blas_threads_chosen():
        return
    for v in BLAS_THREADS:
        os.environ[v] = "1"
    from threadpoolctl import threadpool_limits

    threadpool_limits(1, user_api="blas")


#: glibc's ``mallopt`` parameter: the most malloc arenas the process's threads may create.
M_ARENA_MAX = -8


def one_malloc_arena() -> bool:
    """Let every thread of this process allocate from one malloc arena (glibc; elsewhere a
    no-op). For the command and the local pools' workers, before they start threads.

    A lock-step run (:mod:`closedchain.lockstep`) runs each slice or design in a thread of
    its own, one thread at a time. glibc gives each new thread an arena of its own (up to 8
    a core), so what one slice's thread frees is never reused by the next one's: the
    21-slice 3-RPR stack's whole command peaked at 405 MiB, 286 MiB with one arena
    (2026-12-24, ``scripts/bench_scan.py --only stack``). The threads never allocate at the
    same time, so sharing the arena costs no lock contention.

    Returns:
        Whether the C library took the setting.
    """
    if not sys.platform.startswith("linux"):
        return False
    import ctypes

    try:
        return bool(ctypes.CDLL(None).mallopt(M_ARENA_MAX, 1))
    except (OSError, AttributeError):
        return False


def allowed_cores() -> list[int]:
    """The processors this process may run on, ascending (``taskset`` narrows them; every
    core where the system cannot tell)."""
    if hasattr(os, "sched_getaffinity"):
        return sorted(os.sched_getaffinity(0))
    return list(range(os.cpu_count() or 1))


def binds(workers: int, cores: Sequence[int]) -> bool:
    """Whether a pool of ``workers`` binds each to a core of its own, ``cores`` allowed: when
    it has one a core (:class:`closedchain.pool.LocalPool`)."""
    return 1 < workers == len(cores) and hasattr(os, "sched_setaffinity")


def _take_core(slots: Any, cores: Sequence[int]) -> None:
    """Bind this worker to the first of ``cores`` no other worker of its pool took
    (``slots``: the pool's shared count of workers bound so far)."""
    with slots.get_lock():
        k = slots.value
        slots.value += 1
    os.sched_setaffinity(0, {cores[k % len(cores)]})


#: This process's count of finished tasks (a ``multiprocessing.Value``) that
#: :func:`tick` advances: the pool's, in a pool worker (:func:`worker_init`), or one the
#: caller set (:func:`counting`); ``None``: nobody is counting.
_COUNTER: Any = None


def tick() -> None:
    """One task done (a slice of a stack): advance the count the caller shows as progress,
    if anybody is counting (:func:`counting`, :class:`closedchain.pool.LocalPool`'s
    ``counter``)."""
    c = _COUNTER
    if c is not None:
        with c.get_lock():
            c.value += 1


@contextlib.contextmanager
def counting(counter: Any) -> Iterator[None]:
    """Within the block, :func:`tick` in this process advances ``counter`` (``None``: no
    count) -- the tasks a caller runs here rather than in a pool."""
    global _COUNTER
    before, _COUNTER = _COUNTER, counter
    try:
        yield
    finally:
        _COUNTER = before


def worker_init(parent: int, slots: Any = None, cores: Sequence[int] = (),
                counter: Any = None) -> None:
    """Initializer of a local pool worker: die with the sweep process ``parent``; with
    ``slots``, run on a core of ``cores`` of its own (:class:`closedchain.pool.LocalPool`);
    with ``counter``, count the tasks it finishes there (:func:`tick`).

    Two independent ways, so that neither a SIGKILLed parent (which runs no clean-up) nor a
    system without ``prctl`` leaves a worker blocked forever on its task queue: a
    parent-death signal (SIGKILL, Linux), and a daemon thread that kills the process when it
    is reparented (nothing in a worker needs a clean-up). The check after ``prctl`` covers a
    parent that died before it. The worker runs one BLAS thread (:func:`one_blas_thread`)
    and one malloc arena (:func:`one_malloc_arena`).
    """
    global _COUNTER
    one_blas_thread()
    one_malloc_arena()
    if slots is not None:
        _take_core(slots, cores)
    _COUNTER = counter
    ppid = os.getppid()
    _parent_death_signal(signal.SIGKILL)
    if _orphaned(parent, ppid) or (ppid != parent and not _alive(ppid)):
        os.kill(os.getpid(), signal.SIGKILL)
    threading.Thread(target=_watch_parent, args=(parent, ppid, WATCH_PERIOD), daemon=True,
                     name="closedchain-parent-watch").start()
