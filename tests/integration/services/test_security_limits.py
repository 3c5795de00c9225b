"""The secure hub's size limits hold for wildcard keys too, not only for exact ones.

Zenoh's low-pass filter applies a limit to a message whose key expression is *included* in the
filter's: a query on ``pbd/demostore/*`` is included in no exact key, so it once carried 2 MiB
to the store's delete queryable past the 1 MiB limit. Real hub subprocess with its identity and
deploy/zenoh/hub-secure.json5, real TLS sessions; each drop is checked against a small query on
the same key that is answered (so a hub dropping everything fails the test), on keys that no
rate rule covers (a drop of the downsampling would prove nothing here).
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator
from contextlib import ExitStack
from pathlib import Path

import pytest
import zenoh
from security_fixtures import make_identities, session_as
from service_procs import START_TIMEOUT_S, Service, StartService, free_port, wait_until

from shared.contract.topics import Topics
from shared.security.identity import Identity

SMALL = b"s" * 1024
BULK = b"b" * (2 * 1024 * 1024)  # over the 1 MiB of requests, under the 64 MiB of samples
DROPPED_S = 2.0  # [s] deadline of a query the hub drops (no reply; the final comes at once)


class Served:
    """Queryables of one session that answer ``ok`` and note (key, payload size) received."""

    def __init__(self) -> None:
        self.seen: list[tuple[str, int]] = []
        self._lock = threading.Lock()

    def handler(self, key: str) -> Callable[[zenoh.Query], None]:
        def answer(query_: zenoh.Query) -> None:
            with query_:
                size = 0 if query_.payload is None else len(query_.payload.to_bytes())
                with self._lock:
                    self.seen.append((key, size))
                query_.reply(key, b"ok")

        return answer

    def largest(self, key: str) -> int:
        with self._lock:
            return max((size for k, size in self.seen if k == key), default=0)


def answered(session: zenoh.Session, key: str, payload: bytes, timeout_s: float) -> list[str]:
    """The keys of the replies a query on ``key`` gets within ``timeout_s`` [s]."""
    return sorted(
        str(r.ok.key_expr) for r in session.get(key, payload=payload, timeout=timeout_s) if r.ok
    )


@pytest.fixture
def ids(tmp_path: Path) -> dict[str, Identity]:
    return make_identities(tmp_path / "ids")


def _secure_hub(start: StartService, hub: Identity, endpoint: str, prefix: str) -> Service:
    service = start(
        "services.hub", "--identity", str(hub.dir), "--listen", endpoint, "--prefix", prefix
    )
    wait_until(lambda: "hub ready" in service.log_text(), START_TIMEOUT_S, "the secure hub")
    return service


@pytest.fixture(params=["pbd", "pbd/cell1"])
def hub(
    request: pytest.FixtureRequest, start_service: StartService, ids: dict[str, Identity]
) -> Iterator[tuple[str, Topics]]:
    endpoint = f"tls/127.0.0.1:{free_port()}"
    service = _secure_hub(start_service, ids["hub"], endpoint, request.param)
    yield endpoint, Topics(request.param)
    if service.proc.poll() is None:
        service.stop()


def _serve(
    stack: ExitStack, identity: Identity, endpoint: str, keys: list[str], served: Served
) -> None:
    session = stack.enter_context(session_as(identity, endpoint))
    for key in keys:
        stack.enter_context(session.declare_queryable(key, served.handler(key)))


def _until_answered(
    operator: zenoh.Session, key: str, want: list[str], payload: bytes = SMALL
) -> None:
    wait_until(
        lambda: answered(operator, key, payload, 1.0) == sorted(want),
        START_TIMEOUT_S,
        f"replies of {want} to {key}",
        poll_s=0.1,
    )


def test_a_wildcard_query_cannot_carry_a_bulk_payload_to_the_stores_delete(
    hub: tuple[str, Topics], ids: dict[str, Identity]
) -> None:
    endpoint, topics = hub
    put, delete = topics.demostore("put"), topics.demostore("delete")
    served = Served()
    with ExitStack() as stack:
        _serve(stack, ids["demostore"], endpoint, [put, delete], served)
        operator = stack.enter_context(session_as(ids["operator"], endpoint))
        _until_answered(operator, delete, [delete])
        # The reviewer's probe: 2 MiB on pbd/demostore/* reached the delete queryable.
        assert answered(operator, f"{topics.prefix}/demostore/*", BULK, DROPPED_S) == []
        assert answered(operator, f"{topics.prefix}/**", BULK, DROPPED_S) == []
        # A demonstration still reaches the store's put (retried: the store's writes are rate
        # limited, 20 per s, and the last poll may have been just now).
        _until_answered(operator, put, [put], BULK)
        _until_answered(operator, delete, [delete])  # and the store still answers
    assert served.largest(delete) == len(SMALL)
    assert served.largest(put) == len(BULK)


def test_wildcards_within_the_small_keys_are_held_to_their_limit(
    hub: tuple[str, Topics], ids: dict[str, Identity]
) -> None:
    endpoint, topics = hub
    sim = [topics.sim_world()]
    engine = [topics.engine_status(), topics.engine_scene()]
    served = Served()
    with ExitStack() as stack:
        _serve(stack, ids["perception"], endpoint, sim, served)
        _serve(stack, ids["engine"], endpoint, engine, served)
        operator = stack.enter_context(session_as(ids["operator"], endpoint))
        # Patterns clear of the rate-limited keys (sim/world/set, engine/control/load): a drop
        # here is the size limit's, not the downsampling's.
        for pattern, keys in (
            (f"{topics.prefix}/sim/*", sim),
            (f"{topics.prefix}/engine/*", engine),
        ):
            _until_answered(operator, pattern, keys)
            assert answered(operator, pattern, BULK, DROPPED_S) == [], pattern
            _until_answered(operator, pattern, keys)
    assert max(served.largest(key) for key in sim + engine) == len(SMALL)
