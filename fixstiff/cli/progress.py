"""Progress on long work: rich bars on stderr that appear only when the work has run
past :data:`DELAY` seconds, only on a terminal, and never with ``-q`` or ``--json``
(the caller passes ``enabled``).  Short runs and pipes see nothing.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Iterable, Iterator
from typing import Any, TypeVar

#: Seconds of work before a bar appears (shorter work would only flash one).
DELAY = 1.0

T = TypeVar("T")


def wanted(quiet: bool = False) -> bool:
    """Progress is shown: not quiet, and stderr is a terminal."""
    return not quiet and sys.stderr.isatty()


class Progress:
    """A bar (``total`` known) or a pulsing bar (``total`` None) on stderr.

    Use as a context manager; :meth:`update` or :meth:`track` report work done.  For
    work without callbacks (a mesh loading) the bar starts itself from a timer thread
    after ``delay`` seconds.
    """

    def __init__(
        self, description: str, total: int | None = None, *, enabled: bool, delay: float = DELAY
    ) -> None:
        self.description, self.total, self.enabled, self.delay = description, total, enabled, delay
        self.t0 = time.perf_counter()
        self._bar: Any = None  # rich.progress.Progress once shown
        self._task: Any = None
        self._done = 0
        self._lock = threading.Lock()
        self._timer: threading.Timer | None = None

    def __enter__(self) -> Progress:
        self.t0 = time.perf_counter()
        if self.enabled:
            self._timer = threading.Timer(self.delay, self._start)
            self._timer.daemon = True
            self._timer.start()
        return self

    def __exit__(self, *exc) -> None:
        if self._timer is not None:
            self._timer.cancel()
        with self._lock:
            if self._bar is not None:
                self._bar.stop()
                self._bar = None

    def _start(self) -> None:
        from rich.markup import escape
        from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

        from fixstiff.cli.app import console

        with self._lock:
            if self._bar is not None or not self.enabled:
                return
            columns = [TextColumn(escape(self.description)), BarColumn(), TimeElapsedColumn()]
            if self.total is not None:
                columns.insert(2, TextColumn("{task.completed}/{task.total}"))
            self._bar = Progress(*columns, console=console(stderr=True), transient=True)
            self._bar.start()
            self._task = self._bar.add_task("", total=self.total, completed=self._done)

    def update(self, done: int, total: int | None = None) -> None:
        """``done`` units of ``total`` (the callback signature of :func:`fixstiff.sweep.sweep`)."""
        self._done = done
        if total is not None:
            self.total = total
        with self._lock:
            if self._bar is not None:
                self._bar.update(self._task, completed=done, total=self.total)

    __call__ = update

    def track(self, items: Iterable[T]) -> Iterator[T]:
        for n, item in enumerate(items):
            self.update(n)
            yield item
        self.update(self._done + 1)
