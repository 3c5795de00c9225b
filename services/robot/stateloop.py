"""The robot's state loop: measure, publish ``robot/state``, watchdog, status, at ``rate_hz``.

Each tick polls the driver, lets the core record (teaching) and check the watchdog, feeds or
stops the driver, publishes ``RobotState`` and hands it to the recording, and publishes
``RobotStatus`` on every change and at ``status_period_s``. A status that cannot be built is a
throttled warning (the queryable answers why) and never stops the loop: ``robot/state`` keeps
its rate. A bug in a tick restarts the loop after 0.5 s (the driver's watchdog stopped the arm).
"""

from __future__ import annotations

import logging
import threading
import time

import zenoh

from shared.contract.codec import encode
from shared.contract.messages import RobotState
from shared.contract.robot_api import RobotStatus
from shared.robot import DriverState, RobotDriver
from shared.service.text import one_line
from shared.service.throttle import Throttle

from .config import RobotConfig
from .core import RobotCore, Tick
from .recording import RobotRecording

log = logging.getLogger("services.robot")


class StateLoop:
    """The state loop's thread and the last measurement; :meth:`start`, :meth:`stop`, :meth:`join`.

    Args:
        core, lock: the robot's decisions and the lock that guards them (and the measurement).
        driver: the connected driver.
        config: ``rate_hz`` and ``status_period_s``.
        state_pub, status_pub: where ``RobotState`` and ``RobotStatus`` go.
        recording: the recording the measurements go to, or None.
        throttle: the service's throttled warnings.
    """

    def __init__(
        self,
        core: RobotCore,
        lock: threading.Lock,
        driver: RobotDriver,
        config: RobotConfig,
        state_pub: zenoh.Publisher,
        status_pub: zenoh.Publisher,
        recording: RobotRecording | None,
        throttle: Throttle,
    ) -> None:
        self.core, self.lock, self.driver, self.config = core, lock, driver, config
        self._state_pub, self._status_pub = state_pub, status_pub
        self.recording = recording
        self._throttle = throttle
        self._state: DriverState | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._state_loop, name="robot-state")

    def start(self) -> None:
        """Take a first measurement, start the recording it feeds, and start the loop."""
        self._state = self.driver.state()
        if self.recording is not None:
            self.recording.start()
        self._thread.start()

    def stop(self) -> None:
        """Ask the loop to stop after its tick; :meth:`join` waits for it."""
        self._stop.set()

    def join(self, timeout_s: float) -> None:
        """Wait at most ``timeout_s`` [s] for a stopped loop."""
        if self._thread.is_alive():
            self._thread.join(timeout_s)

    def status(self) -> RobotStatus:
        """The status now, from the last measurement."""
        with self.lock:
            return self.core.status(self._state, time.time())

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
                refusal = self.core.error
            if tick is Tick.TRIP:
                self.driver.stop()
                state = self.driver.state()
                self._throttle.warn("watchdog", refusal or "watchdog")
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
                self._publish_status()
                published, last_status = revision, now
            next_tick += period
            if next_tick < time.monotonic() - period:
                next_tick = time.monotonic()  # fell behind (a loaded machine): no burst
            self._stop.wait(max(0.0, next_tick - time.monotonic()))

    def _publish_status(self) -> None:
        """Publish the status; one that cannot be built is a throttled warning (the queryable
        answers why), and the state loop goes on at its rate."""
        try:
            status = self.status()
        except Exception as exc:
            self._throttle.warn("status", one_line(f"cannot build the status: {exc}"))
            return
        self._status_pub.put(encode(status))
