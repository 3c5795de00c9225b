"""The machinery shared by the simulated backends: clock, plans, retargeting, watchdog, stop.

The arm's state is a pure function of time given the current plan and the moment it took over
(``t_switch`` on the driver clock, ``tau_switch`` on the trajectory's time axis):

    progress τ(t) = tau_switch + (t − t_switch),

so nothing has to be stepped: every call reads the clock and evaluates the state there. Events
that happen between two calls (the trajectory's end, the watchdog's deadline) are recorded at
the exact time they happened, which makes behaviour independent of how often the driver is polled.
Backends differ only in how a plan and a progress become joints, tool pose and gripper.
"""

from __future__ import annotations

import math
import threading
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .arm import ArmModel, load_arm
from .clock import Clock, ManualClock
from .driver import DriverConfig, DriverState, Motion
from .errors import DriverError, NotConnected
from .feasibility import FeasibilityReport, InfeasibleTrajectory
from .retime import from_source_time, retime_plan, to_source_time
from .trajectory import ToolTrajectory
from .trajectory_ik import TrajectoryPlan, solve_trajectory

Array = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Segment:
    """The plan being executed and how the arm joined it (the blend)."""

    plan: TrajectoryPlan
    t_switch: float  # [s] driver time at which this plan took over
    tau_switch: float  # [s] trajectory time joined at t_switch
    q_switch: Array  # (j,) [rad] joints at t_switch
    gripper_switch: float | None  # [m] gripper at t_switch
    blend: float  # [s] duration of the blend from q_switch onto the plan (0: none)

    @property
    def t_end(self) -> float:
        """Driver time at which the last sample is reached and the blend is over [s]."""
        remaining = float(self.plan.joints.times[-1]) - self.tau_switch
        return self.t_switch + max(remaining, self.blend, 0.0)

    def progress(self, t: float) -> float:
        """Trajectory time [s] at driver time ``t``, held at the last sample."""
        tau = self.tau_switch + (t - self.t_switch)
        return min(tau, float(self.plan.joints.times[-1]))


class PlaybackDriver(ABC):
    """A driver that plays plans against a clock; subclasses say where the arm is.

    Thread-safe: the robot service may poll state() from one thread while another calls
    execute() or stop().
    """

    def __init__(self, config: DriverConfig | None = None) -> None:
        self.config = config or DriverConfig()
        self.arm: ArmModel = self.config.arm or load_arm()
        self._clock: Clock = self.config.clock or ManualClock()
        q0 = self.config.q_initial
        q_rest = self.arm.home() if q0 is None else self.arm.check_joints(q0, "q_initial")
        if not self.arm.within_limits(q_rest):
            raise DriverError(f"q_initial {q_rest.tolist()} is outside the joint limits")
        self._rest = (q_rest, self.arm.fk(q_rest), self.config.gripper_initial)
        self._segment: Segment | None = None
        self._motion = Motion.IDLE
        self._halt_time = 0.0  # [s] when motion ended (valid unless EXECUTING or IDLE)
        self._last_feed = 0.0
        self._connected = False
        # Thread safety: one lock for the timeline; IK gets its own Pinocchio workspace.
        self._lock = threading.RLock()
        self._planner = self.arm.copy()
        self._generation = 0  # bumped by every stop and committed execute
        self._planning = 0  # execute() calls solving IK right now

    # -- what the backends define ---------------------------------------------------------

    @abstractmethod
    def _pose_at(self, segment: Segment, t: float) -> tuple[Array, Array, float | None]:
        """Joints [rad], tool pose and gripper [m] at driver time ``t`` on ``segment``."""

    @abstractmethod
    def _blend_duration(self, offset: Array) -> float:
        """How long [s] the arm takes to absorb a joint offset [rad] when joining a plan."""

    # -- the RobotDriver protocol ---------------------------------------------------------

    @property
    def connected(self) -> bool:
        """Whether connect() was called and disconnect() was not since."""
        return self._connected

    def connect(self) -> None:
        """Open the (simulated) connection; the arm holds still."""
        with self._lock:
            self._connected = True
            self._last_feed = self._clock()

    def disconnect(self) -> None:
        """Stop any motion, then close (idempotent)."""
        with self._lock:
            if self._connected:
                self.stop()
            self._connected = False

    def state(self) -> DriverState:
        """The arm at the clock's current time."""
        with self._lock:
            self._require_connected()
            now = self._sync()
            q, pose, gripper = self._current(now)
            progress, index = None, None
            if self._segment is not None:
                progress = float(self._segment.progress(self._frozen_time(now)))
                index = self._segment.plan.joints.index_at(progress)
            return DriverState(q, pose, gripper, now, self._motion, progress, index)

    def execute(self, trajectory: ToolTrajectory) -> FeasibilityReport:
        """Start or retarget (see :mod:`shared.robot.driver`).

        IK runs outside the lock on a workspace of its own, so state() keeps answering while a
        long trajectory is solved. A stop(), disconnect() or other execute() that lands during
        the solve wins: this call then raises :class:`DriverError` instead of moving the arm.
        """
        with self._lock:
            self._require_connected()
            now = self._sync()
            q_now = self._current(now)[0]
            retarget = self._motion is Motion.EXECUTING and self._segment is not None
            tau = self._source_progress(now) if retarget else float(trajectory.times[0])
            generation = self._generation
            self._planning += 1
        try:
            join = trajectory_join_index(trajectory, tau)
            plan = solve_trajectory(self._planner, trajectory, q_now, join, self.config.ik)
            if self.config.retime:
                # The whole plan, also what the arm has passed already: that changes no motion,
                # but keeps the time axes of successive plans alike (progress stays continuous
                # across a retarget), and covers the segment before the join, which the arm is
                # still in when the join is the nearest sample ahead.
                plan = retime_plan(self._planner, plan)
        finally:
            with self._lock:
                self._planning -= 1
        report = plan.report
        feasible = report.feasible_from(join) if self.config.strict else report.safe_from(join)
        if not feasible:
            raise InfeasibleTrajectory(report, join)
        with self._lock:
            if generation != self._generation or not self._connected:
                raise DriverError("execute() superseded by a stop or another command while solving")
            # Solving took time on a real clock: join where the arm is now, not where it was.
            later = self._sync()
            if retarget and self._segment is not None:
                tau = self._source_progress(later)
            # The new plan may be retimed: join it at the same moment of the given timing.
            tau = from_source_time(plan, tau)
            q_sw, _, g_sw = self._current(later)
            offset = q_sw - plan.joints.q_at(tau)
            self._segment = Segment(plan, later, tau, q_sw, g_sw, self._blend_duration(offset))
            self._motion = Motion.EXECUTING
            self._last_feed = later
            self._generation += 1
        return report

    def stop(self) -> None:
        """Freeze the arm where it is now (a kinematic simulation stops instantly)."""
        with self._lock:
            now = self._sync()
            self._generation += 1
            if self._motion is Motion.EXECUTING:
                self._halt(now, Motion.STOPPED)

    def feed(self) -> None:
        """Reset the watchdog (a deadline already passed has stopped the arm for good)."""
        with self._lock:
            self._last_feed = self._sync()

    def recover(self) -> str:
        """A simulated arm has no error states: nothing to recover."""
        self._require_connected()
        return "nothing to recover: a simulated arm has no error states"

    # -- helpers for tests and simulations ------------------------------------------------

    def advance(self, dt: float) -> DriverState:
        """Move a :class:`ManualClock` by ``dt`` [s] and return the state there."""
        if not isinstance(self._clock, ManualClock):
            raise DriverError(
                "advance() needs a driver built on a ManualClock; this one follows "
                "its own clock: call state() instead"
            )
        self._clock.advance(dt)
        return self.state()

    @property
    def planning(self) -> bool:
        """Whether an execute() is solving IK right now (the arm keeps its old motion)."""
        with self._lock:
            return self._planning > 0

    @property
    def plan(self) -> TrajectoryPlan | None:
        """The plan being (or last) executed."""
        return None if self._segment is None else self._segment.plan

    # -- internals ------------------------------------------------------------------------

    def _require_connected(self) -> None:
        if not self._connected:
            raise NotConnected(f"{type(self).__name__}: call connect() first")

    def _halt(self, t: float, motion: Motion) -> None:
        self._halt_time = t
        self._motion = motion

    def _sync(self) -> float:
        """Read the clock and record what happened since the last call (end, watchdog)."""
        now = self._clock()
        if self._motion is Motion.EXECUTING and self._segment is not None:
            timeout = self.config.watchdog_timeout
            deadline = math.inf if timeout is None else self._last_feed + timeout
            end = self._segment.t_end
            if deadline < min(now, end):
                self._halt(deadline, Motion.WATCHDOG)
            elif now >= end:
                self._halt(end, Motion.FINISHED)
        return now

    def _source_progress(self, now: float) -> float:
        """The current plan's progress at ``now`` on its given (not retimed) time axis [s]."""
        assert self._segment is not None
        segment = self._segment
        return to_source_time(segment.plan, segment.progress(self._frozen_time(now)))

    def _frozen_time(self, now: float) -> float:
        return now if self._motion is Motion.EXECUTING else min(now, self._halt_time)

    def _current(self, now: float) -> tuple[Array, Array, float | None]:
        if self._segment is None:
            q, pose, gripper = self._rest
            return q.copy(), pose.copy(), gripper
        return self._pose_at(self._segment, self._frozen_time(now))


def trajectory_join_index(trajectory: ToolTrajectory, tau: float) -> int:
    """The sample of ``trajectory`` whose time is nearest to the progress ``tau`` [s]."""
    times = trajectory.times
    i = int(np.clip(np.searchsorted(times, tau), 0, trajectory.n - 1))
    if i > 0 and tau - times[i - 1] <= times[i] - tau:
        return i - 1
    return i


def smoothstep(u: float) -> float:
    """3u² − 2u³ on [0, 1]: 0 → 1 with zero slope at both ends (no velocity step at the end)."""
    u = min(max(u, 0.0), 1.0)
    return u * u * (3.0 - 2.0 * u)
