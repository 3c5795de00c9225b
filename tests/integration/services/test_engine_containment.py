"""The engine wedged by one message (issue 12): a status that cannot be built is an error reply
naming why, and a worker that fails on every step keeps its heartbeat and its answers.

The engine service runs in this process on a real Zenoh session of an in-process router; its
core is the real one with one failure injected (a subclass), as a scene driving the energy to
infinity did.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import pytest
import zenoh
from service_procs import Router, wait_until

from services.engine.config import EngineConfig
from services.engine.core import EngineCore
from services.engine.service import EngineService
from shared.contract.codec import decode, encode
from shared.contract.convert import demonstration_to_msg, scene_to_msg
from shared.contract.messages import AdaptedTrajectory, EngineStatus
from shared.contract.session import RemoteError, has_subscribers, query
from shared.contract.topics import Topics
from shared.engine.examples import moved_target_scene, pick_and_place
from shared.engine.simulation import ParticleSimulation

TOPICS = Topics()
DEMO = pick_and_place(60)


class UnbuildableStatus(EngineCore):
    """A core whose status cannot be built (``energy: must be finite, got inf``)."""

    def status(self, now: float) -> EngineStatus:
        raise ValueError("energy: must be finite, got inf")


class FailingSteps(EngineCore):
    """A core whose every step of work fails (a bug, or a state gone non-finite)."""

    def advance(
        self, budget_s: float, on_step: Callable[[ParticleSimulation, bool], None] | None = None
    ) -> int:
        raise FloatingPointError("overflow in the step")


@contextmanager
def _serve(core: EngineCore, session: zenoh.Session) -> Iterator[EngineService]:
    config = EngineConfig(heartbeat_s=0.1)
    core.load(demonstration_to_msg(DEMO))
    service = EngineService(core, session, config)
    service.start()
    try:
        yield service
    finally:
        service.shutdown()


def _publish_scene(session: zenoh.Session) -> None:
    publisher = session.declare_publisher(TOPICS.scene_update())
    try:
        wait_until(lambda: has_subscribers(publisher), 5.0, "the engine's scene subscriber")
        scene = scene_to_msg(moved_target_scene(DEMO, shift=0.1), time.time(), 1)
        publisher.put(encode(scene))
    finally:
        publisher.undeclare()  # type: ignore[no-untyped-call]


class Heard:
    """What the engine publishes, counted as it arrives."""

    def __init__(self, session: zenoh.Session) -> None:
        self.statuses = 0
        self.trajectories: list[AdaptedTrajectory] = []
        self._lock = threading.Lock()
        self._subs = [
            session.declare_subscriber(TOPICS.engine_status(), self._on_status),
            session.declare_subscriber(TOPICS.adapted_trajectory(), self._on_trajectory),
        ]

    def _on_status(self, _sample: zenoh.Sample) -> None:
        with self._lock:
            self.statuses += 1

    def _on_trajectory(self, sample: zenoh.Sample) -> None:
        msg = decode(sample.payload.to_bytes(), AdaptedTrajectory)
        with self._lock:
            self.trajectories.append(msg)

    def close(self) -> None:
        for sub in self._subs:
            sub.undeclare()  # type: ignore[no-untyped-call]


@pytest.fixture
def heard(router: Router) -> Iterator[Heard]:
    h = Heard(router[0])
    yield h
    h.close()


def test_a_status_that_cannot_be_built_is_an_error_reply_and_trajectories_go_on(
    router: Router, router_client: zenoh.Session, heard: Heard
) -> None:
    with _serve(UnbuildableStatus(), router_client):
        _publish_scene(router[0])
        wait_until(lambda: any(t.converged for t in heard.trajectories), 30.0, "a trajectory")
        with pytest.raises(RemoteError, match=r"internal: .*energy: must be finite") as info:
            query(router[0], TOPICS.engine_status(), None, 5.0)  # silence before: a timeout
        assert len(info.value.message) <= 1000
        query(router[0], TOPICS.engine_scene(), None, 5.0)  # the other answers still come


def test_a_worker_failing_on_every_step_keeps_its_heartbeat_and_answers(
    router: Router, router_client: zenoh.Session, heard: Heard
) -> None:
    with _serve(FailingSteps(), router_client):
        _publish_scene(router[0])
        start = heard.statuses
        # The worker backs off 1 s after each failure; it published nothing at all before.
        wait_until(lambda: heard.statuses >= start + 3, 15.0, "three heartbeats")
        status = decode(query(router[0], TOPICS.engine_status(), None, 5.0), EngineStatus)
        assert status.errors.get("internal", 0) >= 1
        assert status.demo_name == DEMO.name
