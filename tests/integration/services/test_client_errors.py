"""The client's errors against a real hub: no hub, a hub without the services, subscriptions
closed with the cell (the interpreter would hang at exit with one left declared)."""

from __future__ import annotations

import time

import pytest
from service_procs import Service, free_port

from shared.client import HubUnreachable, Refused, Timeout, Unavailable, connect


def test_no_hub_is_one_line_within_the_connect_timeout() -> None:
    port = free_port()
    start = time.monotonic()
    with pytest.raises(HubUnreachable) as caught:
        connect(f"tcp/127.0.0.1:{port}", connect_timeout_s=0.3)
    assert time.monotonic() - start < 2.0
    assert str(caught.value) == f"no hub at tcp/127.0.0.1:{port} (start it with make up)"
    assert caught.value.exit_status == 2


def test_a_hub_without_services_answers_nothing_and_no_call_waits_past_its_timeout(
    hub: Service, endpoint: str
) -> None:
    with connect(endpoint, timeout_s=0.5) as cell:
        start = time.monotonic()
        with pytest.raises(Unavailable, match="pbd/engine/status: no service answers"):
            cell.engine.status()
        with pytest.raises(Unavailable, match=r"no robot state on pbd/robot/state within 0\.3 s"):
            cell.robot.state(timeout_s=0.3)
        with pytest.raises(Unavailable):
            cell.engine.wait_converged(timeout_s=0.3)
        with pytest.raises(Unavailable, match="no robot subscribes"):
            cell.robot.stop(timeout_s=0.3)
        assert time.monotonic() - start < 5.0
        assert not issubclass(Refused, Unavailable) and issubclass(Timeout, Unavailable)


def test_subscriptions_close_with_the_cell(hub: Service, endpoint: str) -> None:
    cell = connect(endpoint)
    updates = cell.engine.updates()
    cell.perception.references(callback=lambda poses: None)
    assert updates.get(0.05) is None
    cell.close()
    assert updates.get(0.05) is None  # closed: returns at once, never blocks
