"""The robot driver interface: what the robot service talks to, whatever the backend.

A driver is connected once, then polled with :meth:`RobotDriver.state` at the service's rate and
given trajectories with :meth:`RobotDriver.execute`. ``execute`` while a trajectory runs
*retargets*: the new trajectory is joined at the sample matching the current progress (both
trajectories share one time axis, starting at their first sample), and the arm blends onto it.
The watchdog stops the arm when :meth:`RobotDriver.feed` (or ``execute``) has not been called for
``watchdog_timeout`` seconds while executing, so a crashed or disconnected service never leaves
the arm running.

Backends are registered in :mod:`shared.robot.backends` (``sim``, ``mock``); the same contract
tests run against each.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from .arm import ArmModel
from .clock import Clock
from .feasibility import FeasibilityReport
from .ik import IKOptions
from .trajectory import ToolTrajectory

Array = NDArray[np.float64]


class Motion(StrEnum):
    """What the arm is doing."""

    IDLE = "idle"  # no trajectory yet
    EXECUTING = "executing"
    FINISHED = "finished"  # reached the last sample
    STOPPED = "stopped"  # stop() or disconnect()
    WATCHDOG = "watchdog"  # stopped because feed() calls stopped arriving
    FAULT = "fault"  # a real arm's error state (reflex, lost link): DriverState.fault says why


@dataclass(frozen=True, eq=False)
class DriverState:
    """One measurement of the arm.

    Attributes:
        joint_positions: (j,) [rad].
        tool_pose: (7,) tool frame in the base frame ``[x, y, z, qx, qy, qz, qw]``.
        gripper: opening [m], None when no gripper command was ever given and none is known.
        time: the driver clock's time of the measurement [s].
        motion: what the arm is doing.
        progress: trajectory time [s] the arm is at (on the current or last trajectory), or None.
        sample_index: the last sample due at ``progress``, or None.
        fault: why a real arm is in an error state (``Motion.FAULT``), until ``recover()``.
    """

    joint_positions: Array
    tool_pose: Array
    gripper: float | None
    time: float
    motion: Motion
    progress: float | None
    sample_index: int | None
    fault: str | None = None


@dataclass(frozen=True)
class DriverConfig:
    """What a backend is built from (defaults: the bundled arm on a manual clock).

    Attributes:
        arm: the kinematic model; None loads the bundled LWR-like arm.
        clock: time source [s]; None gives each driver its own :class:`ManualClock`.
        q_initial: joints at connection [rad]; None: ``arm.home()``.
        gripper_initial: opening at connection [m].
        watchdog_timeout: longest time without feed()/execute() while executing [s]; None: off.
        blend_time: shortest blend onto a new trajectory [s].
        blend_speed_fraction: the blend is made long enough that its own joint speed stays below
            this fraction of each joint's velocity limit.
        ik: IK settings (tolerances decide what counts as reachable).
        retime: slow down the segments whose joints would exceed their velocity limits at the
            given timing, and execute the rest as timed (:mod:`shared.robot.retime`).
        strict: without ``retime``, refuse trajectories whose joints would exceed their velocity
            limits (reach and collisions with the trajectory's obstacles are always enforced).
        address: the arm's network address (IP or host name) for a backend that drives a real
            arm (``franka``); the simulated backends ignore it.
        realtime: a real arm's driver insists on a real-time kernel (libfranka's check); False
            skips the check (a simulator such as franky-sim, never a production arm).
    """

    arm: ArmModel | None = None
    clock: Clock | None = None
    q_initial: Array | None = None
    gripper_initial: float | None = 0.0
    watchdog_timeout: float | None = 0.5
    blend_time: float = 0.3
    blend_speed_fraction: float = 0.5
    ik: IKOptions = field(default_factory=IKOptions)
    retime: bool = True
    strict: bool = True
    address: str | None = None
    realtime: bool = True

    def __post_init__(self) -> None:
        timeout = self.watchdog_timeout
        if timeout is not None and not (timeout > 0.0 and math.isfinite(timeout)):
            raise ValueError(f"watchdog_timeout must be > 0 s or None, got {timeout!r}")
        if not self.blend_time >= 0.0:
            raise ValueError(f"blend_time must be ≥ 0 s, got {self.blend_time!r}")
        if not 0.0 < self.blend_speed_fraction <= 1.0:
            raise ValueError(
                f"blend_speed_fraction must be in (0, 1], got {self.blend_speed_fraction!r}"
            )


@runtime_checkable
class RobotDriver(Protocol):
    """A robot arm (real, simulated or mock) behind one small interface."""

    @property
    def connected(self) -> bool:
        """Whether connect() succeeded and disconnect() was not called since."""
        ...

    def connect(self) -> None:
        """Open the connection; the arm holds still where it is."""
        ...

    def disconnect(self) -> None:
        """Stop any motion and close the connection (idempotent)."""
        ...

    def state(self) -> DriverState:
        """The arm now. Raises :class:`~shared.robot.errors.NotConnected` when not connected."""
        ...

    def execute(self, trajectory: ToolTrajectory) -> FeasibilityReport:
        """Start (or retarget to) ``trajectory``; returns its feasibility report.

        Raises :class:`~shared.robot.feasibility.InfeasibleTrajectory` (with the report) and keeps
        the current motion when a sample still to be executed is out of reach or brings the
        arm into one of the trajectory's obstacles (or is too fast, for a driver that neither
        retimes nor accepts that). A driver that slows the trajectory
        down says so in the report's ``retiming``.
        """
        ...

    def stop(self) -> None:
        """Stop where the arm is now; a later execute() starts a new trajectory."""
        ...

    def feed(self) -> None:
        """Tell the watchdog the commanding side is alive."""
        ...

    def recover(self) -> str:
        """Clear a real arm's error state on request (never done silently); what it did.

        Raises :class:`~shared.robot.errors.DriverError` when the arm cannot recover.
        """
        ...
