"""What the robot service records to Rerun: the arm once, then its joint motion and tool path.

``recordings/<run-id>/robot.rrd`` (docs/recording.md):

- the URDF (geometry, fixed transforms), static, once at start (:meth:`RobotLogger.log_model`);
- the measured joint positions and the tool position at most :data:`RATE_HZ` times a second,
  stamped with the state's Unix time, so the joints animate and the executed tool path grows.

Why at most 30 Hz of the 100 Hz state loop: one joint state is 7 Transform3D logs (~0.1 ms
each, plus the tool path's strip), and a viewer shows no more than ~30 frames a second anyway;
the state loop must keep its period, and at 100 Hz the recording would take ~3× the CPU for no
visible gain. Why a thread of its own: the state loop only hands over its newest state (one
assignment, latest wins); the logging, and anything rerun does when a disk is slow or full,
happens here, so it can neither delay the loop nor, through :class:`GuardedRecording`, crash the
service.
"""

from __future__ import annotations

import functools
import logging
import threading
from pathlib import Path

import numpy as np

from shared.recording import RobotLogger
from shared.recording.guard import GuardedRecording
from shared.recording.recorder import Recorder
from shared.robot import DriverState

log = logging.getLogger("services.robot.recording")

#: The service's file in the run folder: ``<recordings>/<run-id>/robot.rrd``.
SERVICE = "robot"
#: Most joint states recorded per second [Hz].
RATE_HZ = 30.0


class RobotRecording:
    """The robot's recording in one run; a no-op without a recorder.

    Args:
        recorder: the run's recorder, or None to record nothing.
        urdf: the arm's URDF (the one the driver's model was loaded from).
        rate_hz: most joint states logged per second [Hz].
    """

    def __init__(self, recorder: Recorder | None, urdf: Path, rate_hz: float = RATE_HZ) -> None:
        self.guard = GuardedRecording(recorder, log)
        self.urdf = urdf
        self.period_s = 1.0 / rate_hz
        self.logger: RobotLogger | None = None
        self.logged = 0  # joint states logged so far
        self._latest: tuple[DriverState, float] | None = None  # (state, Unix time [s])
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._work, name="robot-recording", daemon=True)

    @classmethod
    def open(cls, run_id: str | None, root: Path, viewer: str | None, urdf: Path) -> RobotRecording:
        """Open ``<root>/<run_id>/robot.rrd``; without a run id, or if it fails, a no-op."""
        return cls(GuardedRecording.open_for(SERVICE, run_id, root, viewer, log), urdf)

    @property
    def enabled(self) -> bool:
        """Whether anything is still being recorded."""
        return self.guard.enabled

    def start(self) -> None:
        """Log the model and start the thread that logs the joint states."""
        self.guard.run(self._log_model)
        if self.guard.enabled:
            self._thread.start()

    def offer(self, state: DriverState, unix_time: float) -> None:
        """The state loop's newest measurement at ``unix_time`` [s]; never blocks."""
        self._latest = (state, unix_time)  # one assignment: atomic, no lock in the loop

    def close(self) -> None:
        """Stop the thread, log nothing more and close the file."""
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(1.0)
        self.guard.close()

    def _log_model(self) -> None:
        self.logger = RobotLogger(self.guard.recorder_or_raise(), self.urdf)
        self.logger.log_model()

    def _work(self) -> None:
        logged: tuple[DriverState, float] | None = None
        while not self._stop.wait(self.period_s) and self.guard.enabled:
            latest = self._latest
            if latest is None or latest is logged:
                continue  # nothing new since the last one (the loop is stalled or resting)
            logged = latest
            self.guard.run(functools.partial(self._log_state, *latest))

    def _log_state(self, state: DriverState, unix_time: float) -> None:
        assert self.logger is not None
        tcp = np.asarray(state.tool_pose, dtype=np.float64)[:3]
        self.logger.log_joint_state(state.joint_positions, unix_time, tcp)
        self.logged += 1
