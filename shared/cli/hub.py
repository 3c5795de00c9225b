"""What the ``pbd`` commands that talk to a running system share: the hub options and session.

Tools are short-lived Zenoh clients of the hub that ``make up`` starts. Unlike services they do
not wait for the hub: without one they fail in one line within ``--connect-timeout``.
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import zenoh

from shared.contract.session import (
    QueryTimeout,
    ServiceError,
    ServiceUnavailable,
    init_rust_logging,
    load_config,
)
from shared.contract.topics import DEFAULT_PREFIX, Topics
from shared.security.identity import SecurityError

from .console import UsageError

#: Where ``make up`` starts the hub; ``--connect`` or ``$PBD_CONNECT`` choose another.
DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"

#: Where ``make up SECURE=1`` starts it (the default with an identity).
DEFAULT_SECURE_ENDPOINT = "tls/127.0.0.1:7447"


def add_arguments(parser: argparse.ArgumentParser, timeout: bool = True) -> None:
    """``--connect``, ``--identity``, ``--prefix``, ``--connect-timeout`` and (if ``timeout``)
    ``--timeout``."""
    parser.add_argument(
        "--connect",
        default=os.environ.get("PBD_CONNECT") or None,
        metavar="ENDPOINT",
        help=f"the hub (default: $PBD_CONNECT or {DEFAULT_ENDPOINT}; "
        f"with an identity {DEFAULT_SECURE_ENDPOINT})",
    )
    parser.add_argument(
        "--identity",
        type=Path,
        default=os.environ.get("PBD_IDENTITY") or None,
        metavar="DIR",
        help="the operator's identity for a secure hub (pbd secure init; default: "
        "$PBD_IDENTITY; make up SECURE=1 prints it)",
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
    identity = args.identity
    endpoint = args.connect or (DEFAULT_ENDPOINT if identity is None else DEFAULT_SECURE_ENDPOINT)
    try:
        config = load_config(
            "client", connect=[endpoint], connect_timeout_s=args.connect_timeout, identity=identity
        )
    except SecurityError as exc:
        raise UsageError(str(exc)) from None
    try:
        session = zenoh.open(config)
    except zenoh.ZError:
        if identity is None and endpoint.startswith("tls/"):
            raise UsageError(
                f"no hub at {endpoint}: TLS needs --identity (or PBD_IDENTITY)"
            ) from None
        if identity is None:
            raise UsageError(f"no hub at {endpoint} (start it with make up)") from None
        raise UsageError(
            f"no hub at {endpoint} accepts identity {identity} (is the hub up, with the "
            "same CA, and does its certificate name that host?)"
        ) from None
    with session:
        try:
            yield session, Topics(args.prefix)
        except ServiceUnavailable as exc:
            if identity is None or isinstance(exc, QueryTimeout):
                raise UsageError(str(exc)) from exc
            # The hub drops what an identity may not do without a word: say it may be that.
            raise UsageError(
                f"{exc}; or the hub's access control refused it to identity {identity}"
            ) from exc
        except ServiceError as exc:
            raise UsageError(str(exc)) from exc
