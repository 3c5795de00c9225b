"""The robot service's Zenoh adapter: a state loop, an IK worker, callbacks that return quickly.

Threads and why:
- the **state loop** (stateloop.py) polls the driver at ``rate_hz``, publishes ``RobotState``,
  lets the core record (teaching) and check the watchdog, feeds or stops the driver, and
  publishes ``RobotStatus`` on every change and at ``status_period_s``;
- the **executor**'s worker (executor.py) hands trajectories to the driver: ``execute`` solves
  IK (tens to hundreds of milliseconds), which must not block a Zenoh callback nor the state
  loop. Only the newest job is run (latest wins), and jobs queued before a stop are dropped;
- the callbacks decode (off the lock), ask the core (under the lock) and queue jobs; a stop
  command stops the driver at once, from the callback. The teaching and guiding requests are
  pure functions of the core (queries.py), called the same way.

Containment: every queryable answers (a status that cannot be built is an error reply naming
why), a status that cannot be built never stops the state loop (robot/state keeps its rate),
and a bad sample is a throttled warning, never a dead callback.
"""

from __future__ import annotations

import logging
import threading
import time

import zenoh

from shared.contract.codec import DecodeError, M, decode, encode
from shared.contract.messages import AdaptedTrajectory, DemonstrationMsg, RobotCommand
from shared.contract.robot_api import RobotStatus, TeachStart
from shared.contract.session import ServiceError, request
from shared.contract.topics import Topics
from shared.robot import RobotDriver
from shared.robot.playback import PlaybackDriver
from shared.service.callbacks import contained
from shared.service.replies import Refused, declare_queryable, error_payload, payload_of, reply
from shared.service.text import one_line
from shared.service.throttle import Throttle

from . import queries
from .config import RobotConfig
from .core import Job, RobotCore
from .executor import Executor
from .recording import RobotRecording
from .stateloop import StateLoop

log = logging.getLogger("services.robot")


class RobotService:
    """Wires a :class:`RobotCore` and a connected driver to a session; start, then shutdown."""

    def __init__(
        self,
        core: RobotCore,
        driver: RobotDriver,
        session: zenoh.Session,
        config: RobotConfig,
        recording: RobotRecording | None = None,
    ) -> None:
        self.core = core
        self.driver = driver
        self.session = session
        self.config = config
        self.recording = recording
        self.topics = Topics(config.prefix)
        self.lock = threading.Lock()
        self._throttle = Throttle(log)
        state_pub = session.declare_publisher(self.topics.robot_state())
        status_pub = session.declare_publisher(self.topics.robot_status())
        self.loop = StateLoop(
            core, self.lock, driver, config, state_pub, status_pub, recording, self._throttle
        )
        self.executor = Executor(
            core,
            self.lock,
            driver,
            self._fetch_trajectory,
            self.loop.status,
            self._refuse,
            self.topics.robot_guide(),
        )

    def start(self) -> None:
        """Declare subscribers and queryables, start the state loop and the worker."""
        t, s, throttle = self.topics, self.session, self._throttle
        s.declare_subscriber(t.robot_command(), contained("command", self._on_command, throttle))
        s.declare_subscriber(
            t.adapted_trajectory(), contained("trajectory", self._on_trajectory, throttle)
        )
        if self.config.follow:  # the engine's heartbeat feeds the follow watchdog
            s.declare_subscriber(t.engine_status(), self._on_engine_status)
        declare_queryable(s, t.robot_status(), lambda _payload: encode(self.status()))
        declare_queryable(s, t.robot_teach("start"), self._teach_start)
        declare_queryable(s, t.robot_teach("stop"), self._teach_stop)
        s.declare_queryable(t.robot_guide(), self._on_guide)  # the worker answers
        self.loop.start()  # with the recording it feeds
        self.executor.start()

    def shutdown(self) -> None:
        """Stop the threads and the arm (the caller closes the session afterwards)."""
        self.loop.stop()
        self.executor.shutdown()
        self.loop.join(1.0)
        self.driver.disconnect()
        if self.recording is not None:
            self.recording.close()

    # -- callbacks (Zenoh threads: return quickly) ---------------------------------------

    def decode(self, payload: bytes, cls: type[M], what: str) -> M:
        """The message in ``payload`` (decoded off the lock); a payload that is not one is
        counted as ``decode``, logged, and raised as the refusal (``bad_request``)."""
        try:
            return decode(payload, cls)
        except DecodeError as exc:
            text = f"{what}: {exc}"
            self._refuse("decode", text)
            raise Refused("bad_request", text) from None

    def _on_command(self, sample: zenoh.Sample) -> None:
        try:
            cmd = self.decode(sample.payload.to_bytes(), RobotCommand, "robot/command")
        except Refused:
            return  # counted and logged
        with self.lock:
            before = sum(self.core.errors.values())
            job = self.core.on_command(cmd, time.monotonic())
            refused = self.core.error if sum(self.core.errors.values()) > before else None
        if refused is not None:  # a motion resting on a lost reference, say (lost.py)
            self._throttle.warn("command", refused)
        if cmd.action == "stop":
            self.driver.stop()
            log.info("stop (command %d)", cmd.seq)
        elif job is not None:
            log.info("execute %r scene %s (command %d)", cmd.demo_name, cmd.scene_seq, cmd.seq)
            self.enqueue(job)

    def _on_trajectory(self, sample: zenoh.Sample) -> None:
        try:
            msg = self.decode(sample.payload.to_bytes(), AdaptedTrajectory, "engine/trajectory")
        except Refused:
            return  # counted and logged
        with self.lock:
            before = sum(self.core.errors.values())
            job = self.core.on_trajectory(msg, time.monotonic())
            refused = sum(self.core.errors.values()) > before
            refusal = self.core.error  # read with the refusal, before another can replace it
        if refused:  # a trajectory not of the running motion's lineage, say (guard.py)
            self._throttle.warn("trajectory", refusal or "trajectory refused")
        if job is not None:
            self.enqueue(job)

    def _on_engine_status(self, _sample: zenoh.Sample) -> None:
        with self.lock:
            self.core.engine_alive(time.monotonic())

    def _teach_start(self, payload: bytes) -> bytes:
        msg = self.decode(payload, TeachStart, self.topics.robot_teach("start"))
        with self.lock:
            queries.teach_start(self.core, msg)
        return encode(self.status())

    def _teach_stop(self, _payload: bytes) -> bytes:
        with self.lock:
            recorded = queries.teach_stop(self.core)
        return encode(queries.demonstration(recorded))

    def _on_guide(self, query_: zenoh.Query) -> None:
        key = self.topics.robot_guide()
        guides = None
        if not isinstance(self.driver, PlaybackDriver):
            guides = f"guide: backend {self.config.backend!r} is a real arm: guide it by hand"
        try:
            msg = self.decode(payload_of(query_), DemonstrationMsg, key)
            with self.lock:
                job = queries.guide_job(self.core, msg, guides, query_)
        except Refused as exc:
            reply(query_, key, False, error_payload(exc.code, exc.message))
            return
        except Exception as exc:  # a bug: answer, never leave the querier waiting
            log.exception("guide failed")
            reply(query_, key, False, error_payload("internal", f"{key}: {exc}"))
            return
        self.enqueue(job)

    def enqueue(self, job: Job) -> None:
        """Hand ``job`` to the executor's worker (a full queue answers its query ``busy``)."""
        self.executor.enqueue(job)

    def _fetch_trajectory(self) -> AdaptedTrajectory | None:
        """The engine's current trajectory (for a command naming one published before we
        joined), or None; called on the executor's worker."""
        key = self.topics.adapted_trajectory()
        try:
            return request(self.session, key, None, AdaptedTrajectory, self.config.query_timeout_s)
        except ServiceError:
            return None

    def status(self) -> RobotStatus:
        """The status now, from the last measurement."""
        return self.loop.status()

    def _refuse(self, kind: str, message: str) -> None:
        with self.lock:
            self.core.refuse(kind, message)
        self._throttle.warn(kind, one_line(message))
