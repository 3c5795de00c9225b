"""Latest-wins hand-over between a Zenoh callback and a worker thread, a rate limiter, and a
throttle for repeated warnings.

A scene stream can arrive far faster than the simulation can use it (a burst of 1,000 updates
takes the hub milliseconds). Queueing them would make the engine answer ever older scenes; the
slot keeps only the newest one, so whatever the worker picks up next is the current scene.
"""

from __future__ import annotations

import threading
import time
from typing import Generic, TypeVar

T = TypeVar("T")


class LatestSlot(Generic[T]):
    """One value, overwritten by every :meth:`put`; :meth:`take` empties it.

    ``received`` counts every put, ``superseded`` those overwritten before anyone took them.
    Thread-safe; :meth:`put` never blocks for long (callbacks must return quickly).
    """

    def __init__(self) -> None:
        self._value: T | None = None
        self._skipped = 0  # values overwritten since the last take
        self._cond = threading.Condition()
        self.received = 0
        self.superseded = 0

    def put(self, value: T) -> None:
        """Store ``value`` in place of any value not taken yet, and wake a waiting worker."""
        with self._cond:
            if self._value is not None:
                self.superseded += 1
                self._skipped += 1
            self._value = value
            self.received += 1
            self._cond.notify_all()

    def take(self) -> tuple[T, int] | None:
        """The newest value and how many older ones it replaced since the last take; None if
        nothing arrived since then."""
        with self._cond:
            if self._value is None:
                return None
            taken = (self._value, self._skipped)
            self._value, self._skipped = None, 0
            return taken

    def wait(self, timeout_s: float) -> bool:
        """Block until a value is waiting or ``timeout_s`` [s] passed; True if one is waiting."""
        with self._cond:
            if self._value is None and timeout_s > 0:
                self._cond.wait(timeout_s)
            return self._value is not None

    def wake(self) -> None:
        """Wake a waiting worker without a value (to stop it, or to make it look again)."""
        with self._cond:
            self._cond.notify_all()


class RateLimiter:
    """At most ``max_hz`` events per second: an event is due once 1/max_hz [s] passed since the
    last one. ``max_hz`` ≤ 0 switches the limit off (tests)."""

    def __init__(self, max_hz: float) -> None:
        self.interval_s = 1.0 / max_hz if max_hz > 0 else 0.0
        self._last = -float("inf")

    def wait_s(self, now: float | None = None) -> float:
        """How long until the next event is allowed [s]; 0 when it is allowed now."""
        now = time.monotonic() if now is None else now
        return max(0.0, self._last + self.interval_s - now)

    def mark(self, now: float | None = None) -> None:
        """Record that an event happened at ``now`` (monotonic time [s])."""
        self._last = time.monotonic() if now is None else now
