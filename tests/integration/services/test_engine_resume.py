"""A restarted engine resumes its demonstration and its latest scene by itself (issue 12, item 1).

Real processes: a hub, a demostore and an engine with a state file; the engine and the demostore
are SIGKILLed, the engine is started again with the same arguments before the demostore (it
waits for the demostore's token, idle), and once the demostore is back its status must show
the same demonstration and scene without any ``load``.
"""

from __future__ import annotations

import signal
import time
from dataclasses import replace
from pathlib import Path

import pytest
import zenoh
from engine_stack import TOPICS, Collector, publish_scene, store_and_load
from scenes import example, moved_scene
from service_procs import START_TIMEOUT_S, Service, client_session, free_port, start, wait_until

from services.engine.memory import EngineMemory
from shared.contract.codec import encode
from shared.contract.convert import demonstration_to_msg
from shared.contract.demostore_api import DemoRef
from shared.contract.messages import EngineStatus, LostReference
from shared.contract.session import ServiceError, has_subscribers, request, wait_for_token

DEMO = example()


def _status_or_none(session: zenoh.Session, timeout_s: float = 2.0) -> EngineStatus | None:
    try:
        return request(session, TOPICS.engine_status(), None, EngineStatus, timeout_s)
    except ServiceError:
        return None


def _alive(session: zenoh.Session, *names: str) -> bool:
    """Whether any of the services ``names`` has its liveliness token now."""
    for name in names:
        if any(r.ok is not None for r in session.liveliness().get(TOPICS.alive(name), timeout=1.0)):
            return True
    return False


def _start_hub_and_store(tmp_path: Path, endpoint: str, services: list[Service]) -> Service:
    """A hub at ``endpoint`` (waited for) and a demostore on ``tmp_path/demos.sqlite``, appended
    to ``services``; the demostore."""
    hub = start("services.hub", ["--listen", endpoint], tmp_path / "hub.log")
    services.append(hub)
    wait_until(lambda: "hub ready" in hub.log_text(), START_TIMEOUT_S, "the hub")
    db = str(tmp_path / "demos.sqlite")
    store = start("services.demostore", ["--db", db, "--connect", endpoint], tmp_path / "d.log")
    services.append(store)
    return store


def test_a_killed_engine_comes_back_with_its_demonstration_and_scene(tmp_path: Path) -> None:
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    state = tmp_path / "engine-state.json"
    engine_args = ["--connect", endpoint, "--state", str(state)]
    services: list[Service] = []
    try:
        store = _start_hub_and_store(tmp_path, endpoint, services)
        db = str(tmp_path / "demos.sqlite")
        engine = start("services.engine", engine_args, tmp_path / "engine-1.log")
        services.append(engine)
        with client_session(endpoint) as session:
            for name in ("demostore", "engine"):
                wait_for_token(session, TOPICS.alive(name), START_TIMEOUT_S)
            store_and_load(session, DEMO)
            scene = moved_scene(DEMO, "cup", (0.57, -0.05, 0.045), 60.0, seq=7)
            collector = Collector(session)
            publish_scene(session, scene)
            collector.converged(7)
            collector.close()
            assert state.is_file(), engine.log_text()

            # The engine and the demostore die; the engine comes back first and waits for the
            # demostore's token (no deadline), then resumes by itself.
            for dead in (engine, store):
                dead.proc.send_signal(signal.SIGKILL)
                dead.proc.wait(5.0)
            wait_until(lambda: not _alive(session, "engine", "demostore"), 10.0, "tokens gone")
            engine = start("services.engine", engine_args, tmp_path / "engine-2.log")
            services.append(engine)
            wait_for_token(session, TOPICS.alive("engine"), 3 * START_TIMEOUT_S)
            waiting = _status_or_none(session, 5.0)
            assert waiting is not None and waiting.state == "idle", engine.log_text()
            store_args = ["--db", db, "--connect", endpoint]
            store = start("services.demostore", store_args, tmp_path / "d2.log")
            services.append(store)

            def resumed() -> bool:
                now = _status_or_none(session)
                return now is not None and (now.demo_name, now.scene_seq) == (DEMO.name, 7)

            wait_until(resumed, 3 * START_TIMEOUT_S, "the restarted engine to resume scene 7")
            scene_now = request(session, TOPICS.engine_scene(), None, type(scene), 5.0)
            cup = next(r for r in scene_now.references if r.id == "cup")
            assert cup.pose[:3].tolist() == pytest.approx([0.57, -0.05, 0.045])
            assert "resumed scene 7" in engine.log_text()
    finally:
        for service in services:
            service.kill()


def test_an_unreadable_state_file_starts_the_engine_idle(tmp_path: Path) -> None:
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    state = tmp_path / "engine-state.json"
    state.write_text("{not json")
    services: list[Service] = []
    try:
        hub = start("services.hub", ["--listen", endpoint], tmp_path / "hub.log")
        services.append(hub)
        wait_until(lambda: "hub ready" in hub.log_text(), START_TIMEOUT_S, "the hub")
        args = ["--connect", endpoint, "--state", str(state)]
        engine = start("services.engine", args, tmp_path / "engine.log")
        services.append(engine)
        with client_session(endpoint) as session:
            wait_for_token(session, TOPICS.alive("engine"), START_TIMEOUT_S)
            now = _status_or_none(session, 5.0)
            assert now is not None and now.state == "idle"
        assert "cannot resume from it" in engine.log_text()
    finally:
        for service in services:
            service.kill()


def test_a_lost_scene_sent_before_the_resumed_engine_loaded_is_not_dropped(
    tmp_path: Path,
) -> None:
    # The state file of an engine that died with the cup in view; while it was dead, perception
    # saw the cup go, and says so until an engine hears it (services/perception/frames.py).
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    state = tmp_path / "engine-state.json"
    services: list[Service] = []
    try:
        _start_hub_and_store(tmp_path, endpoint, services)
        with client_session(endpoint) as session:
            wait_for_token(session, TOPICS.alive("demostore"), START_TIMEOUT_S)
            msg = demonstration_to_msg(DEMO)
            ref = request(session, TOPICS.demostore("put"), msg, DemoRef, 10.0)
            seen = moved_scene(DEMO, "cup", (0.59, -0.03, 0.045), 120.0, seq=5)
            memory = EngineMemory(state)
            memory.loaded(ref)
            memory.applied(seen)
            memory.flush(force=True)

            publisher = session.declare_publisher(TOPICS.scene_update())
            gone = replace(
                seen, seq=6, source_time=time.time(), lost=(LostReference("cup", time.time()),)
            )
            args = ["--connect", endpoint, "--state", str(state), "--mode", "solve"]
            engine = start("services.engine", args, tmp_path / "engine.log")
            services.append(engine)
            wait_until(
                lambda: publisher.put(encode(gone)) is None and has_subscribers(publisher),
                3 * START_TIMEOUT_S,
                "the engine hearing the lost scene",
                poll_s=1 / 15,
            )  # heard once: perception stops repeating

            def resumed() -> EngineStatus | None:
                now = _status_or_none(session)
                return now if now is not None and now.scene_seq is not None else None

            wait_until(lambda: resumed() is not None, 3 * START_TIMEOUT_S, "the resumption")
            status = resumed()
            assert status is not None and status.scene_seq == 6, engine.log_text()
            assert {r.id: r.state for r in status.references} == {
                "cup": "lost",
                "tray": "current",
            }
    finally:
        for service in services:
            service.kill()
