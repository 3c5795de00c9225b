"""What the ``pbd`` commands that talk to a running system share: the hub options and the cell.

Every such command is a short-lived client of the hub that ``make up`` starts, through the
client API (:mod:`shared.client`): the command parses, calls the client and prints, so the two
cannot drift. Unlike services they do not wait for the hub: without one they fail in one line
within ``--connect-timeout``.
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from shared.client import DEFAULT_ENDPOINT, DEFAULT_SECURE_ENDPOINT, Cell, connect
from shared.contract.topics import DEFAULT_PREFIX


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
def connected(args: argparse.Namespace) -> Iterator[Cell]:
    """The cell (a client session of the hub) for the command-line options; its errors are
    the one-line errors ``pbd`` prints."""
    with connect(
        args.connect,
        identity=args.identity,
        prefix=args.prefix,
        timeout_s=getattr(args, "timeout", None) or 10.0,
        connect_timeout_s=args.connect_timeout,
    ) as cell:
        yield cell
