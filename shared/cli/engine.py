"""``pbd engine load NAME [--version V]``: make the running engine adapt a stored demonstration."""

from __future__ import annotations

import argparse

from . import hub
from .registry import Command


def configure(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``pbd engine``."""
    actions = parser.add_subparsers(
        dest="action", metavar="ACTION", required=True, parser_class=type(parser)
    )
    load = actions.add_parser("load", help="load a stored demonstration into the engine")
    load.add_argument("name", metavar="NAME", help="the demonstration's name in the store")
    load.add_argument("--version", type=int, help="a stored version (default: the latest)")
    hub.add_arguments(load)


def run(args: argparse.Namespace) -> int:
    """Ask the engine to load the demonstration; it fetches it from the demostore itself."""
    with hub.connected(args) as cell:
        loaded = cell.engine.load(args.name, args.version)
    print(f"engine: loaded {loaded.name} version {loaded.version}")
    return 0


COMMAND = Command(
    name="engine",
    configure=configure,
    run=run,
)
