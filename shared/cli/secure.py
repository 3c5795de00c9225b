"""``pbd secure init [--dir DIR] [--hub-name NAME ...] [--force]``: a local CA and identities.

Writes the CA and one identity per service and for the operator (shared/security/init.py has
the layout); ``make certs`` runs it with the default directory, which ``make up SECURE=1``
uses. Refuses a directory that holds identities unless ``--force`` (a new CA locks out every
host given the old one).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from shared.security.authority import HUB_NAMES_DEFAULT
from shared.security.identity import SecurityError
from shared.security.init import init_identities

from .console import UsageError
from .registry import Command

#: Where ``make certs`` and ``make up SECURE=1`` keep the identities (not committed).
DEFAULT_DIR = Path("recordings/identities")


def configure(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``pbd secure``."""
    sub = parser.add_subparsers(dest="action", metavar="ACTION", required=True)
    init = sub.add_parser("init", help="create a local CA and one identity per role")
    init.add_argument(
        "--dir", type=Path, default=DEFAULT_DIR, help=f"where to write (default {DEFAULT_DIR})"
    )
    init.add_argument(
        "--hub-name",
        action="append",
        default=[],
        metavar="NAME",
        help="a host name or address clients reach the hub at (repeatable; "
        f"{', '.join(HUB_NAMES_DEFAULT)} always)",
    )
    init.add_argument("--force", action="store_true", help="replace existing identities")


def run(args: argparse.Namespace) -> int:
    """Create the identities and say where they are."""
    try:
        identities = init_identities(args.dir, hub_names=args.hub_name, force=args.force)
    except SecurityError as exc:
        raise UsageError(str(exc)) from None
    print(f"CA: {args.dir / 'ca.pem'} (its key ca.key stays here)")
    for role, identity in identities.items():
        print(f"{role:<11} {identity.dir}/  (ca.pem cert.pem key.pem)")
    print(
        f"operator: export PBD_IDENTITY={identities['operator'].dir} PBD_CONNECT=tls/127.0.0.1:7447"
    )
    return 0


COMMAND = Command(name="secure", configure=configure, run=run)
