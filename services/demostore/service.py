"""The demostore's Zenoh adapter: four queryables feeding one worker thread that owns the store.

A queryable has a single callback thread, and a put of a long demonstration (encode, fsync) takes
milliseconds to seconds; so callbacks only copy the payload and enqueue, and one worker runs the
requests in arrival order and replies. One worker also satisfies SQLite's one-thread rule and
serialises writes. A full queue is answered at once with ``busy`` instead of blocking the callback.
"""

from __future__ import annotations

import logging
import queue
import threading
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import zenoh

from shared.contract.topics import DEMOSTORE_OPS, Topics
from shared.service.lifecycle import ClientConfig
from shared.service.replies import error_payload, payload_of, reply
from shared.service.runtime import run_client

from .handlers import handle
from .store import DemoStore

log = logging.getLogger("services.demostore")


@dataclass(frozen=True)
class DemostoreConfig(ClientConfig):
    """How the demostore runs.

    Attributes (besides the hub options of :class:`ClientConfig`):
        db: the SQLite file (created with its directory).
        queue_size: requests waiting for the worker before new ones are refused as busy.
    """

    db: Path = Path("recordings/demos.sqlite")
    queue_size: int = 64


@dataclass
class _Request:
    query: zenoh.Query
    op: str
    key: str  # the queryable's concrete key, which replies must use
    payload: bytes


class Worker:
    """Runs queued requests against the store, one at a time on its own thread, replying to each."""

    def __init__(self, store: DemoStore, queue_size: int) -> None:
        self.store = store
        self.requests: queue.Queue[_Request | None] = queue.Queue(queue_size)
        self._thread = threading.Thread(target=self._run, name="demostore-worker")
        self._stopped = False

    def start(self) -> None:
        """Start serving queued requests."""
        self._thread.start()

    def submit(self, query: zenoh.Query, op: str, key: str) -> None:
        """Enqueue a query (called on the queryable's thread: must return quickly)."""
        try:
            self.requests.put_nowait(_Request(query, op, key, payload_of(query)))
        except queue.Full:
            reply(query, key, False, error_payload("busy", f"{op}: queue full, retry later"))

    def shutdown(self) -> None:
        """Finish the requests queued so far, stop the thread, refuse any that came later."""
        if self._stopped:
            return
        self._stopped = True
        if self._thread.is_alive():
            self.requests.put(None)  # after the queued requests: they are answered first
            self._thread.join()
        while True:
            try:
                late = self.requests.get_nowait()
            except queue.Empty:
                break
            if late is not None:
                refusal = error_payload("busy", f"{late.op}: demostore is shutting down")
                reply(late.query, late.key, False, refusal)

    def _run(self) -> None:
        while (request := self.requests.get()) is not None:
            ok, answer = handle(self.store, request.op, request.payload)
            reply(request.query, request.key, ok, answer)


def callback_for(worker: Worker, op: str, key: str) -> Callable[[zenoh.Query], None]:
    """The queryable callback of operation ``op`` on ``key``: hand the query to ``worker``."""

    def on_query(query: zenoh.Query) -> None:
        worker.submit(query, op, key)

    return on_query


class DemostoreEdge:
    """The queryables of every operation, handing their queries to the worker."""

    def __init__(self, session: zenoh.Session, worker: Worker, prefix: str) -> None:
        self.session, self.worker, self.topics = session, worker, Topics(prefix)

    def start(self) -> None:
        """Declare the four queryables."""
        for op in DEMOSTORE_OPS:
            key = self.topics.demostore(op)
            self.session.declare_queryable(key, callback_for(self.worker, op, key))

    def shutdown(self) -> None:
        """Answer what is queued while the session is still open."""
        self.worker.shutdown()


def run(config: DemostoreConfig, stop: threading.Event) -> None:
    """Serve the store over Zenoh until ``stop`` is set."""
    store = DemoStore(config.db, check_same_thread=False)  # used by the worker thread only
    worker = Worker(store, config.queue_size)
    worker.start()
    log.info("store %s open", config.db)
    try:
        run_client(
            "demostore", config, lambda s: DemostoreEdge(s, worker, config.prefix), stop, log
        )
    finally:
        worker.shutdown()
        store.close()
