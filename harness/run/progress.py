"""Progress bar with ETA for long runs (rich), shown only on a terminal and not with ``--quiet``."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn


@contextmanager
def progress_bar(label: str, total: float, quiet: bool = False, min_seconds: float = 2.0
                 ) -> Iterator[Callable[[float, float], None]]:
    """Yield ``update(done, total)``. The bar appears after ``min_seconds`` so short runs stay silent."""
    if quiet or not sys.stderr.isatty():
        yield lambda done, tot: None
        return
    start = time.perf_counter()
    prog = Progress(TextColumn("[bold]{task.description}"), BarColumn(), TextColumn("{task.percentage:>5.1f}%"),
                    TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(), transient=True)
    task = prog.add_task(label, total=total)
    started = False

    def update(done: float, tot: float) -> None:
        nonlocal started
        if not started and time.perf_counter() - start >= min_seconds:
            prog.start()
            started = True
        prog.update(task, completed=done, total=tot)

    try:
        yield update
    finally:
        if started:
            prog.stop()
