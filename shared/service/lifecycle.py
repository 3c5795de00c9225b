"""How every service starts and stops: the main thread waits on an Event set by SIGINT/SIGTERM.

Zenoh ignores Ctrl-C while the main thread is blocked in ``recv()`` or a ``get``, so services keep
the main thread in ``Event.wait`` and do their work in callbacks and worker threads; the signal
handler only sets the event, and the main thread then closes the session.
"""

from __future__ import annotations

import argparse
import logging
import signal
import threading
from dataclasses import dataclass
from pathlib import Path
from types import FrameType
from typing import Any

from shared.contract.topics import DEFAULT_PREFIX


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
