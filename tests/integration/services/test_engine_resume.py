"""A restarted engine resumes its demonstration and its latest scene by itself (issue 12, item 1).

Real processes: a hub, a demostore and an engine with a state file; the engine and the demostore
are SIGKILLed, the engine is started again with the same arguments before the demostore (it
waits for the demostore's token, idle), and once the demostore is back its status must show
the same demonstration and scene without any ``load``.
"""

from __future__ import annotations

import signal
from pathlib import Path

import pytest
import zenoh
from engine_stack import TOPICS, Collector, publish_scene, store_and_load
from scenes import example, moved_scene
from service_procs import START_TIMEOUT_S, Service, client_session, free_port, start, wait_until

from shared.contract.messages import EngineStatus
from shared.contract.session import ServiceError, request, wait_for_token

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


def test_a_killed_engine_comes_back_with_its_demonstration_and_scene(tmp_path: Path) -> None:
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    state = tmp_path / "engine-state.json"
    engine_args = ["--connect", endpoint, "--state", str(state)]
    services: list[Service] = []
    try:
        hub = start("services.hub", ["--listen", endpoint], tmp_path / "hub.log")
        services.append(hub)
        wait_until(lambda: "hub ready" in hub.log_text(), START_TIMEOUT_S, "the hub")
        db = str(tmp_path / "demos.sqlite")
        store = start("services.demostore", ["--db", db, "--connect", endpoint], tmp_path / "d.log")
        services.append(store)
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
