"""A typed subscription: messages of one class as they arrive, to iterate, poll or call back.

Zenoh delivers samples on its own thread. A :class:`Subscription` decodes each one there into
its message class and either hands it to the caller's callback (still on Zenoh's thread: keep it
short, never call back into the cell from it and block) or queues it for :meth:`get` and
iteration on the caller's thread. Waits poll every :data:`POLL_S`, so Ctrl-C reaches a main
thread that waits (a thread blocked inside Zenoh would not see it). ``latest`` keeps only the
newest message (pose streams: latest wins); otherwise the queue holds up to ``depth`` and drops
the oldest beyond.
"""

from __future__ import annotations

import collections
import threading
import time
from collections.abc import Callable, Iterator
from typing import Generic, TypeVar

import zenoh

from shared.contract.codec import DecodeError, Message, decode

from .errors import Timeout

T = TypeVar("T")
M = TypeVar("M", bound=Message)

#: How often a waiting :meth:`Subscription.get` looks at its queue [s].
POLL_S = 0.02


class Subscription(Generic[T]):
    """Messages on one key, decoded to ``T`` (see the module docstring).

    Attributes:
        decode_errors: payloads that were no valid message (skipped), counted.
    """

    def __init__(
        self,
        session: zenoh.Session,
        key: str,
        convert: Callable[[bytes, float], T],
        *,
        callback: Callable[[T], None] | None = None,
        latest: bool = False,
        depth: int = 1000,
        on_close: Callable[[Subscription[T]], None] | None = None,
    ) -> None:
        self._convert = convert
        self._callback = callback
        self._items: collections.deque[T] = collections.deque(maxlen=1 if latest else depth)
        self._ready = threading.Condition()
        self._on_close = on_close
        self._closed = False
        self.decode_errors = 0
        self._sub = session.declare_subscriber(key, self._on_sample)

    def _on_sample(self, sample: zenoh.Sample) -> None:
        try:
            item = self._convert(sample.payload.to_bytes(), time.time())
        except DecodeError:
            self.decode_errors += 1
            return
        if self._callback is not None:
            self._callback(item)
            return
        with self._ready:
            self._items.append(item)
            self._ready.notify_all()

    def get(self, timeout_s: float) -> T | None:
        """The next message, waiting up to ``timeout_s`` [s]; None if none came."""
        deadline = time.monotonic() + timeout_s
        with self._ready:
            while not self._items:
                left = deadline - time.monotonic()
                if left <= 0.0 or self._closed:
                    return None
                self._ready.wait(min(left, POLL_S))
            return self._items.popleft()

    def next(self, timeout_s: float) -> T:
        """The next message within ``timeout_s`` [s], else :class:`Timeout`."""
        item = self.get(timeout_s)
        if item is None:
            raise Timeout(f"no message within {timeout_s:g} s")
        return item

    def drain(self) -> list[T]:
        """Every queued message, oldest first, without waiting."""
        with self._ready:
            items = list(self._items)
            self._items.clear()
        return items

    def iterate(self, timeout_s: float) -> Iterator[T]:
        """Messages as they arrive; ends when none came for ``timeout_s`` [s]."""
        while (item := self.get(timeout_s)) is not None:
            yield item

    def close(self) -> None:
        """Stop receiving (idempotent); the cell closes what is still open when it closes."""
        with self._ready:
            if self._closed:
                return
            self._closed = True
            self._ready.notify_all()
        self._sub.undeclare()  # type: ignore[no-untyped-call]
        if self._on_close is not None:
            self._on_close(self)

    def __enter__(self) -> Subscription[T]:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def decoder(cls: type[M]) -> Callable[[bytes, float], M]:
    """A converter that decodes a payload to ``cls`` (the arrival time is not kept)."""

    def convert(payload: bytes, arrived: float) -> M:
        return decode(payload, cls)

    return convert
