"""Run the hub: a Zenoh session in router mode, alive until a stop event is set.

A Python router is a complete hub for clients, peers and other routers, so local runs and CI need
no ``zenohd`` binary; robot PCs may run ``zenohd`` with the same deploy/zenoh/hub.json5 instead.
The hub declares the liveliness token ``<prefix>/alive/hub``: clients wait on it to know that the
hub routes.

With an identity the hub runs deploy/zenoh/hub-secure.json5: TLS only, every client shows a
certificate of the system's CA, and access control by the certificate's common name. Without
one it refuses to listen beyond loopback unless told ``--insecure``, and then says so at every
start. Either way it logs every session that opens or closes with the identity it showed, so
the log says who was connected when (docs/security.md).
"""

from __future__ import annotations

import json
import logging
import threading
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import zenoh

from shared.contract.session import load_config
from shared.contract.topics import DEFAULT_PREFIX, Topics
from shared.errors import PbdError
from shared.security.audit import RefusalAudit, audit_refusals
from shared.security.exposure import exposed_plain
from shared.security.profiles import retarget_prefix
from shared.security.refusals import SUMMARY_PERIOD_S

log = logging.getLogger("services.hub")


class HubRefused(PbdError):
    """The hub will not run as configured (an exposed endpoint without TLS)."""


@dataclass(frozen=True)
class HubConfig:
    """How the hub runs.

    Attributes:
        listen: endpoints to listen on, e.g. ``("tcp/127.0.0.1:7447",)``; empty keeps the
            config file's (loopback port 7447).
        config_file: a json5 Zenoh config replacing deploy/zenoh/hub.json5, or None.
        prefix: topic prefix of the system (names the liveliness token and, with an identity,
            the key expressions of the access control).
        identity: the hub's identity directory (``pbd secure init``): TLS, mutual
            authentication and access control; None: plain TCP.
        insecure: listen beyond loopback without TLS all the same (a warning at every start).
        audit: with an identity, log each refusal of the access control once, with the
            identity refused (costs a TRACE line of Zenoh's per routed message, measured in
            docs/security.md).
    """

    listen: tuple[str, ...] = ()
    config_file: Path | None = None
    prefix: str = DEFAULT_PREFIX
    identity: Path | None = None
    insecure: bool = False
    audit: bool = True


def hub_zenoh_config(config: HubConfig) -> zenoh.Config:
    """The router's Zenoh config; raises :class:`HubRefused` for plain TCP beyond loopback."""
    zconf = load_config(config.config_file or "hub", listen=config.listen, identity=config.identity)
    endpoints = [str(e) for e in json.loads(zconf.get_json("listen/endpoints"))]
    exposed = exposed_plain(endpoints)
    if exposed and not config.insecure:
        raise HubRefused(
            f"listen endpoint {exposed[0]} reaches beyond this machine without TLS: give the "
            "hub an identity (--identity DIR/hub, see pbd secure init) or --insecure"
        )
    if exposed:
        log.warning(
            "INSECURE: listening on %s without TLS or access control (--insecure): anyone on "
            "that network can publish trajectories and command the robot",
            ", ".join(exposed),
        )
    if config.identity is not None:
        retarget_prefix(zconf, config.prefix)
    return zconf


def _link_logger(audit: RefusalAudit | None) -> Callable[[zenoh.LinkEvent], None]:
    def on_link(event: zenoh.LinkEvent) -> None:
        link = event.link
        what = "opened" if event.kind == zenoh.SampleKind.PUT else "closed"
        who = link.auth_identifier or "no identity"
        if audit is not None and link.auth_identifier:
            audit.know(str(link.zid), link.auth_identifier)
        log.info("session %s: %s (zid %s, %s)", what, who, link.zid, link.dst)

    return on_link


def run(config: HubConfig, stop: threading.Event) -> None:
    """Route until ``stop`` is set, then close the session (undeclaring the token)."""
    zconf = hub_zenoh_config(config)
    audit = audit_refusals(log) if config.identity is not None and config.audit else None
    token_key = Topics(config.prefix).alive("hub")
    # The listener is undeclared before the session closes: a live callback would hang the exit.
    # history=True: a client waiting for the hub (the launcher starts the store at once) may link
    # between the open and this declaration; its session is then reported, not missed.
    with (
        zenoh.open(zconf) as session,
        session.liveliness().declare_token(token_key),
        session.info.declare_link_events_listener(_link_logger(audit), history=True),
    ):
        log.info(
            "hub ready: zid %s, listening on %s%s",
            session.zid(),
            zconf.get_json("listen/endpoints"),
            "" if config.identity is None else " (TLS, mutual authentication, access control)",
        )
        # The refusal log's summaries of what it did not log one by one, at their period.
        while not stop.wait(SUMMARY_PERIOD_S if audit is not None else None):
            for summary in audit.due() if audit is not None else ():
                log.warning("%s", summary.line())
        log.info("hub stopping")
    log.info("hub stopped")
