"""Time sources for drivers: the wall clock, or a manual clock that tests and simulations step."""

from __future__ import annotations

import time
from collections.abc import Callable

#: A clock returns the current time [s]; only differences between its readings matter.
Clock = Callable[[], float]


def monotonic_clock() -> float:
    """The system's monotonic clock [s] (never jumps back when the wall time is set)."""
    return time.monotonic()


class ManualClock:
    """A clock that only moves when told to: deterministic drivers without threads or sleeps."""

    def __init__(self, start: float = 0.0) -> None:
        self._now = float(start)

    def __call__(self) -> float:
        return self._now

    def advance(self, dt: float) -> float:
        """Move the clock forward by ``dt`` ≥ 0 seconds; returns the new time [s]."""
        if not dt >= 0.0:
            raise ValueError(f"a clock only moves forward: dt must be ≥ 0 s, got {dt!r}")
        self._now += float(dt)
        return self._now
