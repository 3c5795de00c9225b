"""``python -m services.demostore [--db recordings/demos.sqlite] [--connect ENDPOINT]``."""

from __future__ import annotations

import argparse
from pathlib import Path

import zenoh

from shared.contract.lifecycle import add_client_arguments, configure_logging, stop_on_signals
from shared.contract.topics import DEFAULT_PREFIX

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
        connect=tuple(args.connect),
        prefix=args.prefix,
        connect_timeout_s=args.connect_timeout,
    )


def main(argv: list[str] | None = None) -> int:
    """Run the demostore until SIGINT or SIGTERM; returns the exit status."""
    config = parse_args(argv)
    zenoh.init_log_from_env_or("error")
    stop = stop_on_signals(log)
    log.info("starting demostore: %s", config)
    try:
        run(config, stop)
    except zenoh.ZError as exc:  # e.g. no hub within --connect-timeout: one line, no traceback
        log.error("demostore failed: %s", str(exc).split(" at /")[0])
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
