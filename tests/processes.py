"""Processes a test started: which are still alive, and a child's SIGINT at its default."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path


def live_processes(session: int, needle: str) -> list[str]:
    """Live (not zombie) processes in ``session`` or whose command line holds ``needle``,
    read from /proc: ``pid state command``."""
    found = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit() or int(d.name) == os.getpid():
            continue
        try:
            stat = (d / "stat").read_text()
            cmd = (d / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue  # exited meanwhile
        fields = stat[stat.rindex(")") + 2:].split()  # state ppid pgrp session ...
        if fields[0] != "Z" and (int(fields[3]) == session or needle in cmd):
            found.append(f"{d.name} {fields[0]} {cmd}")
    return found


def left_behind(session: int, needle: str, within: float = 10.0) -> list[str]:
    """The processes of a killed sweep still alive after ``within`` seconds (or none)."""
    deadline = time.time() + within
    while (left := live_processes(session, needle)) and time.time() < deadline:
        time.sleep(0.1)
    return left


def default_sigint() -> None:
    """In the child before exec: SIGINT back to its default, whatever this process does with
    it (a process started in the background or under ``nohup`` may ignore it, and an ignored
    signal stays ignored across exec: Python would then not raise KeyboardInterrupt)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def kill_all(p: subprocess.Popen, needle: str) -> None:
    """Kill ``p`` (started in a session of its own) and every live process of its session or
    naming ``needle``: never leave a stray to the next test."""
    p.kill()
    for line in live_processes(p.pid, needle):
        os.kill(int(line.split()[0]), signal.SIGKILL)
