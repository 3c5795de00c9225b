"""How every service starts and stops: the main thread waits on an Event set by SIGINT/SIGTERM.

Zenoh ignores Ctrl-C while the main thread is blocked in ``recv()`` or a ``get``, so services keep
the main thread in ``Event.wait`` and do their work in callbacks and worker threads; the signal
handler only sets the event, and the main thread then closes the session.

A signal sent to the process may be delivered to any of its threads (Zenoh's runtime has a
dozen). Python then runs its handler only when the main thread next executes bytecode, and a
main thread blocked in ``Event.wait()`` would not: the service ignored that SIGINT (seen in CI as a
hub that did not exit within 5 s; reproduced by sending SIGINT to one of a hub's other threads).
The event of :func:`stop_on_signals` therefore waits in slices of :data:`SIGNAL_POLL_S` on the
main thread, so that such a signal stops the service within that time.
"""

from __future__ import annotations

import argparse
import logging
import signal
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from types import FrameType
from typing import Any

from shared.contract.topics import DEFAULT_PREFIX

#: Longest the main thread sleeps without looking for a signal another thread caught [s].
SIGNAL_POLL_S = 0.2


class SignalStop(threading.Event):
    """The stop event of a service: on the main thread, :meth:`wait` wakes every
    :data:`SIGNAL_POLL_S` so that the interpreter runs a signal handler whose signal another
    thread received (the module docstring); elsewhere it is a plain :class:`threading.Event`."""

    def wait(self, timeout: float | None = None) -> bool:
        """Block until the event is set or ``timeout`` [s] passed (None: until set)."""
        if threading.current_thread() is not threading.main_thread():
            return super().wait(timeout)
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            left = SIGNAL_POLL_S if deadline is None else deadline - time.monotonic()
            if super().wait(min(max(left, 0.0), SIGNAL_POLL_S)):
                return True
            if deadline is not None and time.monotonic() >= deadline:
                return False


def stop_on_signals(logger: logging.Logger | None = None) -> threading.Event:
    """An Event set on SIGINT or SIGTERM; call from the main thread before opening a session."""
    stop = SignalStop()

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


def add_client_arguments(parser: argparse.ArgumentParser, prefix_default: str) -> None:
    """The options every client service takes: ``--connect`` (repeatable), ``--prefix``,
    ``--connect-timeout`` [s], ``--identity`` and ``--log-level``."""
    parser.add_argument(
        "--connect",
        action="append",
        default=[],
        metavar="ENDPOINT",
        help="hub endpoint (repeatable); default from deploy/zenoh/client.json5: "
        "tcp/127.0.0.1:7447",
    )
    parser.add_argument("--prefix", default=prefix_default, help="topic prefix of the system")
    parser.add_argument(
        "--connect-timeout",
        type=float,
        default=None,
        metavar="SECONDS",
        help="give up if the hub is not reachable within this time (default: wait forever)",
    )
    parser.add_argument(
        "--identity",
        type=Path,
        default=None,
        metavar="DIR",
        help="this service's identity (pbd secure init): TLS to the secure hub with its "
        "certificate; none: plain TCP (docs/security.md)",
    )
    parser.add_argument("--log-level", default="INFO", help="DEBUG, INFO, WARNING…")


@dataclass(frozen=True)
class ClientConfig:
    """What every client service's configuration starts with: the options of
    :func:`add_client_arguments` (a service's config dataclass extends it).

    Attributes:
        connect: hub endpoints; empty keeps deploy/zenoh/client.json5's (tcp/127.0.0.1:7447).
        prefix: topic prefix of the system.
        connect_timeout_s: how long to wait for the hub at start [s]; None waits forever.
        identity: the identity directory (``pbd secure init``) for TLS to a secure hub;
            None: plain TCP.
    """

    connect: tuple[str, ...] = ()
    prefix: str = DEFAULT_PREFIX
    connect_timeout_s: float | None = None
    identity: Path | None = None


def client_options(args: argparse.Namespace) -> dict[str, Any]:
    """The :class:`ClientConfig` fields from arguments parsed with :func:`add_client_arguments`
    (keywords for a service's config)."""
    return {
        "connect": tuple(args.connect),
        "prefix": args.prefix,
        "connect_timeout_s": args.connect_timeout,
        "identity": args.identity,
    }
