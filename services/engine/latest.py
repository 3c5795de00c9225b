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
    """At most ``max_hz`` events per second on average, with bursts of at most ``burst``: a token
    bucket. ``max_hz`` ≤ 0 switches the limit off (tests).

    A strict minimum interval of 1/max_hz would delay the answer to a scene stream arriving at
    exactly ``max_hz`` (a 30 Hz camera) whenever one answer comes a little earlier than the last:
    measured end to end at n = 1,000, p50 23 ms against 9.5 ms without a limit. The bucket lets
    such jitter through and still holds the long-run rate (docs/performance.md).
    """

    def __init__(self, max_hz: float, burst: float = 2.0) -> None:
        self.rate = max(max_hz, 0.0)  # [1/s]
        self.burst = burst
        self._tokens = burst
        self._at = -float("inf")  # monotonic time [s] of the token count

    def _refill(self, now: float) -> float:
        if self._at == -float("inf"):
            return self.burst
        return min(self.burst, self._tokens + (now - self._at) * self.rate)

    def wait_s(self, now: float | None = None) -> float:
        """How long until the next event is allowed [s]; 0 when it is allowed now."""
        if self.rate == 0.0:
            return 0.0
        now = time.monotonic() if now is None else now
        return max(0.0, (1.0 - self._refill(now)) / self.rate)

    def mark(self, now: float | None = None) -> None:
        """Record that an event happened at ``now`` (monotonic time [s])."""
        if self.rate == 0.0:
            return
        now = time.monotonic() if now is None else now
        self._tokens = self._refill(now) - 1.0
        self._at = now
