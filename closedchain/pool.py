"""The local process pool of sweeps and stacks of slices: a ``ProcessPoolExecutor`` whose
workers die with this process (:func:`closedchain.processes.worker_init`) and which an
interrupt stops at once. Its own module so that only the commands that start a pool import
``multiprocessing`` and ``concurrent.futures`` (≈ 20 ms of every command's start-up).
"""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor
from typing import Any

from .processes import allowed_cores, binds, worker_init

#: Seconds :meth:`LocalPool.stop` waits for the executor's manager thread to finish.
MANAGER_JOIN = 5.0


class LocalPool(ProcessPoolExecutor):
    """A process pool whose workers die with this process (:func:`worker_init`) and which
    :meth:`stop` stops at once.

    With as many workers as this process has cores (:func:`allowed_cores`, the default of
    ``--workers``) each worker runs on a core of its own. Left free, two busy processes on a
    2-core VM shared one core for part of their run while the other idled: two 11-slice
    3-RPR stacks started together took 1.23-1.25x their wall time alone at the same CPU
    time, 1.01-1.03x bound (2026-12-24, ``scripts/bench_scan.py --only concurrency``). With
    fewer workers than cores nothing is bound, so that two such commands run side by side
    on a larger machine do not pile onto its first cores.

    Args:
        workers: Worker processes.
        bind: Bind the workers to cores as above (``False``: never).
        counter: A ``multiprocessing.Value`` the workers' tasks advance as they finish
            (:func:`closedchain.processes.tick`): the caller's progress.
    """

    def __init__(self, workers: int, bind: bool = True, counter: Any = None) -> None:
        #: this process's children from before the pool: never the pool's to kill
        self._before = set(multiprocessing.active_children())
        cores = allowed_cores()
        bind = bind and binds(workers, cores)
        slots = multiprocessing.Value("i", 0) if bind else None
        super().__init__(max_workers=workers, initializer=worker_init,
                         initargs=(os.getpid(), slots, cores, counter))

    def stop(self) -> None:
        """Stop at once (on Ctrl-C): cancel the queued tasks and kill the worker processes,
        whose running tasks would otherwise be waited for (a stack's share of slices is
        most of the job). ``kill -INT`` reaches this process only; a terminal's Ctrl-C
        reaches the workers too, and they die of it anyway. Children this process had
        before the pool (a caller's own) are left alone."""
        # (shutdown forgets the executor's manager thread: keep it to wait for below)
        manager = getattr(self, "_executor_manager_thread", None)
        self.shutdown(wait=False, cancel_futures=True)
        for child in multiprocessing.active_children():
            if child not in self._before:
                child.kill()
        # Let the manager thread see its workers die and close its wake-up pipe before the
        # interpreter exits: CPython 3.11's exit hook (concurrent.futures.process.
        # _python_exit) otherwise races it, writing to the pipe as it closes, and prints an
        # OSError traceback after the command's own message (seen once in this project's
        # interrupted-stack test). It takes milliseconds; at most MANAGER_JOIN seconds.
        if manager is not None:
            manager.join(timeout=MANAGER_JOIN)
