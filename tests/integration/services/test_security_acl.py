"""The secure hub refuses what an identity may not do (issue 13: the probe, repeated).

Real hub subprocess with its identity and deploy/zenoh/hub-secure.json5, real TLS sessions
with per-test certificates. Each refusal is checked against a positive control from the
identity that may do it, so that a hub letting everything through (or nothing) fails the test;
"did not arrive" is established by a later message of the same sender on an allowed key (one
link delivers in order), never by waiting a fixed time.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
import zenoh
from security_fixtures import (
    CONNECT_TIMEOUT_S,
    Inbox,
    make_identities,
    session_as,
    start_secure_hub,
    tls_config_without_certificate,
)
from service_procs import START_TIMEOUT_S, Service, StartService, free_port, wait_until

from shared.contract import DemoCatalog, DemonstrationMsg, DemoRef, ReferenceEntry
from shared.contract.codec import encode
from shared.contract.session import (
    ServiceUnavailable,
    has_subscribers,
    load_config,
    query,
    request,
    wait_for_token,
)
from shared.contract.topics import Topics
from shared.security.identity import Identity

TOPICS = Topics()


@pytest.fixture
def ids(tmp_path: Path) -> dict[str, Identity]:
    return make_identities(tmp_path / "ids")


@pytest.fixture
def tls_endpoint() -> str:
    return f"tls/127.0.0.1:{free_port()}"


@pytest.fixture
def secure_hub(
    start_service: StartService, ids: dict[str, Identity], tls_endpoint: str
) -> Iterator[Service]:
    service = start_secure_hub(start_service, ids["hub"], tls_endpoint)
    yield service
    if service.proc.poll() is None:
        service.stop()


def _publish_when_heard(session: zenoh.Session, key: str, payload: bytes, times: int = 1) -> None:
    """Put ``payload`` on ``key`` ``times`` times once a subscriber is routed to it (before,
    it would be lost)."""
    with session.declare_publisher(key) as pub:
        wait_until(lambda: has_subscribers(pub), START_TIMEOUT_S, f"a subscriber of {key}")
        for _ in range(times):
            pub.put(payload)


def assert_refused_once(hub: Service, identity: str, action: str, key: str) -> None:
    """The hub's log says once that ``identity`` was refused ``action`` on ``key``."""
    line = f"refused: {identity} may not {action} on {key} "
    wait_until(lambda: line in hub.log_text(), START_TIMEOUT_S, f"the hub to log {line!r}")
    assert hub.log_text().count(line) == 1, hub.log_text()


def _refused_put(
    ids: dict[str, Identity], endpoint: str, key: str, allowed: str, forgers: list[str]
) -> list[bytes]:
    """What a subscriber with the robot's identity receives on ``key`` when each of
    ``forgers`` puts there and then ``allowed`` does."""
    inbox, flushed = Inbox(), Inbox()
    sentinel = TOPICS.reference_poses()  # perception may put there; flushes its own link
    with (
        session_as(ids["robot"], endpoint) as robot,
        robot.declare_subscriber(key, inbox),
        robot.declare_subscriber(sentinel, flushed),
    ):
        for role in forgers:
            with session_as(ids[role], endpoint) as forger:
                _publish_when_heard(forger, key, f"forged by {role}".encode(), times=3)
        with session_as(ids["perception"], endpoint) as camera:
            _publish_when_heard(camera, sentinel, b"flush")
        flushed.wait_for(b"flush")
        with session_as(ids[allowed], endpoint) as owner:
            _publish_when_heard(owner, key, f"from {allowed}".encode())
        inbox.wait_for(f"from {allowed}".encode())
        return list(inbox.payloads)


def test_a_client_without_an_accepted_certificate_cannot_connect(
    secure_hub: Service, ids: dict[str, Identity], tls_endpoint: str, tmp_path: Path
) -> None:
    port = tls_endpoint.rpartition(":")[2]
    plain = load_config("client", connect=[f"tcp/127.0.0.1:{port}"], connect_timeout_s=1.0)
    no_cert = tls_config_without_certificate(ids["operator"].ca, tls_endpoint, 1.0)
    stranger = make_identities(tmp_path / "other-ca")["operator"]  # right name, wrong CA
    foreign = load_config(
        "client", connect=[tls_endpoint], connect_timeout_s=1.0, identity=stranger.dir
    )
    for what, config in (("plain TCP", plain), ("no certificate", no_cert), ("other CA", foreign)):
        with pytest.raises(zenoh.ZError):
            zenoh.open(config).close()  # type: ignore[no-untyped-call]
            pytest.fail(f"{what}: a session was opened")
    with session_as(ids["operator"], tls_endpoint):  # the positive control: let in
        wait_until(
            lambda: "session opened: operator" in secure_hub.log_text(), 5.0, "the hub's log line"
        )
    assert secure_hub.log_text().count("session opened:") == 1, secure_hub.log_text()


def test_a_hub_with_another_roles_certificate_is_not_trusted(
    start_service: StartService, ids: dict[str, Identity], tls_endpoint: str
) -> None:
    # A stolen perception key cannot impersonate the hub: only the hub's certificate names
    # the hub's addresses, and clients check the name (verify_name_on_connect).
    fake = start_secure_hub(start_service, ids["perception"], tls_endpoint)
    config = load_config(
        "client", connect=[tls_endpoint], connect_timeout_s=1.0, identity=ids["operator"].dir
    )
    with pytest.raises(zenoh.ZError):
        zenoh.open(config).close()  # type: ignore[no-untyped-call]
    assert "session opened" not in fake.log_text()


def test_only_the_engine_publishes_trajectories(
    secure_hub: Service, ids: dict[str, Identity], tls_endpoint: str
) -> None:
    got = _refused_put(
        ids, tls_endpoint, TOPICS.adapted_trajectory(), "engine", ["perception", "operator"]
    )
    assert got == [b"from engine"]
    for role in ("perception", "operator"):
        assert_refused_once(secure_hub, role, "put", TOPICS.adapted_trajectory())


def test_only_the_operator_commands_the_robot(
    secure_hub: Service, ids: dict[str, Identity], tls_endpoint: str
) -> None:
    got = _refused_put(
        ids, tls_endpoint, TOPICS.robot_command(), "operator", ["perception", "engine"]
    )
    assert got == [b"from operator"]
    for role in ("perception", "engine"):
        assert_refused_once(secure_hub, role, "put", TOPICS.robot_command())


def test_only_perception_and_the_operator_update_the_scene(
    secure_hub: Service, ids: dict[str, Identity], tls_endpoint: str
) -> None:
    got = _refused_put(ids, tls_endpoint, TOPICS.scene_update(), "operator", ["robot", "engine"])
    assert got == [b"from operator"]


def test_robot_state_only_from_the_robot_and_status_only_from_their_owners(
    secure_hub: Service, ids: dict[str, Identity], tls_endpoint: str
) -> None:
    inbox = Inbox()
    with (
        session_as(ids["operator"], tls_endpoint) as operator,
        operator.declare_subscriber("pbd/*/status", inbox),
        operator.declare_subscriber(TOPICS.robot_state(), inbox),
    ):
        with session_as(ids["perception"], tls_endpoint) as forger:
            for key in (TOPICS.robot_state(), TOPICS.robot_status(), TOPICS.engine_status()):
                _publish_when_heard(forger, key, b"forged")
        with session_as(ids["robot"], tls_endpoint) as robot:
            _publish_when_heard(robot, TOPICS.robot_state(), b"robot state")
        with session_as(ids["engine"], tls_endpoint) as engine:
            _publish_when_heard(engine, TOPICS.engine_status(), b"engine status")
        inbox.wait_for(b"robot state")
        inbox.wait_for(b"engine status")
        assert b"forged" not in inbox.payloads


def test_liveliness_tokens_only_by_their_own_service(
    secure_hub: Service, ids: dict[str, Identity], tls_endpoint: str
) -> None:
    with (
        session_as(ids["perception"], tls_endpoint) as camera,
        session_as(ids["operator"], tls_endpoint) as operator,
    ):
        liveliness = camera.liveliness()
        with (
            liveliness.declare_token(TOPICS.alive("engine")),
            liveliness.declare_token(TOPICS.alive("robot")),
            liveliness.declare_token(TOPICS.alive("perception")),  # its own: the control
        ):
            wait_for_token(operator, TOPICS.alive("perception"), START_TIMEOUT_S)
            alive = {
                str(reply.ok.key_expr)
                for reply in operator.liveliness().get(TOPICS.alive_any(), timeout=5.0)
                if reply.ok is not None
            }
    assert alive == {TOPICS.alive("perception"), TOPICS.alive("hub")}
    assert_refused_once(
        secure_hub, "perception", "declare a liveliness token", TOPICS.alive("engine")
    )


def _demo(name: str, n: int = 50) -> DemonstrationMsg:
    poses = np.tile([0.5, 0.0, 0.2, 0.0, 0.0, 0.0, 1.0], (n, 1))
    cup = ReferenceEntry("cup", np.array([0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]), 0.04)
    return DemonstrationMsg(name, np.linspace(0.0, 1.0, n), poses, (cup,), gripper=np.zeros(n))


def test_only_the_operator_writes_and_deletes_in_the_store_and_the_engine_reads(
    secure_hub: Service,
    ids: dict[str, Identity],
    tls_endpoint: str,
    start_service: StartService,
    tmp_path: Path,
) -> None:
    store = start_service(
        "services.demostore",
        "--db",
        str(tmp_path / "demos.sqlite"),
        "--connect",
        tls_endpoint,
        "--identity",
        str(ids["demostore"].dir),
    )
    with (
        session_as(ids["operator"], tls_endpoint) as operator,
        session_as(ids["perception"], tls_endpoint) as camera,
        session_as(ids["engine"], tls_endpoint) as engine,
    ):
        try:
            wait_for_token(operator, TOPICS.alive("demostore"), START_TIMEOUT_S)
        except ServiceUnavailable:
            pytest.fail(f"the demostore did not come up:\n{store.log_text()}")
        put = TOPICS.demostore("put")
        assert request(operator, put, _demo("pour"), DemoRef, CONNECT_TIMEOUT_S).version == 1
        for who, op, msg in (
            (camera, "delete", DemoRef("pour")),
            (engine, "delete", DemoRef("pour")),
            (engine, "put", _demo("pour")),
            (camera, "get", DemoRef("pour")),
        ):
            with pytest.raises(ServiceUnavailable):  # refused: no reply at all
                query(who, TOPICS.demostore(op), encode(msg), CONNECT_TIMEOUT_S)
        got = request(engine, TOPICS.demostore("get"), DemoRef("pour"), DemonstrationMsg)
        assert got.version == 1
        catalog = request(operator, TOPICS.demostore("list"), None, DemoCatalog)
        assert [(d.name, d.latest_version) for d in catalog.demos] == [("pour", 1)]
    assert_refused_once(secure_hub, "perception", "query", TOPICS.demostore("delete"))
    assert_refused_once(secure_hub, "engine", "query", TOPICS.demostore("put"))
    assert "refused" not in store.log_text()


def test_oversized_messages_are_dropped_at_the_hub(
    secure_hub: Service, ids: dict[str, Identity], tls_endpoint: str
) -> None:
    scenes, flushed = Inbox(), Inbox()
    with (
        session_as(ids["engine"], tls_endpoint) as engine,
        engine.declare_subscriber(TOPICS.scene_update(), scenes),
        engine.declare_subscriber(TOPICS.robot_command(), flushed),
    ):
        with session_as(ids["operator"], tls_endpoint) as operator:
            _publish_when_heard(operator, TOPICS.scene_update(), b"x" * (1024 * 1024 + 1))
            _publish_when_heard(operator, TOPICS.robot_command(), b"flush")
            flushed.wait_for(b"flush")
        with session_as(ids["perception"], tls_endpoint) as camera:
            _publish_when_heard(camera, TOPICS.scene_update(), b"y" * 1024)
        scenes.wait_for(b"y" * 1024)
        assert [len(p) for p in scenes.payloads] == [1024]


def test_store_writes_are_rate_limited_per_client(
    secure_hub: Service, ids: dict[str, Identity], tls_endpoint: str
) -> None:
    def answer(q: zenoh.Query) -> None:
        with q:
            q.reply(TOPICS.demostore("put"), b"ok")

    with (
        session_as(ids["demostore"], tls_endpoint) as store,
        store.declare_queryable(TOPICS.demostore("put"), answer),
        session_as(ids["operator"], tls_endpoint) as operator,
    ):
        wait_until(
            lambda: bool(query(operator, TOPICS.demostore("put"), b"", 1.0)),
            START_TIMEOUT_S,
            "the store's queryable",
            poll_s=0.1,
        )
        start = time.monotonic()
        answered = attempts = 0
        while time.monotonic() - start < 0.5:  # [s] of back-to-back writes, as fast as it can
            attempts += 1
            try:
                query(operator, TOPICS.demostore("put"), b"", 1.0)
                answered += 1
            except ServiceUnavailable:
                pass  # dropped by the hub's downsampling: no reply at all
        elapsed = time.monotonic() - start
    assert 2 <= answered <= 20.0 * elapsed + 2 < attempts, (answered, attempts, elapsed)
