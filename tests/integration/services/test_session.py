"""Session helpers over real Zenoh (a router and a client in this process, on a free port)."""

from __future__ import annotations

import json
import threading
from typing import Any

import pytest
import zenoh
from service_procs import Router, client_session, free_port

from shared.contract import DemoRef, ErrorReply, decode, encode
from shared.contract.session import (
    QueryTimeout,
    RemoteError,
    ServiceUnavailable,
    load_config,
    open_unless_stopped,
    query,
    request,
    wait_for_router,
)

KEY = "test/service"


def setting(config: zenoh.Config, key: str) -> Any:
    return json.loads(config.get_json(key))


def test_profiles_are_loopback_without_multicast() -> None:
    hub = load_config("hub")
    assert setting(hub, "mode") == "router"
    assert setting(hub, "listen/endpoints") == ["tcp/127.0.0.1:7447"]
    client = load_config("client")
    assert setting(client, "mode") == "client"
    assert setting(client, "connect/endpoints") == ["tcp/127.0.0.1:7447"]
    assert setting(client, "connect/timeout_ms") == -1
    assert setting(client, "connect/exit_on_failure") is False
    assert setting(client, "connect/retry")["period_init_ms"] == 100
    for config in (hub, client):
        assert setting(config, "scouting/multicast/enabled") is False


def test_overrides_replace_endpoints_and_timeout() -> None:
    config = load_config("client", connect=["tcp/127.0.0.1:9999"], connect_timeout_s=2.5)
    assert setting(config, "connect/endpoints") == ["tcp/127.0.0.1:9999"]
    assert setting(config, "connect/timeout_ms") == 2500
    hub = load_config("hub", listen=["tcp/0.0.0.0:7448"])
    assert setting(hub, "listen/endpoints") == ["tcp/0.0.0.0:7448"]
    with pytest.raises(FileNotFoundError, match="profiles"):
        load_config("nosuch")


def test_client_gives_up_after_its_connect_timeout() -> None:
    with pytest.raises(zenoh.ZError, match="Unable to connect"):
        client_session(f"tcp/127.0.0.1:{free_port()}", timeout_s=0.3)


def test_open_unless_stopped_returns_none_when_stopped() -> None:
    stop = threading.Event()
    stop.set()
    config = load_config("client", connect=[f"tcp/127.0.0.1:{free_port()}"])  # waits forever
    assert open_unless_stopped(config, stop) is None


def test_query_returns_the_reply(router: Router, router_client: zenoh.Session) -> None:
    def echo(q: zenoh.Query) -> None:
        with q:
            payload = q.payload.to_bytes() if q.payload is not None else b""
            q.reply(KEY, b"echo:" + payload)

    with router[0].declare_queryable(KEY, echo):
        assert query(router_client, KEY, b"hi", timeout_s=5.0) == b"echo:hi"


def test_request_decodes_a_typed_reply(router: Router, router_client: zenoh.Session) -> None:
    def bump(q: zenoh.Query) -> None:
        with q:
            ref = decode(q.payload.to_bytes() if q.payload is not None else b"", DemoRef)
            q.reply(KEY, encode(DemoRef(ref.name, (ref.version or 0) + 1)))

    with router[0].declare_queryable(KEY, bump):
        assert request(router_client, KEY, DemoRef("pour", 4), DemoRef, timeout_s=5.0) == DemoRef(
            "pour", 5
        )


def test_remote_error_carries_code_and_message(
    router: Router, router_client: zenoh.Session
) -> None:
    def refuse(q: zenoh.Query) -> None:
        with q:
            q.reply_err(encode(ErrorReply("not_found", "no demonstration 'x'")))

    with router[0].declare_queryable(KEY, refuse):
        with pytest.raises(RemoteError, match="not_found: no demonstration 'x'") as info:
            request(router_client, KEY, DemoRef("x"), DemoRef, timeout_s=5.0)
        assert info.value.code == "not_found"


def test_non_contract_error_payload_is_a_remote_error(
    router: Router, router_client: zenoh.Session
) -> None:
    def refuse(q: zenoh.Query) -> None:
        with q:
            q.reply_err(b"plain text")

    with (
        router[0].declare_queryable(KEY, refuse),
        pytest.raises(RemoteError, match="internal: plain text"),
    ):
        query(router_client, KEY, timeout_s=5.0)


def test_no_queryable_is_service_unavailable(router_client: zenoh.Session) -> None:
    with pytest.raises(ServiceUnavailable, match="no service answers") as info:
        query(router_client, KEY, timeout_s=5.0)
    assert not isinstance(info.value, QueryTimeout)


def test_silent_queryable_is_a_timeout(router: Router, router_client: zenoh.Session) -> None:
    held: list[zenoh.Query] = []  # never answered until the querier gave up

    with (
        router[0].declare_queryable(KEY, held.append),
        pytest.raises(QueryTimeout, match=r"no answer within 0\.3 s"),
    ):
        query(router_client, KEY, timeout_s=0.3)
    assert held
    for q in held:
        q.drop()  # type: ignore[no-untyped-call]


def test_wait_for_router(router_client: zenoh.Session) -> None:
    wait_for_router(router_client, 5.0)  # connected: returns at once
    lonely = zenoh.Config()
    lonely.insert_json5("mode", json.dumps("peer"))
    lonely.insert_json5("scouting/multicast/enabled", "false")
    lonely.insert_json5("listen/endpoints", json.dumps([f"tcp/127.0.0.1:{free_port()}"]))
    with zenoh.open(lonely) as peer, pytest.raises(ServiceUnavailable, match="no hub connected"):
        wait_for_router(peer, 0.2)
