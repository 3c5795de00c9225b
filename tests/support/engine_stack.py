"""Helpers of the engine, CLI and end-to-end tests: a running hub + demostore + engine, a
collector of what the engine publishes, and the check that samples follow a moved reference.

Everything runs as real processes on a free loopback port; every wait has a deadline.
"""

from __future__ import annotations

import signal
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

import pytest
import zenoh
from service_procs import (
    START_TIMEOUT_S,
    Service,
    client_session,
    free_port,
    start,
    wait_until,
)

from shared.contract.codec import decode, encode
from shared.contract.convert import demonstration_to_msg
from shared.contract.demostore_api import DemoRef
from shared.contract.messages import (
    AdaptedTrajectory,
    DemonstrationMsg,
    EngineStatus,
    SceneUpdate,
)
from shared.contract.session import has_subscribers, request, wait_for_token
from shared.contract.topics import Topics
from shared.engine.model import Demonstration

TOPICS = Topics()
T = TypeVar("T")


@dataclass
class Stack:
    """A running hub, demostore and engine, and a client session of the hub."""

    endpoint: str
    session: zenoh.Session
    services: dict[str, Service] = field(default_factory=dict)

    def logs(self) -> str:
        return "\n".join(f"--- {n}\n{s.log_text()}" for n, s in self.services.items())


@contextmanager
def running_stack(
    tmp: Path, engine_args: Sequence[str] = (), start_timeout_s: float = START_TIMEOUT_S
) -> Iterator[Stack]:
    """Start the three services like ``make up`` (without the launcher); stop them at the end.

    ``start_timeout_s`` [s]: how long each may take to come up (more for tests that start more
    processes beside them)."""
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    services: dict[str, Service] = {}
    try:
        services["hub"] = start("services.hub", ["--listen", endpoint], tmp / "hub.log")
        hub = services["hub"]
        wait_until(lambda: "hub ready" in hub.log_text(), START_TIMEOUT_S, "the hub")
        db = str(tmp / "demos.sqlite")
        services["demostore"] = start(
            "services.demostore", ["--db", db, "--connect", endpoint], tmp / "demostore.log"
        )
        services["engine"] = start(
            "services.engine", ["--connect", endpoint, *engine_args], tmp / "engine.log"
        )
        with client_session(endpoint) as session:
            stack = Stack(endpoint, session, services)
            for name in ("demostore", "engine"):
                try:
                    wait_for_token(session, TOPICS.alive(name), start_timeout_s)
                except Exception:
                    pytest.fail(f"{name} did not come up:\n{stack.logs()}")
            yield stack
        for name in ("engine", "demostore", "hub"):
            if services[name].proc.poll() is None:
                services[name].stop(signal.SIGINT, timeout_s=5.0)
    finally:
        for service in services.values():
            service.kill()


def store_and_load(session: zenoh.Session, demo: Demonstration) -> DemonstrationMsg:
    """Put ``demo`` into the demostore and load it into the engine; the stored message."""
    msg = demonstration_to_msg(demo)
    ref = request(session, TOPICS.demostore("put"), msg, DemoRef, 10.0)
    loaded = request(session, TOPICS.engine_load(), DemoRef(ref.name), DemoRef, 10.0)
    assert loaded == ref
    return msg


class Collector:
    """Every trajectory and status the engine publishes, as they arrive (arrival time [s])."""

    def __init__(self, session: zenoh.Session) -> None:
        self.trajectories: list[tuple[float, AdaptedTrajectory]] = []
        self.statuses: list[EngineStatus] = []
        self._lock = threading.Lock()
        self._subs = [
            session.declare_subscriber(TOPICS.adapted_trajectory(), self._on_trajectory),
            session.declare_subscriber(TOPICS.engine_status(), self._on_status),
        ]

    def _on_trajectory(self, sample: zenoh.Sample) -> None:
        msg = decode(sample.payload.to_bytes(), AdaptedTrajectory)
        with self._lock:
            self.trajectories.append((time.time(), msg))

    def _on_status(self, sample: zenoh.Sample) -> None:
        msg = decode(sample.payload.to_bytes(), EngineStatus)
        with self._lock:
            self.statuses.append(msg)

    def close(self) -> None:
        for sub in self._subs:
            sub.undeclare()  # type: ignore[no-untyped-call]

    def wait(self, pick: Callable[[Collector], T | None], timeout_s: float, what: str) -> T:
        """Poll ``pick(self)`` until it returns something; fail after ``timeout_s`` [s]."""
        found: list[T] = []

        def ready() -> bool:
            with self._lock:
                value = pick(self)
            if value is not None:
                found.append(value)
            return value is not None

        wait_until(ready, timeout_s, what)
        return found[0]

    def converged_since(self, scene_seq: int, timeout_s: float) -> tuple[float, AdaptedTrajectory]:
        """The first converged trajectory of scene ``scene_seq`` or a later one, and its arrival
        time [s, monotonic]: after a ``pbd scene move``, the camera's next scenes."""
        return self.wait(
            lambda c: next(
                ((t, m) for t, m in c.trajectories if m.converged and m.scene_seq >= scene_seq),
                None,
            ),
            timeout_s,
            "a converged trajectory",
        )

    def converged(self, seq: int, timeout_s: float = 20.0) -> AdaptedTrajectory:
        """The first converged trajectory answering scene ``seq``."""

        def pick(c: Collector) -> AdaptedTrajectory | None:
            hits = [m for _, m in c.trajectories if m.converged and m.scene_seq == seq]
            return hits[0] if hits else None

        return self.wait(pick, timeout_s, f"a converged trajectory for scene {seq}")


def publish(session: zenoh.Session, payloads: Sequence[bytes], **options: Any) -> None:
    """Publish ``payloads`` on the scene key once the engine's subscriber is routed to us."""
    publisher = session.declare_publisher(TOPICS.scene_update(), **options)
    try:
        wait_until(lambda: has_subscribers(publisher), START_TIMEOUT_S, "the engine's subscriber")
        for payload in payloads:
            publisher.put(payload)
    finally:
        publisher.undeclare()  # type: ignore[no-untyped-call]


def publish_scene(session: zenoh.Session, scene: SceneUpdate) -> None:
    """Publish one scene update."""
    publish(session, [encode(scene)])
