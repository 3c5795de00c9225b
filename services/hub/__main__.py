"""``python -m services.hub [--listen tcp/127.0.0.1:7447] [--config file.json5]
[--identity DIR/hub | --insecure]``: run the hub."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from shared.contract.session import RUST_LOG_DEFAULT
from shared.contract.topics import DEFAULT_PREFIX
from shared.security.audit import audit_log_filter
from shared.service.lifecycle import configure_logging
from shared.service.runtime import serve

from .hub import HubConfig, HubRefused, log, run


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
        "tcp/127.0.0.1:7447 (with --identity, hub-secure.json5: tls/127.0.0.1:7447)",
    )
    parser.add_argument("--config", type=Path, help="Zenoh json5 config replacing hub.json5")
    parser.add_argument("--prefix", default=DEFAULT_PREFIX, help="topic prefix of the system")
    parser.add_argument(
        "--identity",
        type=Path,
        metavar="DIR",
        help="the hub's identity (pbd secure init): TLS with mutual authentication and access "
        "control (deploy/zenoh/hub-secure.json5, docs/security.md)",
    )
    parser.add_argument(
        "--insecure",
        action="store_true",
        help="allow plain TCP beyond loopback: anyone on the network can then move the arm",
    )
    parser.add_argument(
        "--no-audit",
        dest="audit",
        action="store_false",
        help="with --identity: do not log the refusals of the access control",
    )
    parser.add_argument("--log-level", default="INFO", help="DEBUG, INFO, WARNING…")
    args = parser.parse_args(argv)
    configure_logging(args.log_level)
    return HubConfig(
        listen=tuple(args.listen),
        config_file=args.config,
        prefix=args.prefix,
        identity=args.identity,
        insecure=args.insecure,
        audit=args.audit,
    )


def main(argv: list[str] | None = None) -> int:
    """Run the hub until SIGINT or SIGTERM; returns the exit status."""
    config = parse_args(argv)
    if config.identity is not None and config.audit:
        # Read by Zenoh's logger when serve() starts it.
        os.environ["RUST_LOG"] = audit_log_filter(os.environ.get("RUST_LOG", RUST_LOG_DEFAULT))
    return serve("hub", config, run, log, refused=(HubRefused,))


if __name__ == "__main__":
    raise SystemExit(main())
