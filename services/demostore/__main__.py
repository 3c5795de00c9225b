"""``python -m services.demostore [--db recordings/demos.sqlite] [--connect ENDPOINT]``."""

from __future__ import annotations

import argparse
from pathlib import Path

from shared.contract.topics import DEFAULT_PREFIX
from shared.service.lifecycle import add_client_arguments, client_options, configure_logging
from shared.service.runtime import serve

from .service import DemostoreConfig, log, run


def parse_args(argv: list[str] | None = None) -> DemostoreConfig:
    """The demostore's configuration from the command line."""
    defaults = DemostoreConfig()
    parser = argparse.ArgumentParser(
        prog="python -m services.demostore",
        description="Serve versioned demonstrations from SQLite over Zenoh queryables.",
    )
    parser.add_argument("--db", type=Path, default=defaults.db, help="SQLite file of the store")
    add_client_arguments(parser, DEFAULT_PREFIX)
    args = parser.parse_args(argv)
    configure_logging(args.log_level)
    return DemostoreConfig(
        db=args.db,
        **client_options(args),
    )


def main(argv: list[str] | None = None) -> int:
    """Run the demostore until SIGINT or SIGTERM; returns the exit status."""
    return serve("demostore", parse_args(argv), run, log)


if __name__ == "__main__":
    raise SystemExit(main())
