"""closedchain.viz.painter: pictures drawn by a forked child, or here when it cannot."""

from __future__ import annotations

import os
import threading
from pathlib import Path

import pytest

import closedchain as cc
from closedchain.cli import main
from closedchain.viz import painter as painter_mod
from closedchain.viz.painter import Painter
from closedchain.viz.plots import plot_all

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.skipif(not painter_mod.fork_safe() or painter_mod.cores() < 2,
                                reason="no fork here, or one processor")


def _write_pid(path: Path) -> list[Path]:
    path.write_text(str(os.getpid()))
    return [path]


def _pid_writer(folder: Path, n: int = 1):
    """Parts that write the pid of the process drawing them: job ``name`` into
    ``folder/<name>`` (``n`` parts: ``<name>.0`` ...)."""

    def parts(name: str):
        if n == 1:
            return [lambda: _write_pid(folder / name)]
        return [lambda k=k: _write_pid(folder / f"{name}.{k}") for k in range(n)]

    return parts


def _gone(pid: int) -> bool:
    """Whether process ``pid`` has exited and been reaped by its parent (a zombie, exited but
    not waited for, is not gone)."""
    return not Path(f"/proc/{pid}").exists()


def _nothing() -> None:
    pass


def test_the_child_draws_the_job_and_ends(tmp_path):
    with Painter(_pid_writer(tmp_path), prepare=_nothing, warm=_nothing) as paint:
        assert paint.forked
        pid = paint._proc.pid
        (path,) = paint("a.txt")
        assert not paint.forked  # one job: the child is done
    assert int(path.read_text()) == pid != os.getpid()
    assert _gone(pid)


def test_without_a_job_the_child_ends_with_the_context(tmp_path):
    with Painter(_pid_writer(tmp_path), prepare=_nothing, warm=_nothing) as paint:
        pid = paint._proc.pid
    assert _gone(pid)
    assert not list(tmp_path.iterdir())


def test_an_error_ends_the_child_at_once(tmp_path):
    """An exception (or an interrupt) in the context kills the child, even one still busy."""
    def slow() -> None:
        threading.Event().wait(60)

    with pytest.raises(KeyboardInterrupt):
        with Painter(_pid_writer(tmp_path), prepare=slow, warm=_nothing) as paint:
            pid = paint._proc.pid
            raise KeyboardInterrupt
    assert _gone(pid)


def test_an_error_in_the_child_is_raised_here(tmp_path):
    """A draw that fails in the child is drawn again here: its error is raised in the
    parent as if there were no child."""
    calls: list[int] = []

    def fail(job: str) -> list[Path]:
        calls.append(os.getpid())  # the child's appends stay in the child's copy
        raise ValueError(f"cannot draw {job}")

    def draw(job: str):
        return [lambda: fail(job)]

    with Painter(draw, prepare=_nothing, warm=_nothing) as paint:
        with pytest.raises(ValueError, match="cannot draw x"):
            paint("x")
    assert calls == [os.getpid()]


def test_parts_are_drawn_side_by_side_in_order(tmp_path):
    """The child draws the first part and a fork of it each other one (started first);
    the files come back in the parts' order, and no part's process is left."""
    with Painter(_pid_writer(tmp_path, 3), prepare=_nothing, warm=_nothing) as paint:
        pid = paint._proc.pid
        files = paint("p")
    assert [f.name for f in files] == ["p.0", "p.1", "p.2"]
    pids = [int(f.read_text()) for f in files]
    assert pids[0] == pid and len(set(pids)) == 3 and os.getpid() not in pids
    assert all(_gone(p) for p in pids)


def test_a_failing_part_is_drawn_again_here(tmp_path):
    """A part's process that fails: the whole job is drawn here (its error raised here),
    and the other parts' processes are reaped."""
    def parts(job):
        def bad() -> list[Path]:
            if os.getpid() != me:
                os._exit(3)
            return _write_pid(tmp_path / "bad")
        return [lambda: _write_pid(tmp_path / "good"), bad]

    me = os.getpid()
    with Painter(parts, prepare=_nothing, warm=_nothing) as paint:
        files = paint("x")
    assert [f.name for f in files] == ["good", "bad"]
    assert all(int(f.read_text()) == me for f in files)


def test_a_failed_preparation_draws_here(tmp_path):
    def broken() -> None:
        raise ImportError("no matplotlib")

    with Painter(_pid_writer(tmp_path), prepare=broken, warm=_nothing) as paint:
        (path,) = paint("b.txt")
    assert int(path.read_text()) == os.getpid()


def test_a_child_gone_draws_here(tmp_path):
    with Painter(_pid_writer(tmp_path), prepare=_nothing, warm=_nothing) as paint:
        paint._proc.kill()
        paint._proc.join()
        (path,) = paint("c.txt")
    assert int(path.read_text()) == os.getpid()


def test_no_fork_with_other_threads_running(tmp_path):
    """A fork copies only the calling thread: with another one running, no child."""
    stop = threading.Event()
    t = threading.Thread(target=stop.wait)
    t.start()
    try:
        assert not painter_mod.fork_safe()
        with Painter(_pid_writer(tmp_path)) as paint:
            assert not paint.forked
            (path,) = paint("d.txt")
    finally:
        stop.set()
        t.join()
    assert int(path.read_text()) == os.getpid()


def test_disabled_painter_draws_here(tmp_path):
    with Painter(_pid_writer(tmp_path), enabled=False) as paint:
        assert not paint.forked
        (path,) = paint("e.txt")
    assert int(path.read_text()) == os.getpid()


def _spy(monkeypatch) -> list[tuple[bool, bool]]:
    """Record, for each job, whether a child was running and whether the job was drawn in
    this process (the child has its own copy of the draw, not the one wrapped here)."""
    seen: list[tuple[bool, bool]] = []
    call = Painter.__call__

    def spy(self, job):
        had_child, inner, here = self.forked, self._parts, []

        def draw_here(j):
            here.append(True)
            return inner(j)

        self._parts = draw_here
        files = call(self, job)
        seen.append((had_child, bool(here)))
        return files

    monkeypatch.setattr(Painter, "__call__", spy)
    return seen


def test_scan_pictures_from_the_child_are_the_ones_drawn_here(tmp_path, capsys, monkeypatch):
    """``closedchain scan`` (its pictures drawn by the painter child, warmed up first) gives
    byte for byte the pictures :func:`plot_all` draws in this process from the same scan."""
    forked = _spy(monkeypatch)
    spec = ROOT / "models/four_bar/crank_rocker.toml"
    out = tmp_path / "cli"
    assert main(["scan", str(spec), "--out", str(out), "--quiet", "--axes", "j3,j1"]) == 0
    assert forked == [(True, False)]  # a child, and it drew the pictures
    mech = cc.load(spec)
    here = tmp_path / "here"
    here.mkdir()
    files = plot_all(mech, cc.scan(mech), here, ["j3", "j1"])
    assert len(files) == 4
    for f in files:
        assert f.read_bytes() == (out / f.name).read_bytes(), f.name


def test_a_job_that_cannot_be_sent_is_drawn_here(tmp_path):
    """(A job that does not pickle, e.g. holding a lambda.)"""
    seen: list[int] = []

    def draw(job):
        seen.append(os.getpid())
        return [list]

    with Painter(draw, prepare=_nothing, warm=_nothing) as paint:
        pid = paint._proc.pid
        assert paint((lambda: 0, tmp_path)) == []
    assert seen == [os.getpid()] and _gone(pid)


def test_stack_pictures_are_drawn_by_the_child(tmp_path, capsys, monkeypatch):
    """``scan --slices``: the stack (pickled) reaches the child, which draws its two
    pictures."""
    forked = _spy(monkeypatch)
    spec = ROOT / "models/three_rpr/three_rpr.toml"
    assert main(["scan", str(spec), "--slices", "yaw=0.3:0.5:2", "--resolution", "12",
                 "--out", str(tmp_path), "--quiet"]) == 0
    assert forked == [(True, False)]  # a child, and it drew the pictures
    assert {"stack.png", "slices.png"} <= {p.name for p in tmp_path.iterdir()}


def test_no_fork_but_on_linux(tmp_path, monkeypatch):
    """macOS has fork, but not fork-safe system libraries: drawn here."""
    monkeypatch.setattr(painter_mod.sys, "platform", "darwin")
    with Painter(_pid_writer(tmp_path)) as paint:
        assert not paint.forked
        (path,) = paint("f.txt")
    assert int(path.read_text()) == os.getpid()


def test_no_process_to_be_had_draws_here(tmp_path, monkeypatch):
    """A fork that fails (EAGAIN under a process limit): no child, drawn here."""
    import multiprocessing.process

    def refuse(self):
        raise BlockingIOError(11, "Resource temporarily unavailable")

    monkeypatch.setattr(multiprocessing.process.BaseProcess, "start", refuse)
    with Painter(_pid_writer(tmp_path)) as paint:
        assert not paint.forked
        (path,) = paint("g.txt")
    assert int(path.read_text()) == os.getpid()


def test_no_child_on_one_processor(tmp_path, monkeypatch):
    """On one core a child would only add its CPU time: drawn here."""
    monkeypatch.setattr(painter_mod, "cores", lambda: 1)
    with Painter(_pid_writer(tmp_path)) as paint:
        assert not paint.forked
        (path,) = paint("h.txt")
    assert int(path.read_text()) == os.getpid()
