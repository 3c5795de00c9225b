"""How every service starts and stops: the main thread waits on an Event set by SIGINT/SIGTERM.

Zenoh ignores Ctrl-C while the main thread is blocked in ``recv()`` or a ``get``, so services keep
the main thread in ``Event.wait`` and do their work in callbacks and worker threads; the signal
handler only sets the event, and the main thread then closes the session.
"""

from __future__ import annotations

import logging
import signal
import threading
from types import FrameType


def stop_on_signals(logger: logging.Logger | None = None) -> threading.Event:
    """An Event set on SIGINT or SIGTERM; call from the main thread before opening a session."""
    stop = threading.Event()

    def handle(signum: int, _frame: FrameType | None) -> None:
        if logger is not None:
            logger.info("received %s, stopping", signal.Signals(signum).name)
        stop.set()

    signal.signal(signal.SIGINT, handle)
    signal.signal(signal.SIGTERM, handle)
    return stop


def configure_logging(level: str = "INFO") -> None:
    """One log format for every service (stderr; ``make logs`` and tests read it)."""
    logging.basicConfig(
        level=level.upper(), format="%(asctime)s %(levelname)s %(name)s: %(message)s"
    )
