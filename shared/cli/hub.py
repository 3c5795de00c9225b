"""What the ``pbd`` commands that talk to a running system share: the hub options and session.

Tools are short-lived Zenoh clients of the hub that ``make up`` starts. Unlike services they do
not wait for the hub: without one they fail in one line within ``--connect-timeout``.
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Iterator
from contextlib import contextmanager

import zenoh

from shared.contract.session import ServiceError, init_rust_logging, load_config
from shared.contract.topics import DEFAULT_PREFIX, Topics

from .console import UsageError

#: Where ``make up`` starts the hub; ``--connect`` or ``$PBD_CONNECT`` choose another.
DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"


def add_arguments(parser: argparse.ArgumentParser, timeout: bool = True) -> None:
    """``--connect``, ``--prefix``, ``--connect-timeout`` and (if ``timeout``) ``--timeout``."""
    parser.add_argument(
        "--connect",
        default=os.environ.get("PBD_CONNECT", DEFAULT_ENDPOINT),
        metavar="ENDPOINT",
        help=f"the hub (default: $PBD_CONNECT or {DEFAULT_ENDPOINT})",
    )
    parser.add_argument("--prefix", default=DEFAULT_PREFIX, help="topic prefix of the system")
    parser.add_argument(
        "--connect-timeout",
        type=float,
        default=1.0,
        metavar="S",
        help="give up when the hub does not answer within S seconds (default 1)",
    )
    if not timeout:
        return
    parser.add_argument(
        "--timeout",
        type=float,
        default=10.0,
        metavar="S",
        help="longest wait for a service's answer [s] (default 10)",
    )


@contextmanager
def connected(args: argparse.Namespace) -> Iterator[tuple[zenoh.Session, Topics]]:
    """A client session of the hub and the topics; service failures become one-line errors."""
    init_rust_logging()
    config = load_config("client", connect=[args.connect], connect_timeout_s=args.connect_timeout)
    try:
        session = zenoh.open(config)
    except zenoh.ZError:
        raise UsageError(f"no hub at {args.connect} (start it with make up)") from None
    with session:
        try:
            yield session, Topics(args.prefix)
        except ServiceError as exc:
            raise UsageError(str(exc)) from exc
