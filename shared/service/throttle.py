"""Throttled warnings: the same complaint from a fast loop at most once per period."""

from __future__ import annotations

import logging
import threading
import time

from .text import one_line


class Throttle:
    """Log a warning of one kind at most once per ``period_s`` [s]: scene streams run at camera
    rate and robot states at 100 Hz, and the same complaint 30 times a second would drown the log.

    Thread-safe: callbacks, workers and state loops share one.
    """

    def __init__(self, logger: logging.Logger, period_s: float = 5.0) -> None:
        self.logger = logger
        self.period_s = period_s
        self._last: dict[str, float] = {}
        self._lock = threading.Lock()

    def warn(self, kind: str, message: str, level: int = logging.WARNING) -> None:
        """Log ``message`` (at ``level``, on one bounded line: it may quote a hostile input)
        unless one of ``kind`` went out less than ``period_s`` ago."""
        now = time.monotonic()
        with self._lock:
            if now - self._last.get(kind, -float("inf")) < self.period_s:
                return
            self._last[kind] = now
        self.logger.log(level, "%s", one_line(message))
