"""Helpers for the security tests: identities per test, a secure hub, sessions per role.

Every test makes its own CA and identities in its tmp_path (EC keys: ~20 ms), starts the real
hub with ``--identity`` on a free loopback port, and opens real client sessions with each
role's certificate.
"""

from __future__ import annotations

import json
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import zenoh
from service_procs import START_TIMEOUT_S, Service, StartService, wait_until

from shared.contract.session import DEPLOY_ZENOH, load_config
from shared.security.identity import Identity
from shared.security.init import init_identities

CONNECT_TIMEOUT_S = 5.0  # [s] a session that is let in opens well within this


def make_identities(root: Path) -> dict[str, Identity]:
    """A new CA and every role's identity under ``root``."""
    return init_identities(root)


def start_secure_hub(start: StartService, hub_identity: Identity, endpoint: str) -> Service:
    """The real hub with ``hub_identity`` listening on ``endpoint``, once it is ready."""
    service = start("services.hub", "--identity", str(hub_identity.dir), "--listen", endpoint)
    wait_until(lambda: "hub ready" in service.log_text(), START_TIMEOUT_S, "the secure hub")
    return service


@contextmanager
def session_as(identity: Identity, endpoint: str) -> Iterator[zenoh.Session]:
    """A client session of the secure hub showing ``identity``'s certificate."""
    config = load_config(
        "client", connect=[endpoint], connect_timeout_s=CONNECT_TIMEOUT_S, identity=identity.dir
    )
    with zenoh.open(config) as session:
        yield session


def tls_config_without_certificate(ca: Path, endpoint: str, timeout_s: float) -> zenoh.Config:
    """A TLS client that trusts the CA but shows no certificate of its own."""
    config = zenoh.Config.from_file(str(DEPLOY_ZENOH / "client-secure.json5"))
    config.insert_json5("connect/endpoints", json.dumps([endpoint]))
    config.insert_json5("connect/timeout_ms", json.dumps(int(timeout_s * 1000)))
    config.insert_json5("transport/link/tls/root_ca_certificate", json.dumps(str(ca)))
    return config


class Inbox:
    """Payloads received on one key by a subscriber, waited on with deadlines."""

    def __init__(self) -> None:
        self.payloads: list[bytes] = []
        self._changed = threading.Condition()

    def __call__(self, sample: zenoh.Sample) -> None:
        with self._changed:
            self.payloads.append(sample.payload.to_bytes())
            self._changed.notify_all()

    def wait_for(self, payload: bytes, timeout_s: float = START_TIMEOUT_S) -> None:
        """Block until ``payload`` has arrived; AssertionError after ``timeout_s`` [s]."""
        with self._changed:
            arrived = self._changed.wait_for(lambda: payload in self.payloads, timeout_s)
        assert arrived, f"{payload!r} did not arrive within {timeout_s} s: {self.payloads}"
