"""A progress bar on long work, shown only on a terminal (never in pipes, logs or tests)."""

from __future__ import annotations

import contextlib
import sys
import threading
from collections.abc import Iterator
from typing import Any

#: Seconds between :func:`follow`'s reads of the count.
FOLLOW_PERIOD = 0.25


def progress_bar(total: int, desc: str, unit: str, *, quiet: bool = False) -> Any | None:
    """A tqdm bar on stderr, or ``None`` when ``quiet`` or stderr is not a terminal.

    Args:
        total: Number of steps.
        desc: Label.
        unit: What a step is (``slice``, ``design``).
        quiet: Never show one.
    """
    if quiet or not sys.stderr.isatty():
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, leave=False)


@contextlib.contextmanager
def follow(bar: Any | None, counter: Any) -> Iterator[None]:
    """Within the block, show ``counter.value`` (a count other processes or threads
    advance: :func:`closedchain.processes.tick`) on ``bar`` every :data:`FOLLOW_PERIOD`
    seconds -- its clock keeps running while no task finishes -- and close the bar after;
    nothing without a bar."""
    if bar is None:
        yield
        return
    stop = threading.Event()

    def show() -> None:
        bar.n = counter.value
        bar.refresh()

    def run() -> None:
        while not stop.wait(FOLLOW_PERIOD):
            show()

    thread = threading.Thread(target=run, daemon=True, name="closedchain-progress")
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join()
        show()
        bar.close()
