"""The robot's executor: one worker thread hands trajectories to the driver.

``execute`` solves IK (tens to hundreds of milliseconds), which must not block a Zenoh callback
nor the state loop; so callbacks queue :class:`~.core.Job` s and this worker runs them. Only the
newest queued job is run (latest wins: the others are answered ``busy``), a job queued before a
stop is dropped, and a job that names a trajectory the robot has not received is looked up on
the engine first. Every job that carries a query (a guided path) is answered: started, refused
with the reason, or superseded.
"""

from __future__ import annotations

import contextlib
import logging
import queue
import threading
import time
from collections.abc import Callable

from shared.contract.codec import encode
from shared.contract.messages import AdaptedTrajectory
from shared.contract.robot_api import RobotStatus
from shared.robot import DriverError, InfeasibleTrajectory, InvalidTrajectory, RobotDriver
from shared.robot.playback import PlaybackDriver
from shared.service.replies import error_payload, reply
from shared.service.throttle import Throttle

from .core import Job, RobotCore
from .guide import guided

log = logging.getLogger("services.robot")


class Executor:
    """The worker running :class:`Job` s on ``driver``; :meth:`start`, :meth:`enqueue`,
    :meth:`shutdown`.

    Args:
        core, lock: the robot's decisions and the lock that guards them.
        driver: the connected driver.
        fetch: the engine's current trajectory, or None (a query; called on this worker).
        status: the robot's status now (the answer to a started guide).
        refuse: count and log a refusal of a kind (``refuse(kind, message)``).
        reply_key: the key a job's query is answered on.
    """

    def __init__(
        self,
        core: RobotCore,
        lock: threading.Lock,
        driver: RobotDriver,
        fetch: Callable[[], AdaptedTrajectory | None],
        status: Callable[[], RobotStatus],
        refuse: Callable[[str, str], None],
        reply_key: str,
    ) -> None:
        self.core, self.lock, self.driver = core, lock, driver
        self.fetch, self.status, self.refuse = fetch, status, refuse
        self.reply_key = reply_key
        self.jobs: queue.Queue[Job | None] = queue.Queue(64)
        self._stop = threading.Event()
        self._throttle = Throttle(log)
        # A daemon: an IK solve in progress at shutdown is abandoned, not waited for.
        self._thread = threading.Thread(target=self._work, name="robot-worker", daemon=True)

    def start(self) -> None:
        """Start the worker."""
        self._thread.start()

    def shutdown(self, timeout_s: float = 1.0) -> None:
        """Stop the worker (an IK solve in progress ends on its own; not waited for)."""
        self._stop.set()
        with contextlib.suppress(queue.Full):
            self.jobs.put_nowait(None)
        if self._thread.is_alive():
            self._thread.join(timeout_s)

    def enqueue(self, job: Job) -> None:
        """Hand ``job`` to the worker (a full queue answers its query ``busy``)."""
        try:
            self.jobs.put_nowait(job)
        except queue.Full:
            self._finish(job, False, error_payload("busy", "robot: too many requests, retry later"))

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
                self._finish(job, False, error_payload("busy", "superseded by a newer request"))
                job = newer
            try:
                self._run(job)
            except Exception as exc:  # a bug: say so, keep serving
                log.exception("robot worker failed")
                self._finish(job, False, error_payload("internal", f"{type(exc).__name__}: {exc}"))

    def _run(self, job: Job) -> None:
        ran: Job | None = job
        try:
            ran = self._resolve(job)
            if ran is not None:
                self._drive(ran)
        finally:
            with self.lock:  # no longer in flight: a lost reference now stops it as it runs
                self.core.ended(job)
                if ran is not None:
                    self.core.ended(ran)

    def _resolve(self, job: Job) -> Job | None:
        """``job`` if it still stands, with the trajectory it named looked up; else None."""
        with self.lock:
            current = self.core.current(job)
        if not current:
            self._finish(job, False, error_payload("busy", "stopped before it started"))
            return None
        if job.trajectory is None:  # the command named a trajectory published before we ran
            found = self.fetch()
            with self.lock:
                resolved = self.core.resolve(job, found)
                refusal = self.core.error  # read with the refusal, before another can replace it
            if resolved is None:
                self._throttle.warn("unknown_trajectory", refusal or "unknown trajectory")
            return resolved
        return job

    def _drive(self, job: Job) -> None:
        """Hand ``job`` to the driver (IK, then the motion) and answer its query."""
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
            self.refuse("infeasible", f"{what}: not executed: {exc}")
            self._finish(job, False, error_payload("bad_request", f"{what}: not executed: {exc}"))
            return
        except DriverError as exc:  # a stop landed while IK was solving: the stop wins
            self.refuse("superseded", f"{what}: {exc}")
            self._finish(job, False, error_payload("busy", f"{what}: {exc}"))
            return
        retimed = report.retiming
        duration = trajectory.duration if retimed is None else retimed.duration
        with self.lock:
            nearest = None if report.clearances is None else report.clearances.nearest
            ours = self.core.started(job, duration, time.monotonic(), nearest)
        if not ours:  # stopped while IK solved (a lost reference, say) and the driver took it
            self.driver.stop()
            self._finish(job, False, error_payload("busy", f"{what}: stopped before it started"))
            return
        log.info(
            "%s: %s (%.2f s)%s",
            what,
            "retargeted" if job.retarget else "started",
            duration,
            "" if retimed is None else f"; {retimed.summary()}",
        )
        self._finish(job, True, encode(self.status()))

    def _finish(self, job: Job, ok: bool, payload: bytes) -> None:
        if job.reply is not None:
            reply(job.reply, self.reply_key, ok, payload)
