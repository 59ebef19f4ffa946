"""Process set-up: a local pool with a worker a core binds each to a core of its own (fewer
are left free); the command and the workers allocate from one malloc arena."""

from __future__ import annotations

import os
import platform
import subprocess
import sys
import time

import pytest

from closedchain.pool import LocalPool
from closedchain.processes import allowed_cores, binds

needs_affinity = pytest.mark.skipif(not hasattr(os, "sched_getaffinity"),
                                    reason="no processor affinity on this system")


def _where(_: int) -> tuple[int, tuple[int, ...]]:
    """A task long enough that every worker of the pool gets one: its pid and its cores."""
    time.sleep(0.2)
    return os.getpid(), tuple(sorted(os.sched_getaffinity(0)))


def _seen(workers: int, bind: bool = True) -> dict[int, tuple[int, ...]]:
    with LocalPool(workers, bind=bind) as pool:
        return dict(pool.map(_where, range(4 * workers)))


@needs_affinity
def test_a_worker_a_core_runs_each_worker_on_a_core_of_its_own():
    """The default --workers (one a core this process may use) puts each worker on one core,
    no two on the same, all of them used."""
    cores = allowed_cores()
    if len(cores) < 2:
        pytest.skip("one core: a single worker is never bound")
    seen = _seen(len(cores))
    assert len(seen) == len(cores)  # every worker ran a task
    assert sorted(c for one in seen.values() for c in one) == cores
    assert os.sched_getaffinity(0) == set(cores)  # the command itself stays free


@needs_affinity
def test_fewer_workers_than_cores_or_bind_false_are_left_free():
    """A pool smaller than the machine (two commands side by side) and ``bind=False`` leave
    the scheduler free: every worker may run on every core."""
    cores = tuple(allowed_cores())
    assert set(_seen(1).values()) == {cores}
    if len(cores) >= 2:
        assert set(_seen(len(cores), bind=False).values()) == {cores}
    if len(cores) >= 3:
        assert set(_seen(2).values()) == {cores}


@needs_affinity
def test_allowed_cores_are_those_the_process_may_use():
    """``taskset`` narrows the cores, and with them the default number of workers: a
    process allowed only the last core sees that core alone, however many the machine
    has."""
    last = allowed_cores()[-1]
    probe = (f"import os; os.sched_setaffinity(0, {{{last}}}); "
             "from closedchain.processes import allowed_cores; print(allowed_cores())")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == f"[{last}]"


@needs_affinity
@pytest.mark.parametrize(("workers", "cores", "bound"), [
    (2, [0, 1], True), (4, [0, 1, 2, 3], True), (3, [2, 5, 7], True),
    (1, [0], False), (1, [0, 1], False),  # one worker: nothing to keep apart
    (2, [0, 1, 2, 3], False),  # two commands side by side would share cores 0 and 1
    (3, [0, 1], False),  # more workers than cores: the scheduler shares them out
])
def test_a_pool_binds_only_with_a_worker_a_core(workers, cores, bound):
    assert binds(workers, cores) is bound


ARENAS_PROBE = """
import ctypes, os, sys, tempfile, threading

def arenas():
    held, go = [], threading.Event()
    def work():  # each thread allocates while the others are alive
        held.append([bytearray(100_000) for _ in range(10)])
        go.wait()
    threads = [threading.Thread(target=work) for _ in range(4)]
    for t in threads:
        t.start()
    libc = ctypes.CDLL(None)
    libc.fopen.restype = ctypes.c_void_p
    path = tempfile.mktemp()
    fp = libc.fopen(path.encode(), b"w")
    libc.malloc_info(0, ctypes.c_void_p(fp))
    libc.fclose(ctypes.c_void_p(fp))
    go.set()
    for t in threads:
        t.join()
    with open(path) as f:
        n = f.read().count("<heap nr=")
    os.remove(path)
    return n

if __name__ == "__main__":
    if sys.argv[1] == "call":
        from closedchain.processes import one_malloc_arena
        assert one_malloc_arena()
    elif sys.argv[1] == "command":
        from closedchain.cli import main
        main(["info", sys.argv[2]])
    if sys.argv[1] == "worker":
        from closedchain.pool import LocalPool
        with LocalPool(1) as pool:
            print(pool.submit(arenas).result())
    else:
        print(arenas())
"""


@pytest.mark.skipif(not sys.platform.startswith("linux") or platform.libc_ver()[0] != "glibc",
                    reason="malloc arenas are glibc's")
def test_the_command_and_its_workers_allocate_from_one_malloc_arena():
    """glibc gives each new thread a malloc arena of its own (a lock-step run's slices are
    threads); after one_malloc_arena -- called by the command, as by every pool worker --
    they all share the first (a pool worker too, which may be started by a process that
    never called it)."""
    from conftest import MODELS

    def arenas(how: str) -> int:
        return int(subprocess.run([sys.executable, "-c", ARENAS_PROBE, how,
                                   str(MODELS / "four_bar" / "crank_rocker.toml")],
                                  capture_output=True, text=True,
                                  check=True).stdout.split()[-1])

    assert arenas("none") > 1  # the probe sees the threads' arenas
    assert arenas("call") == 1
    assert arenas("command") == 1
    assert arenas("worker") == 1  # a pool's worker, whoever started the pool
