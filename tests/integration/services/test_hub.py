"""The hub as a real subprocess: clients started before it wait for it; signals stop it fast."""

from __future__ import annotations

import signal
import threading
from typing import Any

import pytest
import zenoh
from service_procs import START_TIMEOUT_S, Service, StartService, client_session, wait_until

from shared.contract.session import ServiceUnavailable, wait_for_token
from shared.contract.topics import Topics


def test_client_started_first_waits_for_the_hub(start_service: StartService, endpoint: str) -> None:
    opened: list[zenoh.Session] = []
    failed: list[BaseException] = []

    def connect() -> None:
        try:
            opened.append(client_session(endpoint))
        except BaseException as exc:
            failed.append(exc)

    waiter = threading.Thread(target=connect)
    waiter.start()
    hub = start_service("services.hub", "--listen", endpoint)
    waiter.join(START_TIMEOUT_S + 5.0)
    assert not waiter.is_alive() and not failed, f"{failed}\n{hub.log_text()}"
    with opened[0] as session:
        assert session.info.routers_zid(), "connected, but not to a router"
        wait_for_token(session, Topics().alive("hub"), START_TIMEOUT_S)
    assert hub.stop() < 2.0


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_signal_stops_the_hub_within_2_s(hub: Service, client: zenoh.Session, sig: int) -> None:
    gone = threading.Event()

    def on_token(sample: zenoh.Sample) -> None:
        if sample.kind == zenoh.SampleKind.DELETE:
            gone.set()

    with client.liveliness().declare_subscriber(Topics().alive("hub"), on_token):
        elapsed = hub.stop(sig)
        assert elapsed < 2.0
        assert hub.proc.returncode == 0, hub.log_text()
        assert "hub stopped" in hub.log_text()
        # The client sees the hub go: its token is withdrawn (or the link drops, same event).
        assert gone.wait(5.0)


def has_subscriber(pub: zenoh.Publisher) -> bool:
    """Whether a subscriber matches ``pub`` now."""
    # The 1.10 stub types matching_status as bool; it is a MatchingStatus, and bool() of it is
    # always True: read .matching.
    status: Any = pub.matching_status
    return bool(status.matching)


def test_clients_talk_through_the_hub(hub: Service, client: zenoh.Session, endpoint: str) -> None:
    got = threading.Event()
    payloads: list[bytes] = []

    def on_sample(sample: zenoh.Sample) -> None:
        payloads.append(sample.payload.to_bytes())
        got.set()

    key = Topics().scene_update()
    with (
        client.declare_subscriber(key, on_sample),
        client_session(endpoint) as other,
        other.declare_publisher(key) as pub,
    ):
        # A new subscriber takes ~0.2 s to be routed; what is published before is lost.
        wait_until(lambda: has_subscriber(pub), 5.0, "a matching subscriber")
        pub.put(b"hello")
        assert got.wait(5.0) and payloads == [b"hello"]


def test_wait_for_token_fails_with_a_deadline(client: zenoh.Session) -> None:
    with pytest.raises(ServiceUnavailable, match=r"no liveliness token within 0\.3 s"):
        wait_for_token(client, Topics().alive("engine"), 0.3)


def test_a_taken_port_is_a_one_line_error(
    start_service: StartService, hub: Service, endpoint: str
) -> None:
    second = start_service("services.hub", "--listen", endpoint)
    assert second.proc.wait(START_TIMEOUT_S) == 1
    assert "hub failed: Can not create a new TCP listener" in second.log_text()
    assert "Traceback" not in second.log_text()
