"""The robot service's Zenoh adapter: a state loop, an IK worker, callbacks that return quickly.

Threads and why:
- the **state loop** polls the driver at ``rate_hz``, publishes ``RobotState``, lets the core
  record (teaching) and check the watchdog, feeds or stops the driver, and publishes
  ``RobotStatus`` on every change and at ``status_period_s``;
- the **worker** hands trajectories to the driver: ``execute`` solves IK (tens to hundreds of
  milliseconds), which must not block a Zenoh callback nor the state loop. Only the newest job
  is run (latest wins), and jobs queued before a stop are dropped;
- the callbacks decode, ask the core (under the lock) and queue jobs; a stop command stops the
  driver at once, from the callback.
"""

from __future__ import annotations

import contextlib
import functools
import logging
import queue
import threading
import time

import zenoh

from shared.contract.codec import DecodeError, Message, decode, encode
from shared.contract.messages import (
    AdaptedTrajectory,
    RobotCommand,
    RobotState,
)
from shared.contract.session import ServiceError, request
from shared.contract.topics import Topics
from shared.robot import (
    DriverError,
    DriverState,
    InfeasibleTrajectory,
    InvalidTrajectory,
    RobotDriver,
)
from shared.robot.playback import PlaybackDriver

from .config import RobotConfig
from .core import Job, RobotCore, Tick
from .guide import guided
from .queries import on_guide, on_teach_start, on_teach_stop
from .recording import RobotRecording
from .replies import error_payload as _error
from .replies import reply as _reply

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
        self.jobs: queue.Queue[Job | None] = queue.Queue(64)
        self._state: DriverState | None = None
        self._stop = threading.Event()
        self._warned: dict[str, float] = {}
        self._state_pub = session.declare_publisher(self.topics.robot_state())
        self._status_pub = session.declare_publisher(self.topics.robot_status())
        self._loop = threading.Thread(target=self._state_loop, name="robot-state")
        # A daemon: an IK solve in progress at shutdown is abandoned, not waited for.
        self._worker = threading.Thread(target=self._work, name="robot-worker", daemon=True)

    def start(self) -> None:
        """Declare subscribers and queryables, start the state loop and the worker."""
        t, s = self.topics, self.session
        s.declare_subscriber(t.robot_command(), self._on_command)
        s.declare_subscriber(t.adapted_trajectory(), self._on_trajectory)
        if self.config.follow:  # the engine's heartbeat feeds the follow watchdog
            s.declare_subscriber(t.engine_status(), self._on_engine_status)
        s.declare_queryable(t.robot_status(), self._on_status_query)
        s.declare_queryable(t.robot_teach("start"), functools.partial(on_teach_start, self))
        s.declare_queryable(t.robot_teach("stop"), functools.partial(on_teach_stop, self))
        s.declare_queryable(t.robot_guide(), functools.partial(on_guide, self))
        self._state = self.driver.state()
        if self.recording is not None:
            self.recording.start()
        self._loop.start()
        self._worker.start()

    def shutdown(self) -> None:
        """Stop the threads and the arm (the caller closes the session afterwards)."""
        self._stop.set()
        with contextlib.suppress(queue.Full):
            self.jobs.put_nowait(None)
        for thread in (self._loop, self._worker):
            if thread.is_alive():
                thread.join(1.0)  # an IK solve in progress ends on its own; do not wait for it
        self.driver.disconnect()
        if self.recording is not None:
            self.recording.close()

    # -- callbacks (Zenoh threads: return quickly) ---------------------------------------

    def decode(self, payload: bytes, cls: type[Message], what: str) -> Message | None:
        """The message in ``payload``, or None (refused as ``decode``, logged)."""
        try:
            return decode(payload, cls)
        except DecodeError as exc:
            self._refuse("decode", f"{what}: {exc}")
            return None

    def _on_command(self, sample: zenoh.Sample) -> None:
        cmd = self.decode(sample.payload.to_bytes(), RobotCommand, "robot/command")
        if not isinstance(cmd, RobotCommand):
            return
        with self.lock:
            job = self.core.on_command(cmd, time.monotonic())
        if cmd.action == "stop":
            self.driver.stop()
            log.info("stop (command %d)", cmd.seq)
        elif job is not None:
            log.info("execute %r scene %s (command %d)", cmd.demo_name, cmd.scene_seq, cmd.seq)
            self.enqueue(job)

    def _on_trajectory(self, sample: zenoh.Sample) -> None:
        msg = self.decode(sample.payload.to_bytes(), AdaptedTrajectory, "engine/trajectory")
        if isinstance(msg, AdaptedTrajectory):
            with self.lock:
                refused = sum(self.core.errors.values())
                job = self.core.on_trajectory(msg, time.monotonic())
                refused = sum(self.core.errors.values()) > refused
            if refused:  # a trajectory not of the running motion's lineage, say (guard.py)
                self._warn("trajectory", self.core.error or "")
            if job is not None:
                self.enqueue(job)

    def _on_engine_status(self, _sample: zenoh.Sample) -> None:
        with self.lock:
            self.core.engine_alive(time.monotonic())

    def _on_status_query(self, query_: zenoh.Query) -> None:
        _reply(query_, self.topics.robot_status(), True, encode(self.status()))

    def enqueue(self, job: Job) -> None:
        """Hand ``job`` to the worker (a full queue answers its query ``busy``)."""
        try:
            self.jobs.put_nowait(job)
        except queue.Full:
            self._finish(job, False, _error("busy", "robot: too many requests, retry later"))

    # -- the worker ----------------------------------------------------------------------

    def _work(self) -> None:
        while not self._stop.is_set():
            try:
                job = self.jobs.get(timeout=0.1)  # a timeout: the stop flag is seen even when
            except queue.Empty:  # the queue was too full to take the None sentinel
                continue
            if job is None:
                return
            while True:  # latest wins: run only the newest of the queued jobs
                try:
                    newer = self.jobs.get_nowait()
                except queue.Empty:
                    break
                if newer is None:
                    return
                self._finish(job, False, _error("busy", "superseded by a newer request"))
                job = newer
            try:
                self._run(job)
            except Exception as exc:  # a bug: say so, keep serving
                log.exception("robot worker failed")
                self._finish(job, False, _error("internal", f"{type(exc).__name__}: {exc}"))

    def _run(self, job: Job) -> None:
        with self.lock:
            current = self.core.current(job)
        if not current:
            self._finish(job, False, _error("busy", "stopped before it started"))
            return
        if job.trajectory is None:  # the command named a trajectory published before we ran
            found = self._fetch_trajectory()
            with self.lock:
                resolved = self.core.resolve(job, found)
            if resolved is None:
                self._warn("unknown_trajectory", self.core.error or "")
                return
            job = resolved
        assert job.trajectory is not None
        what = f"{job.task} {job.demo_name!r}" + (
            "" if job.scene_seq is None else f" scene {job.scene_seq}"
        )
        try:
            trajectory = job.trajectory
            if job.task == "guide":
                assert isinstance(self.driver, PlaybackDriver)
                now = self.driver.state()
                trajectory = guided(self.driver.arm, trajectory, now.joint_positions, now.tool_pose)
            if not job.retarget:
                self.driver.stop()  # a new motion starts at its beginning, not at our progress
            report = self.driver.execute(trajectory)
        except (InfeasibleTrajectory, InvalidTrajectory) as exc:
            self._refuse("infeasible", f"{what}: not executed: {exc}")
            self._finish(job, False, _error("bad_request", f"{what}: not executed: {exc}"))
            return
        except DriverError as exc:  # a stop landed while IK was solving: the stop wins
            self._refuse("superseded", f"{what}: {exc}")
            self._finish(job, False, _error("busy", f"{what}: {exc}"))
            return
        retimed = report.retiming
        duration = trajectory.duration if retimed is None else retimed.duration
        with self.lock:
            self.core.started(job, duration, time.monotonic())
        log.info(
            "%s: %s (%.2f s)%s",
            what,
            "retargeted" if job.retarget else "started",
            duration,
            "" if retimed is None else f"; {retimed.summary()}",
        )
        self._finish(job, True, encode(self.status()))

    def _fetch_trajectory(self) -> AdaptedTrajectory | None:
        key = self.topics.adapted_trajectory()
        try:
            return request(self.session, key, None, AdaptedTrajectory, self.config.query_timeout_s)
        except ServiceError:
            return None

    def _finish(self, job: Job, ok: bool, payload: bytes) -> None:
        if job.reply is not None:
            _reply(job.reply, self.topics.robot_guide(), ok, payload)

    # -- the state loop ------------------------------------------------------------------

    def _state_loop(self) -> None:
        while not self._stop.is_set():
            try:
                self._state_loop_until_stopped()
            except Exception:  # a bug: say so and keep publishing (the driver's watchdog
                log.exception("robot state loop failed; restarting it")  # stopped the arm)
                self._stop.wait(0.5)

    def _state_loop_until_stopped(self) -> None:
        period = 1.0 / self.config.rate_hz
        next_tick = time.monotonic()
        published, last_status = -1, -float("inf")
        while not self._stop.is_set():
            state = self.driver.state()
            now = time.monotonic()
            with self.lock:
                tick = self.core.tick(state, now)
            if tick is Tick.TRIP:
                self.driver.stop()
                state = self.driver.state()
                self._warn("watchdog", self.core.error or "watchdog")
            elif tick is Tick.FEED:
                self.driver.feed()
            with self.lock:
                self._state = state
                revision = self.core.revision
                moving = self.core.moving(state)  # the engine takes no start from a moving arm
            msg = RobotState(
                state.joint_positions, state.tool_pose, time.time(), state.gripper, moving
            )
            self._state_pub.put(encode(msg))
            if self.recording is not None:  # hands the state over; logged at ≤ 30 Hz elsewhere
                self.recording.offer(state, msg.source_time)
            if revision != published or now - last_status >= self.config.status_period_s:
                self._status_pub.put(encode(self.status()))
                published, last_status = revision, now
            next_tick += period
            if next_tick < time.monotonic() - period:
                next_tick = time.monotonic()  # fell behind (a loaded machine): no burst
            self._stop.wait(max(0.0, next_tick - time.monotonic()))

    # -- helpers -------------------------------------------------------------------------

    def status(self) -> Message:
        """The status now, from the last measurement."""
        with self.lock:
            return self.core.status(self._state, time.time())

    def _refuse(self, kind: str, message: str) -> None:
        with self.lock:
            self.core.refuse(kind, message)
        self._warn(kind, message)

    def _warn(self, kind: str, message: str, period_s: float = 5.0) -> None:
        # At most one line per kind and period: a stream at 100 Hz must not drown the log.
        now = time.monotonic()
        if now - self._warned.get(kind, -float("inf")) >= period_s:
            self._warned[kind] = now
            log.warning("%s", message)
