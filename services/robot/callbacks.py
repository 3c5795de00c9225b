"""The robot service's callbacks and queryable handlers: decode, ask the core, queue the job.

They run on Zenoh threads and must return quickly: each decodes off the lock, asks the core
under the lock, and hands a job to the executor (executor.py); a stop command stops the driver
at once, from the callback. The teaching and guiding requests are pure functions of the core
(queries.py), called the same way. A payload that is not its message is counted as ``decode``,
logged (throttled) and, for a query, answered ``bad_request``. With ``--require-digest`` an
execute command naming no digest is counted as ``no_digest`` and logged (approval.py).
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable

import zenoh

from shared.contract.codec import DecodeError, M, decode, encode
from shared.contract.messages import AdaptedTrajectory, DemonstrationMsg, RobotCommand
from shared.contract.robot_api import RobotStatus, TeachStart
from shared.contract.topics import Topics
from shared.robot import DriverError, RobotDriver
from shared.robot.playback import PlaybackDriver
from shared.service.replies import Refused, error_payload, payload_of, reply
from shared.service.text import one_line
from shared.service.throttle import Throttle

from . import queries
from .approval import NO_DIGEST, missing_digest
from .config import RobotConfig
from .core import Job, RobotCore

log = logging.getLogger("services.robot")


class RobotCallbacks:
    """The subscribers' callbacks and the queryables' handlers of the robot service.

    Args:
        core, lock: the robot's decisions and the lock that guards them.
        driver: the connected driver (a stop command stops it from the callback).
        config, topics: the service's settings and keys.
        throttle: the service's throttled warnings.
        status: the robot's status now (the state loop's last measurement).
        enqueue: hand a job to the executor.
    """

    def __init__(
        self,
        core: RobotCore,
        lock: threading.Lock,
        driver: RobotDriver,
        config: RobotConfig,
        topics: Topics,
        throttle: Throttle,
        status: Callable[[], RobotStatus],
        enqueue: Callable[[Job], None],
    ) -> None:
        self.core, self.lock, self.driver = core, lock, driver
        self.config, self.topics = config, topics
        self._throttle = throttle
        self.status, self.enqueue = status, enqueue

    def decode(self, payload: bytes, cls: type[M], what: str) -> M:
        """The message in ``payload`` (decoded off the lock); a payload that is not one is
        counted as ``decode``, logged, and raised as the refusal (``bad_request``)."""
        try:
            return decode(payload, cls)
        except DecodeError as exc:
            text = f"{what}: {exc}"
            self.refuse("decode", text)
            raise Refused("bad_request", text) from None

    def on_command(self, sample: zenoh.Sample) -> None:
        try:
            cmd = self.decode(sample.payload.to_bytes(), RobotCommand, "robot/command")
        except Refused:
            return  # counted and logged
        reason = missing_digest(cmd, self.config.require_digest)
        if reason is not None:  # it feeds no watchdog either: a motion it would hold stops
            self.refuse(NO_DIGEST, reason)
            return
        if cmd.action == "recover":
            self._recover(cmd)
            return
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

    def _recover(self, cmd: RobotCommand) -> None:
        """Ask the driver to clear its error state (never done without this command); the
        command counts as handled (``command_seq``) together with its outcome."""
        failed = None
        try:
            text = self.driver.recover()
        except DriverError as exc:
            failed = f"recover (command {cmd.seq}): {exc}"
        with self.lock:
            self.core.on_command(cmd, time.monotonic())
            if failed is None:
                self.core.recovered(f"recover (command {cmd.seq}): {text}")
            else:
                self.core.refuse("recover", failed)
        if failed is not None:
            self._throttle.warn("recover", failed)
        else:
            log.info("recover (command %d): %s", cmd.seq, text)

    def on_trajectory(self, sample: zenoh.Sample) -> None:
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

    def on_engine_status(self, _sample: zenoh.Sample) -> None:
        with self.lock:
            self.core.engine_alive(time.monotonic())

    def teach_start(self, payload: bytes) -> bytes:
        msg = self.decode(payload, TeachStart, self.topics.robot_teach("start"))
        with self.lock:
            queries.teach_start(self.core, msg)
        return encode(self.status())

    def teach_stop(self, _payload: bytes) -> bytes:
        with self.lock:
            recorded = queries.teach_stop(self.core)
        return encode(queries.demonstration(recorded))

    def on_guide(self, query_: zenoh.Query) -> None:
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

    def refuse(self, kind: str, message: str) -> None:
        with self.lock:
            self.core.refuse(kind, message)
        self._throttle.warn(kind, one_line(message))
