"""A progress bar on stderr without a dependency: ``[#####-----] 120/400 particles ETA 1m05s``.

On a terminal the bar redraws in place (carriage return); otherwise (a log file, a pipe) it prints
a line at every tenth of the work, so logs stay short.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

_WIDTH = 30


def _clock(seconds: float) -> str:
    s = round(seconds)
    return f"{s // 3600}h{s % 3600 // 60:02d}m" if s >= 3600 else f"{s // 60}m{s % 60:02d}s"


class ProgressBar:
    """Callable as ``bar(done, total, label)`` (a :data:`shared.evaluation.protocol.Progress`)."""

    def __init__(self, stream: TextIO | None = None) -> None:
        self.stream = sys.stderr if stream is None else stream
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.start = time.perf_counter()
        self._tenth = -1

    def __call__(self, done: int, total: int, label: str) -> None:
        if total <= 0:
            return
        elapsed = time.perf_counter() - self.start
        eta = elapsed / done * (total - done) if done else 0.0
        filled = _WIDTH * done // total
        line = (
            f"[{'#' * filled}{'-' * (_WIDTH - filled)}] {done}/{total} {label} "
            f"elapsed {_clock(elapsed)} ETA {_clock(eta)}"
        )
        if self.tty:
            end = "\n" if done == total else ""
            self.stream.write(f"\r{line:<90}{end}")
            self.stream.flush()
            return
        tenth = 10 * done // total
        if tenth != self._tenth:
            self._tenth = tenth
            self.stream.write(line + "\n")
            self.stream.flush()
