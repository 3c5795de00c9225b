"""The engine's control worker: ``load`` queries, and the resumption of a restarted engine.

A load queries the demostore, which must not happen on a queryable's callback thread (the next
query would time out meanwhile) nor on the simulation worker (it would stop adapting); so
``engine/control/load`` callbacks only queue the query, and one thread fetches, loads and
answers, in arrival order. The same thread resumes what :class:`~.memory.EngineMemory`
remembered, once the demostore's liveliness token says it can answer (not after a fixed
deadline: a demostore restarting beside the engine may take any time); a ``load`` that comes
first wins.
"""

from __future__ import annotations

import contextlib
import logging
import queue
import threading
from collections.abc import Callable
from dataclasses import dataclass

import zenoh

from shared.contract.codec import DecodeError, decode, encode
from shared.contract.demostore_api import DemoRef
from shared.contract.messages import DemonstrationMsg, SceneUpdate
from shared.contract.session import RemoteError, ServiceUnavailable, query
from shared.contract.topics import Topics
from shared.engine.errors import EngineError
from shared.service.replies import error_payload, payload_of, reply

from .core import EngineCore, SceneOutcome
from .memory import EngineMemory, Remembered
from .recording import EngineRecording

log = logging.getLogger("services.engine")


@dataclass(frozen=True)
class _LoadRequest:
    """A ``load`` to run: a query to answer, or (``query`` None) the engine's own resumption,
    with the scene to apply again once loaded."""

    payload: bytes
    query: zenoh.Query | None = None
    scene: SceneUpdate | None = None
    refused: SceneUpdate | None = None  # the newest scene refused since ``scene``


@dataclass(frozen=True)
class Engine:
    """What the control worker shares with the service: the core and the recording under the
    lock, the memory, and ``changed(outcome)`` to call after a load (None) or a resumed scene."""

    core: EngineCore
    lock: threading.Lock
    recording: EngineRecording
    memory: EngineMemory
    changed: Callable[[SceneOutcome | None], None]


class EngineControl:
    """The ``engine/control/load`` queryable and its worker; :meth:`start`, :meth:`shutdown`."""

    def __init__(
        self, session: zenoh.Session, topics: Topics, engine: Engine, query_timeout_s: float
    ) -> None:
        self.session, self.topics, self.engine = session, topics, engine
        self.query_timeout_s = query_timeout_s  # [s] a demostore query
        self.loads: queue.Queue[_LoadRequest | None] = queue.Queue(16)
        self._resume: Remembered | None = None  # what to load again once the demostore is up
        self._stop = threading.Event()
        # A daemon: a demostore query may take query_timeout_s, longer than a stop may.
        self._thread = threading.Thread(target=self._run, name="engine-control", daemon=True)

    def start(self) -> None:
        """Declare the queryable, start the worker, and resume once the demostore is alive."""
        self.session.declare_queryable(self.topics.engine_load(), self._on_load)
        self._thread.start()
        self._resume = self.engine.memory.recall()
        if self._resume is not None:
            log.info("resuming %r once the demostore is alive", self._resume.demo.name)
            # history=True: a demostore that is already up is reported at once.
            self.session.liveliness().declare_subscriber(
                self.topics.alive("demostore"), self._on_demostore, history=True
            )

    def shutdown(self) -> None:
        """Stop the worker after its current request (a full queue: it sees the stop flag)."""
        self._stop.set()
        with contextlib.suppress(queue.Full):
            self.loads.put_nowait(None)
        if self._thread.is_alive():
            self._thread.join(0.5)

    # -- callbacks (Zenoh threads: return quickly) -------------------------------------------

    def _on_load(self, query_: zenoh.Query) -> None:
        try:
            self.loads.put_nowait(_LoadRequest(payload_of(query_), query_))
        except queue.Full:
            refusal = error_payload("busy", "load: too many requests, retry later")
            reply(query_, self.topics.engine_load(), False, refusal)

    def _on_demostore(self, sample: zenoh.Sample) -> None:
        if sample.kind != zenoh.SampleKind.PUT:
            return
        resume, self._resume = self._resume, None  # once: the first time the store is alive
        if resume is None:
            return
        request = _LoadRequest(encode(resume.demo), None, resume.scene, resume.refused)
        with contextlib.suppress(queue.Full):  # a full queue: the user is loading anyway
            self.loads.put_nowait(request)

    # -- the worker --------------------------------------------------------------------------

    def _run(self) -> None:
        while not self._stop.is_set() and (item := self.loads.get()) is not None:
            try:
                if item.query is None:
                    self._resume_from(item)
                    continue
                ok, answer = self._load(item.payload)
            except Exception as exc:  # a bug, or the session closing under us
                log.exception("load failed")
                ok, answer = False, error_payload("internal", f"load: {type(exc).__name__}: {exc}")
            if item.query is not None:
                reply(item.query, self.topics.engine_load(), ok, answer)

    def _resume_from(self, item: _LoadRequest) -> None:
        """Load the remembered demonstration and apply its scene again, unless the user loaded
        one meanwhile (theirs wins). A scene that came meanwhile wins over the remembered one,
        whose references are otherwise stale until a fresh scene comes (``resume_scene``)."""
        e = self.engine
        with e.lock:
            if e.core.demo_name is not None:
                return
        ok, _ = self._load(item.payload)
        if not ok or item.scene is None:
            return
        with e.lock:
            outcome = e.core.resume_scene(item.scene, item.refused)
            scene, refused = e.core.scene, e.core.refused
            if outcome.applied:
                e.recording.scene_applied(scene, e.core.simulation)
        if outcome.applied and scene is not None:
            log.info("resumed scene %s", outcome.seq)
            e.memory.applied(scene)
            e.memory.refused(refused)
        e.changed(outcome)

    def _load(self, payload: bytes) -> tuple[bool, bytes]:
        """Fetch a demonstration from the demostore and load it; ``(ok, reply payload)``."""
        e = self.engine
        try:
            ref = decode(payload, DemoRef)
        except DecodeError as exc:
            return self._refuse("bad_request", "bad_request", f"load: {exc}")
        try:
            key = self.topics.demostore("get")
            demo = decode(
                query(self.session, key, encode(ref), self.query_timeout_s), DemonstrationMsg
            )
        except RemoteError as exc:
            kind = "unknown_demo" if exc.code == "not_found" else "demostore"
            return self._refuse(kind, exc.code, f"load: {exc.message}")
        except (ServiceUnavailable, DecodeError) as exc:
            return self._refuse("demostore", "busy", f"load: demostore: {exc}")
        try:
            with e.lock:
                e.core.load(demo)
                e.recording.demonstration_loaded(demo, e.core.simulation)
        except EngineError as exc:
            return self._refuse("invalid_demo", "bad_request", f"load {ref.name!r}: {exc}")
        log.info("loaded %r version %d (%d samples)", demo.name, demo.version, demo.times.size)
        loaded = DemoRef(demo.name, demo.version or None)
        e.memory.loaded(loaded)
        e.changed(None)  # publish the new status now
        return True, encode(loaded)

    def _refuse(self, kind: str, code: str, message: str) -> tuple[bool, bytes]:
        with self.engine.lock:
            self.engine.core.count(kind)
        log.warning("%s", message)
        return False, error_payload(code, message)
