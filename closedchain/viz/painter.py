"""Pictures drawn by a second process while the analysis runs.

A command that draws pays matplotlib's import and first figure (≈ 0.3–0.4 s on one core,
more than a four-bar's whole analysis) before its first picture, then draws its pictures
one after another. :class:`Painter` forks a process when the command starts; the child
imports the plotting code and warms its caches on the other core while the parent
analyses; sent the results, it forks once more per further part of the pictures (a copy
with matplotlib imported costs a few milliseconds) and draws the first part itself, the
parent waiting. The pictures are the ones the parent would draw (the children are copies
of it: the same mechanism, the same code; tested byte for byte); the wall time is shorter
by the overlap and by the parts drawn side by side, the CPU time a little longer (a second
sheet, the forks, processes sharing the cores).

On one processor (the process's affinity mask) there is no child: nothing could run beside
the analysis, and a child would only add its CPU time. Where a fork is not safe or not
possible -- not Linux (Windows has no fork; macOS's system libraries are not fork-safe),
other threads already running in this process (a fork copies only the calling one) -- or
when the child fails or is gone, the pictures are drawn in this process as before, so an
error in them is raised here, as it always was. The child ignores SIGINT (an interrupted
command ends it) and is ended with the :class:`Painter` context, whatever ends it (a part's
process, should the child be killed while it draws, ends when its part is drawn).
"""

from __future__ import annotations

import json
import multiprocessing
import os
import pickle
import signal
import sys
import threading
from collections.abc import Callable, Sequence
from multiprocessing.connection import Connection
from pathlib import Path
from types import TracebackType
from typing import Any, Generic, TypeVar

Job = TypeVar("Job")
#: One part of a job's pictures: draws them, returns the files written.
Part = Callable[[], list[Path]]

#: Seconds a finished child is given to exit before it is killed.
JOIN_TIMEOUT = 5.0


def import_plots() -> None:
    """Import :mod:`closedchain.viz.plots` (matplotlib)."""
    from . import plots  # noqa: F401


def warm_plots() -> None:
    """Draw one small figure into memory: the fonts and the first figure's caches load (what
    a process's first picture pays beyond the import, ≈ 0.05 s)."""
    import io

    from .plots import agg_figure

    fig = agg_figure(2, 2)
    ax = fig.add_subplot()
    ax.plot([0.0, 1.0], [0.0, 1.0], label="warm-up")
    ax.set_title("warm-up 0123456789")
    ax.legend()
    fig.savefig(io.BytesIO(), format="png")


def fork_safe() -> bool:
    """Whether this process can fork a painter: Linux (macOS has ``fork`` but its system
    libraries are not safe to use after one, which is why Python's default there is
    ``spawn``), and no thread but this one running."""
    return (sys.platform.startswith("linux")
            and "fork" in multiprocessing.get_all_start_methods()
            and threading.active_count() == 1)


def cores() -> int:
    """The processors this process may run on (its affinity mask, e.g. ``taskset``)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


class Painter(Generic[Job]):
    """Draw jobs in a forked process started now, or in this one.

    Use it as a context manager around the work whose results are drawn::

        with Painter(parts, enabled=not args.no_plots) as paint:
            result = scan(mech)              # meanwhile the child imports matplotlib
            files = paint((result, out))     # parts((result, out)) drawn by the children

    Args:
        parts: The pictures of a job as independent parts (drawn side by side by the
            child and its forks, in order by this process without a child); called in the
            child (on the job sent to it, pickled) or, without a child, here.
        enabled: Start a child (``False``: the context does nothing; jobs are drawn here).
        prepare: Run in the child as soon as it starts (default :func:`import_plots`).
        warm: Run in the child next if no job has come yet (default :func:`warm_plots`):
            work that only saves time while the child would wait.
    """

    def __init__(self, parts: Callable[[Job], Sequence[Part]], *, enabled: bool = True,
                 prepare: Callable[[], None] = import_plots,
                 warm: Callable[[], None] = warm_plots) -> None:
        self._parts = parts
        self._prepare = prepare
        self._warm = warm
        self._enabled = enabled
        self._proc: Any = None
        self._jobs: Connection | None = None
        self._replies: Connection | None = None

    @property
    def forked(self) -> bool:
        """Whether a child is running to draw the next job."""
        return self._proc is not None

    def __enter__(self) -> Painter[Job]:
        # on one core a child only adds its own CPU time: nothing runs beside the analysis
        if self._enabled and fork_safe() and cores() >= 2:
            ctx = multiprocessing.get_context("fork")
            jobs_r, jobs_w = ctx.Pipe(duplex=False)
            replies_r, replies_w = ctx.Pipe(duplex=False)
            proc = ctx.Process(target=_serve, daemon=True, name="closedchain-painter",
                               args=(self._prepare, self._warm, self._parts, jobs_r,
                                     jobs_w, replies_r, replies_w))
            try:
                proc.start()
            except OSError:  # no process to be had (a process limit, no memory): draw here
                for conn in (jobs_r, jobs_w, replies_r, replies_w):
                    conn.close()
                return self
            jobs_r.close()
            replies_w.close()
            self._proc, self._jobs, self._replies = proc, jobs_w, replies_r
        return self

    def __call__(self, job: Job) -> list[Path]:
        """Draw ``job``: by the child when there is one (the first job only), else here."""
        if self._proc is not None:
            assert self._jobs is not None and self._replies is not None
            try:
                self._jobs.send(job)
                status, files = self._replies.recv()
            except (EOFError, OSError):  # the child is gone
                status, files = "gone", None
            except (pickle.PicklingError, TypeError, AttributeError):  # cannot be sent
                status, files = "unsent", None
            self._end(kill=False)
            if status == "ok":
                return list(files)
        return [f for part in self._parts(job) for f in part()]

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self._end(kill=kind is not None)

    def _end(self, kill: bool) -> None:
        """Close the pipes and wait for the child (end it at once with ``kill``)."""
        proc, self._proc = self._proc, None
        for conn in (self._jobs, self._replies):
            if conn is not None:
                conn.close()
        self._jobs = self._replies = None
        if proc is None:
            return
        if not kill:
            proc.join(JOIN_TIMEOUT)  # it exits on the closed pipe
        if proc.is_alive():
            proc.kill()
            proc.join()


def _serve(prepare: Callable[[], None], warm: Callable[[], None],
           parts: Callable[[Any], Sequence[Part]], jobs_r: Connection, jobs_w: Connection,
           replies_r: Connection, replies_w: Connection) -> None:
    """The child: prepare (and warm up while no job has come), draw the one job sent
    (:func:`_draw_parts`), reply ``("ok", files)`` or ``("error", None)`` (the parent then
    draws it itself and raises the error there); a closed pipe (no job) ends it."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles an interrupt
    jobs_w.close()  # the parent's ends: a closed pipe is then seen here as EOF
    replies_r.close()
    try:
        prepare()
        ready = True
        if not jobs_r.poll():
            warm()
    except Exception:
        ready = False
    try:
        job = jobs_r.recv()
    except (EOFError, OSError):
        return
    try:
        reply: tuple[str, Any] = ("ok", _draw_parts(parts(job))) if ready else ("error", None)
    except Exception:
        reply = ("error", None)
    try:
        replies_w.send(reply)
    except OSError:
        pass


def _draw_parts(parts: Sequence[Part]) -> list[Path]:
    """Draw the first part here and each other one in a fork of this (single-threaded)
    process, side by side; the files in the parts' order. Raises if a part fails (its
    process exits non-zero); the forks are reaped whatever happens."""
    forks: list[tuple[int, int]] = []  # (pid, read end of its pipe)
    try:
        for part in parts[1:]:
            r, w = os.pipe()
            pid = os.fork()
            if pid == 0:  # a part's process: draw, write the files' names, exit
                code = 1
                try:
                    os.close(r)
                    names = json.dumps([str(f) for f in part()]).encode()
                    with os.fdopen(w, "wb") as out:
                        out.write(names)
                    code = 0
                finally:
                    os._exit(code)
            os.close(w)
            forks.append((pid, r))
        files = list(parts[0]()) if parts else []
        for pid, r in forks:
            with os.fdopen(r, "rb") as f:
                names = f.read()
            _, status = os.waitpid(pid, 0)
            if status != 0:
                raise RuntimeError(f"the process drawing a part exited with {status}")
            files += [Path(n) for n in json.loads(names)]
        forks = []
        return files
    finally:
        for pid, r in forks:  # a failure above: stop and reap the rest
            _quietly(os.kill, pid, signal.SIGKILL)
            _quietly(os.waitpid, pid, 0)
            _quietly(os.close, r)


def _quietly(fn: Callable[..., Any], *args: Any) -> None:
    """``fn(*args)``, an OSError (already reaped, already closed) ignored."""
    try:
        fn(*args)
    except OSError:
        pass
