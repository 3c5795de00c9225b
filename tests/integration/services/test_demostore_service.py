"""The demostore over real Zenoh: subprocess hub + subprocess demostore + client queries."""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
import zenoh
from service_procs import START_TIMEOUT_S, Service, StartService, client_session, wait_until

from services.demostore.store import DemoStore
from shared.contract import (
    DemoCatalog,
    DemoDeleted,
    DemonstrationMsg,
    DemoRef,
    ReferenceEntry,
)
from shared.contract.session import RemoteError, query, request, wait_for_token
from shared.contract.topics import Topics

TOPICS = Topics()
TIMEOUT_S = 5.0  # [s] per query


def demo(name: str, x: float, n: int = 200) -> DemonstrationMsg:
    poses = np.tile([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0], (n, 1))
    poses[:, 0] = x
    cup = ReferenceEntry("cup", np.array([x, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]), 0.04)
    return DemonstrationMsg(name, np.linspace(0.0, 2.0, n), poses, (cup,), gripper=np.zeros(n))


@pytest.fixture
def db(tmp_path: Path) -> Path:
    return tmp_path / "store" / "demos.sqlite"


@pytest.fixture
def demostore(
    start_service: StartService, hub: Service, client: zenoh.Session, endpoint: str, db: Path
) -> Iterator[Service]:
    service = start_service("services.demostore", "--db", str(db), "--connect", endpoint)
    try:
        wait_for_token(client, TOPICS.alive("demostore"), START_TIMEOUT_S)
    except Exception:
        pytest.fail(f"demostore did not come up:\n{service.log_text()}")
    yield service
    if service.proc.poll() is None:
        service.stop()


def put(client: zenoh.Session, msg: DemonstrationMsg) -> DemoRef:
    return request(client, TOPICS.demostore("put"), msg, DemoRef, TIMEOUT_S)


def test_put_get_list_delete(demostore: Service, client: zenoh.Session) -> None:
    assert put(client, demo("pour", 0.1)) == DemoRef("pour", 1)
    assert put(client, demo("pour", 0.2)) == DemoRef("pour", 2)
    assert put(client, demo("wipe", 0.5)) == DemoRef("wipe", 1)

    get = TOPICS.demostore("get")
    latest = request(client, get, DemoRef("pour"), DemonstrationMsg, TIMEOUT_S)
    assert latest.version == 2 and latest.poses[0, 0] == 0.2
    assert latest.references[0].pose[0] == 0.2 and latest.gripper is not None
    first = request(client, get, DemoRef("pour", 1), DemonstrationMsg, TIMEOUT_S)
    assert first.version == 1 and first.poses[0, 0] == 0.1

    catalog = request(client, TOPICS.demostore("list"), None, DemoCatalog, TIMEOUT_S)
    assert [(d.name, d.latest_version, d.versions) for d in catalog.demos] == [
        ("pour", 2, 2),
        ("wipe", 1, 1),
    ]

    delete = TOPICS.demostore("delete")
    assert request(client, delete, DemoRef("pour", 2), DemoDeleted, TIMEOUT_S).versions == (2,)
    assert request(client, get, DemoRef("pour"), DemonstrationMsg, TIMEOUT_S).version == 1
    assert request(client, delete, DemoRef("pour"), DemoDeleted, TIMEOUT_S).versions == (1,)
    with pytest.raises(RemoteError, match="not_found: demonstration 'pour' has no live version"):
        request(client, get, DemoRef("pour"), DemonstrationMsg, TIMEOUT_S)
    assert put(client, demo("pour", 0.3)) == DemoRef("pour", 3)  # numbers are never reused


@pytest.mark.parametrize(
    ("op", "payload", "pattern"),
    [
        ("put", b"\x93garbage", "bad_request: put: payload: not a msgpack message"),
        ("put", None, "bad_request: put: payload"),
        ("get", b"\x81\xa6schema\xa3pbd", "bad_request: get: payload: expected a map"),
        ("delete", b"\xc1", "bad_request: delete: payload"),
    ],
)
def test_malformed_requests_get_error_replies(
    demostore: Service, client: zenoh.Session, op: str, payload: bytes | None, pattern: str
) -> None:
    with pytest.raises(RemoteError, match=pattern) as info:
        query(client, TOPICS.demostore(op), payload, TIMEOUT_S)
    assert info.value.code == "bad_request"
    # Still serving.
    assert put(client, demo("after", 0.0)).version == 1
    assert demostore.proc.poll() is None


def test_concurrent_puts_get_distinct_versions(demostore: Service, client: zenoh.Session) -> None:
    versions: list[int] = []
    errors: list[BaseException] = []

    def putter(i: int) -> None:
        try:
            for _ in range(5):
                versions.append(put(client, demo("shared", float(i))).version or 0)
        except BaseException as exc:
            errors.append(exc)

    threads = [threading.Thread(target=putter, args=(i,)) for i in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(30.0)
    assert not errors and sorted(versions) == list(range(1, 31))


def test_sigint_stops_it_within_2_s_and_the_data_stays(
    demostore: Service, client: zenoh.Session, db: Path
) -> None:
    put(client, demo("pour", 0.1))
    put(client, demo("pour", 0.2))
    assert demostore.stop(signal.SIGINT) < 2.0
    assert demostore.proc.returncode == 0, demostore.log_text()
    assert "demostore stopped" in demostore.log_text()
    with DemoStore(db) as store:
        assert store.versions("pour") == [1, 2]


def test_waiting_for_a_missing_hub_still_stops_on_sigterm(
    start_service: StartService, endpoint: str, db: Path
) -> None:
    # No hub at this endpoint: the demostore waits for one, and must still obey SIGTERM.
    service = start_service("services.demostore", "--db", str(db), "--connect", endpoint)
    wait_until(lambda: "waiting for the hub" in service.log_text(), START_TIMEOUT_S, "start-up")
    assert service.stop(signal.SIGTERM) < 2.0
    assert service.proc.returncode == 0


def test_started_before_the_hub_it_serves_once_the_hub_is_up(
    start_service: StartService, endpoint: str, db: Path
) -> None:
    service = start_service("services.demostore", "--db", str(db), "--connect", endpoint)
    wait_until(lambda: "waiting for the hub" in service.log_text(), START_TIMEOUT_S, "start-up")
    hub = start_service("services.hub", "--listen", endpoint)
    with client_session(endpoint) as client:
        wait_for_token(client, TOPICS.alive("demostore"), START_TIMEOUT_S)
        assert put(client, demo("pour", 0.1)) == DemoRef("pour", 1)
    assert service.stop() < 2.0 and hub.stop() < 2.0


def test_it_serves_again_after_a_hub_restart(
    start_service: StartService, hub: Service, demostore: Service, endpoint: str
) -> None:
    with client_session(endpoint) as client:
        assert put(client, demo("pour", 0.1)).version == 1
    hub.kill()  # SIGKILL: the demostore loses its hub without warning
    restarted = start_service("services.hub", "--listen", endpoint)
    with client_session(endpoint) as client:
        wait_for_token(client, TOPICS.alive("demostore"), START_TIMEOUT_S)
        assert put(client, demo("pour", 0.2)).version == 2
    assert demostore.stop() < 2.0 and restarted.stop() < 2.0


def test_a_long_demonstration_travels_whole(demostore: Service, client: zenoh.Session) -> None:
    big = demo("long", 0.3, n=200_000)  # ~11 MB payload: fragmented by Zenoh
    assert put(client, big).version == 1
    back = request(client, TOPICS.demostore("get"), DemoRef("long"), DemonstrationMsg, 20.0)
    np.testing.assert_array_equal(back.poses, big.poses)
    np.testing.assert_array_equal(back.times, big.times)


def test_no_hub_within_the_connect_timeout_is_a_one_line_error(
    start_service: StartService, endpoint: str, db: Path
) -> None:
    service = start_service(
        "services.demostore", "--db", str(db), "--connect", endpoint, "--connect-timeout", "0.3"
    )
    assert service.proc.wait(START_TIMEOUT_S) == 1
    assert "demostore failed: Unable to connect" in service.log_text()
    assert "Traceback" not in service.log_text()
