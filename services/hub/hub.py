"""Run the hub: a Zenoh session in router mode, alive until a stop event is set.

A Python router is a complete hub for clients, peers and other routers, so local runs and CI need
no ``zenohd`` binary; robot PCs may run ``zenohd`` with the same deploy/zenoh/hub.json5 instead.
The hub declares the liveliness token ``<prefix>/alive/hub``: clients wait on it to know that the
hub routes.
"""

from __future__ import annotations

import logging
import threading
from dataclasses import dataclass
from pathlib import Path

import zenoh

from shared.contract.session import load_config
from shared.contract.topics import DEFAULT_PREFIX, Topics

log = logging.getLogger("services.hub")


@dataclass(frozen=True)
class HubConfig:
    """How the hub runs.

    Attributes:
        listen: endpoints to listen on, e.g. ``("tcp/127.0.0.1:7447",)``; empty keeps the
            config file's (loopback port 7447).
        config_file: a json5 Zenoh config replacing deploy/zenoh/hub.json5, or None.
        prefix: topic prefix of the system (names the liveliness token).
    """

    listen: tuple[str, ...] = ()
    config_file: Path | None = None
    prefix: str = DEFAULT_PREFIX


def run(config: HubConfig, stop: threading.Event) -> None:
    """Route until ``stop`` is set, then close the session (undeclaring the token)."""
    zconf = load_config(config.config_file or "hub", listen=config.listen)
    token_key = Topics(config.prefix).alive("hub")
    with zenoh.open(zconf) as session, session.liveliness().declare_token(token_key):
        log.info(
            "hub ready: zid %s, listening on %s", session.zid(), zconf.get_json("listen/endpoints")
        )
        stop.wait()
        log.info("hub stopping")
    log.info("hub stopped")
