"""``python -m services.hub [--listen tcp/127.0.0.1:7447] [--config file.json5]``: run the hub."""

from __future__ import annotations

import argparse
from pathlib import Path

import zenoh

from shared.contract.lifecycle import configure_logging, stop_on_signals
from shared.contract.topics import DEFAULT_PREFIX

from .hub import HubConfig, log, run


def parse_args(argv: list[str] | None = None) -> HubConfig:
    """The hub's configuration from the command line."""
    parser = argparse.ArgumentParser(
        prog="python -m services.hub",
        description="Run the hub: the Zenoh router every service connects to.",
    )
    parser.add_argument(
        "--listen",
        action="append",
        default=[],
        metavar="ENDPOINT",
        help="endpoint to listen on (repeatable); default from deploy/zenoh/hub.json5: "
        "tcp/127.0.0.1:7447",
    )
    parser.add_argument("--config", type=Path, help="Zenoh json5 config replacing hub.json5")
    parser.add_argument("--prefix", default=DEFAULT_PREFIX, help="topic prefix of the system")
    parser.add_argument("--log-level", default="INFO", help="DEBUG, INFO, WARNING…")
    args = parser.parse_args(argv)
    configure_logging(args.log_level)
    return HubConfig(listen=tuple(args.listen), config_file=args.config, prefix=args.prefix)


def main(argv: list[str] | None = None) -> int:
    """Run the hub until SIGINT or SIGTERM; returns the exit status."""
    config = parse_args(argv)
    zenoh.init_log_from_env_or("error")
    stop = stop_on_signals(log)
    log.info("starting hub: %s", config)
    try:
        run(config, stop)
    except zenoh.ZError as exc:  # e.g. the port is taken: say so in one line, no traceback
        log.error("hub failed: %s", str(exc).split(" at /")[0])
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
