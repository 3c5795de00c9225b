"""The demostore's worker over real Zenoh: slow requests queue up, a full queue answers busy.

The store is a real one on a SQLite file, with its catalogue held up by an Event so that the test
decides when the worker is busy (a fake injected through the Worker's constructor).
"""

from __future__ import annotations

import threading
from collections.abc import Iterator
from pathlib import Path

import pytest
import zenoh
from service_procs import Router, wait_until

from services.demostore.service import Worker, callback_for
from services.demostore.store import DemoStore
from shared.contract import DemoCatalog
from shared.contract.demostore_api import DemoInfo
from shared.contract.session import RemoteError, request
from shared.contract.topics import Topics

KEY = Topics().demostore("list")


class HeldStore(DemoStore):
    """A store whose catalogue waits for ``release``; ``entered`` is set when one is running."""

    def __init__(self, path: Path) -> None:
        super().__init__(path, check_same_thread=False)
        self.entered = threading.Event()
        self.release = threading.Event()

    def catalog(self) -> list[DemoInfo]:
        self.entered.set()
        assert self.release.wait(10.0), "the test never released the store"
        return super().catalog()


@pytest.fixture
def held(tmp_path: Path, router: Router) -> Iterator[tuple[HeldStore, Worker]]:
    store = HeldStore(tmp_path / "demos.sqlite")
    worker = Worker(store, queue_size=1)
    worker.start()
    try:
        with router[0].declare_queryable(KEY, callback_for(worker, "list", KEY)):
            yield store, worker
    finally:
        store.release.set()
        worker.shutdown()
        store.close()


def test_a_full_queue_is_answered_busy_at_once(
    held: tuple[HeldStore, Worker], router_client: zenoh.Session
) -> None:
    store, worker = held
    results: list[object] = []

    def ask() -> None:
        try:
            results.append(request(router_client, KEY, None, DemoCatalog, 10.0))
        except RemoteError as exc:
            results.append(exc)

    first = threading.Thread(target=ask)
    first.start()
    assert store.entered.wait(5.0)  # the worker is inside the first request
    second = threading.Thread(target=ask)
    second.start()
    wait_until(lambda: worker.requests.full(), 5.0, "the second request to be queued")

    with pytest.raises(RemoteError, match="busy: list: queue full, retry later"):
        request(router_client, KEY, None, DemoCatalog, 5.0)

    store.release.set()
    first.join(10.0)
    second.join(10.0)
    assert [type(r) for r in results] == [DemoCatalog, DemoCatalog]
