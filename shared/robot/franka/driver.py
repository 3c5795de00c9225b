"""The ``franka`` backend: a Franka FR3 or Panda through franky-control (libfranka inside).

Execution is joint space: the IK plan of the adapted trajectory (the same solve, feasibility
report and retiming as the simulated backends) goes to the arm as one ``JointWaypointMotion``
(:mod:`.waypoints`), which franky's motion generator follows at 1 kHz inside libfranka's
control loop. Why joints and not franky's Cartesian waypoints: docs/robot.md, "A Franka arm"
(the Cartesian motion solves its own IK online, so our feasibility report, the joint limits and
the elbow's swing around obstacles would not be what runs). A retarget is a new waypoint motion,
which franky lets take over the running one without a stop.

Time: the trajectory's progress runs on the *robot's* clock (``RobotState.time``), so that a
simulator slower than real time (franky-sim on a loaded machine) still plays every sample at its
time; ``DriverState.time`` is the driver's clock (monotonic) as for every backend.

A monitor thread reads the arm (joints, ``O_T_EE``, mode, errors) as fast as libfranka delivers,
the hand's opening at ~20 Hz, gives the hand its commands when the progress reaches their
samples (:func:`.waypoints.gripper_events`), stops the arm when ``feed()`` lapses (the dead man's
switch: the arm really moves on its own, unlike a simulation that is a function of its clock),
and turns an aborted motion or an error state into ``Motion.FAULT`` with the reason
(:mod:`.faults`). Nothing recovers by itself: :meth:`FrankaDriver.recover` is the explicit call
(``pbd robot recover``).
"""

from __future__ import annotations

import logging
import threading
import time
from dataclasses import dataclass

import franky
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ..arm import ArmModel, JointLimits, load_arm
from ..clock import Clock, monotonic_clock
from ..driver import DriverConfig, DriverState, Motion
from ..errors import DriverError, NotConnected
from ..feasibility import FeasibilityReport, InfeasibleTrajectory
from ..playback import trajectory_join_index
from ..retime import from_source_time, retime_plan, to_source_time
from ..trajectory import ToolTrajectory
from ..trajectory_ik import TrajectoryPlan, solve_trajectory
from .accel import limit_acceleration
from .faults import RECOVER_HINT, fault_line
from .gripper import Hand
from .scheduling import Scheduling, scheduled, scheduling_kept
from .waypoints import Waypoints, gripper_events, waypoints

Array = NDArray[np.float64]
log = logging.getLogger("shared.robot.franka")

#: How often the monitor reads the arm [s] (libfranka's state arrives at 1 kHz).
MONITOR_PERIOD_S = 0.002
#: The arm is at rest below this joint speed [rad/s] (joints 1-6; see STILL_JOINTS).
AT_REST_RAD_S = 0.01
#: The joints whose speed says whether the arm is at rest: franky-sim's idle wrist (joint 7)
#: drifts at ~0.08 rad/s about the tool axis, which moves the tool centre point not at all.
STILL_JOINTS = slice(0, 6)
#: A motion from rest not seen in control within this robot time [s] counts from its command
#: (a motion so short it ended between two reads).
START_TIMEOUT_S = 0.5
#: A motion whose arm clock has not advanced for this long on the driver's clock [s] is a stalled
#: link: libfranka's control loop hands back the same state while it waits for the arm (a real
#: arm reflexes itself on a lost loop; the driver says so instead of reporting "executing").
STALL_S = 3.0
#: A motion still in control this long past its plan's end (robot time) [s] is stopped as a
#: fault, at least OVERRUN_MIN_S, else this fraction of the plan's duration.
OVERRUN_FRACTION = 0.5
OVERRUN_MIN_S = 5.0
#: The plan stays this far inside the model's position limits [rad]: franky blends through the
#: waypoints, and a waypoint on a limit would be overshot by its blend; a joint commanded past
#: the arm's limit leaves the arm standing still under a motion that never ends.
POSITION_MARGIN_RAD = 0.01
#: The tool pose the arm reports and our model's FK of its joints may differ this much [m]
#: before the driver says the end effector configured on the arm is not the model's tool frame.
EE_MISMATCH_M = 0.002


@dataclass(frozen=True, eq=False)
class Measurement:
    """The arm as last read: joints [rad], tool pose, opening [m], times [s]."""

    q: Array
    dq: Array
    tool_pose: Array
    gripper: float | None
    robot_time: float  # [s] the arm's own clock
    time: float  # [s] the driver's clock
    errors: str  # franky's current error flags, "[]" when none


@dataclass(eq=False)
class Segment:
    """The waypoint motion running (or last run) and how its progress is counted."""

    plan: TrajectoryPlan
    path: Waypoints
    robot_start: float  # [s] robot time the motion started (until then: when commanded)
    events: list[tuple[int, float]]  # (sample, opening) commands still to give the hand
    started: bool  # the arm took the motion (a retarget: at once, it is already moving)
    clock_seen: float = -1.0  # [s] the newest robot time read during the motion
    clock_advanced_at: float | None = None  # [s] driver clock when the robot time last moved

    def elapsed(self, robot_time: float) -> float:
        """Trajectory time [s] at ``robot_time``, not capped at the end: the join sample after
        the blend, then on."""
        joined = float(self.plan.joints.times[self.path.join])
        return joined + max(0.0, robot_time - self.robot_start - self.path.blend)

    def progress(self, robot_time: float) -> float:
        """Trajectory time [s] at ``robot_time``, at most the plan's end."""
        return min(self.elapsed(robot_time), float(self.plan.joints.times[-1]))


def _pose(affine: franky.Affine) -> Array:
    """franky's Affine as ``[x, y, z, qx, qy, qz, qw]``."""
    matrix = np.array(affine.matrix, dtype=np.float64)
    return np.array(pin.SE3ToXYZQUAT(pin.SE3(matrix[:3, :3], matrix[:3, 3])), dtype=np.float64)


class FrankaDriver:
    """Backend ``"franka"``: the :class:`~shared.robot.driver.RobotDriver` of a Franka arm."""

    def __init__(self, config: DriverConfig | None = None) -> None:
        self.config = config or DriverConfig()
        if not self.config.address:
            raise DriverError("the franka backend needs the arm's address: --robot-ip IP")
        self.arm: ArmModel = self.config.arm or load_arm()
        if self.arm.n_joints != 7:
            raise DriverError(
                f"the franka backend drives 7 joints; the model {self.arm.name!r} has "
                f"{self.arm.n_joints} (use --arm fr3 or --arm panda)"
            )
        self._clock: Clock = self.config.clock or monotonic_clock
        self._accel = np.full(7, 7.5)  # [rad/s²] until the arm says (franky's smallest)
        self._planner = self.arm.copy()
        self._lock = threading.RLock()
        self._robot: franky.Robot | None = None
        self._control: Scheduling | None = None  # what libfranka raised the connecting thread to
        self._hand: Hand | None = None
        self._last: Measurement | None = None
        self._segment: Segment | None = None
        self._motion = Motion.IDLE
        self._halt_robot_time = 0.0  # [s] when motion ended (robot clock)
        self._fault: str | None = None
        self._last_feed = 0.0
        self._generation = 0
        self._watch = threading.Event()
        self._thread: threading.Thread | None = None
        self.stop_latency: float | None = None  # [s] last watchdog lapse → arm at rest
        self._lapsed_at: float | None = None  # [s, monotonic] when the watchdog last lapsed

    # -- the RobotDriver protocol ---------------------------------------------------------

    @property
    def connected(self) -> bool:
        """Whether connect() succeeded and disconnect() was not called since."""
        return self._robot is not None

    def connect(self) -> None:
        """Connect to the arm (and its hand, if it has one); the arm holds still."""
        if self._robot is not None:
            return
        address = str(self.config.address)
        realtime = (
            franky.RealtimeConfig.Enforce if self.config.realtime else franky.RealtimeConfig.Ignore
        )
        try:
            with scheduling_kept("connecting to the arm") as raised:
                robot = franky.Robot(address, realtime_config=realtime)
        except franky.RealtimeException as exc:
            raise DriverError(
                f"franka {address}: {exc}: run on a PREEMPT_RT kernel (docs/robot.md), or pass "
                "--no-realtime for a simulator"
            ) from None
        except franky.Exception as exc:
            raise DriverError(f"franka {address}: cannot connect: {exc}") from None
        self._control = raised[0] if raised else None
        self._hand = Hand.connect(address)
        self._adopt_limits(robot)
        with self._lock:
            self._robot = robot
            self._last = self._read(robot)
            self._last_feed = self._clock()
        self._check_end_effector()
        self._watch.clear()
        self._thread = threading.Thread(target=self._monitor, name="franka-monitor", daemon=True)
        self._thread.start()

    def disconnect(self) -> None:
        """Stop any motion, end the monitor and close the connection (idempotent)."""
        if self._robot is None:
            return
        self.stop()
        self._watch.set()
        if self._thread is not None:
            self._thread.join(2.0)
        with self._lock:
            self._robot = None
            if self._hand is not None:
                self._hand.close()
            self._hand = None

    def state(self) -> DriverState:
        """The last measurement (the monitor refreshes it as fast as the arm reports)."""
        with self._lock:
            if self._robot is None or self._last is None:
                raise NotConnected("FrankaDriver: call connect() first")
            m = self._last
            age = self._clock() - m.time
            # The monitor blocked reading the arm mid-motion (at rest, or just after a recovery
            # while the monitor backs off, an old reading is no danger).
            if age > STALL_S and self._fault is None and self._motion is Motion.EXECUTING:
                self._fail(
                    f"no state from the arm for {age:.1f} s (the driver's monitor is blocked "
                    f"reading it); "
                    f"{RECOVER_HINT}"
                )
            progress, index = None, None
            if self._segment is not None:
                progress = self._segment.progress(self._frozen(m.robot_time))
                index = self._segment.plan.joints.index_at(progress)
            return DriverState(
                m.q.copy(),
                m.tool_pose.copy(),
                m.gripper,
                m.time,
                self._motion,
                progress,
                index,
                self._fault,
            )

    def execute(self, trajectory: ToolTrajectory) -> FeasibilityReport:
        """Solve, check and start (or retarget to) ``trajectory`` (see the module docstring)."""
        with self._lock:
            robot, m = self._require()
            if self._fault is not None:
                raise DriverError(f"the arm is in an error state: {self._fault}")
            retarget = self._motion is Motion.EXECUTING and self._segment is not None
            tau = self._source_progress(m.robot_time) if retarget else float(trajectory.times[0])
            generation = self._generation
        join = trajectory_join_index(trajectory, tau)
        plan = solve_trajectory(self._planner, trajectory, m.q, join, self.config.ik)
        if self.config.retime:
            plan = limit_acceleration(retime_plan(self._planner, plan), self._accel)
        report = plan.report
        feasible = report.feasible_from(join) if self.config.strict else report.safe_from(join)
        if not feasible:
            raise InfeasibleTrajectory(report, join)
        with self._lock:
            robot, m = self._require()
            if generation != self._generation:
                raise DriverError("execute() superseded by a stop or another command while solving")
            if retarget and self._segment is not None:  # join where the arm is now
                tau = from_source_time(plan, self._source_progress(m.robot_time))
                join = plan.joints.nearest_index(tau)
            path = self._waypoints(plan, join, m.q)
            events = gripper_events(plan.joints, join, m.gripper)
            self._move(robot, _motion(path))
            self._segment = Segment(plan, path, m.robot_time, events, started=retarget)
            self._motion = Motion.EXECUTING
            self._last_feed = self._clock()
            self._generation += 1
        return report

    def stop(self) -> None:
        """Bring the arm to rest along its path (franky's joint stop motion)."""
        with self._lock:
            self._generation += 1
            if self._motion is Motion.EXECUTING:
                self._halt(Motion.STOPPED)

    def feed(self) -> None:
        """Reset the watchdog (a deadline already passed has stopped the arm for good)."""
        with self._lock:
            self._last_feed = self._clock()

    def recover(self) -> str:
        """franky's automatic error recovery, on request only; what it did, in words."""
        with self._lock:
            robot, _ = self._require()
            fault = self._fault
        try:
            ok = bool(robot.recover_from_errors())
        except Exception as exc:  # franky.Exception, or RuntimeError on a lost link
            raise DriverError(f"recovery failed: {' '.join(str(exc).split())}") from None
        if not ok:
            raise DriverError("recovery failed: the arm still reports errors")
        with self._lock:
            self._fault = None
            if self._motion is Motion.FAULT:
                self._motion = Motion.STOPPED
        return "recovered from: " + fault if fault else "nothing to recover: no error state"

    # -- for tests and the figures --------------------------------------------------------

    @property
    def plan(self) -> TrajectoryPlan | None:
        """The plan being (or last) executed."""
        return None if self._segment is None else self._segment.plan

    # -- internals ------------------------------------------------------------------------

    def _require(self) -> tuple[franky.Robot, Measurement]:
        if self._robot is None or self._last is None:
            raise NotConnected("FrankaDriver: call connect() first")
        return self._robot, self._last

    def _waypoints(self, plan: TrajectoryPlan, join: int, q_now: Array) -> Waypoints:
        limits = self._planner.limits.velocity
        fraction = self.config.blend_speed_fraction
        return waypoints(plan.joints, join, q_now, limits, self.config.blend_time, fraction)

    def _read(self, robot: franky.Robot) -> Measurement:
        s = robot.state
        gripper = None if self._hand is None else self._hand.width
        return Measurement(
            np.array(s.q, dtype=np.float64),
            np.array(s.dq, dtype=np.float64),
            _pose(s.O_T_EE),
            gripper,
            float(s.time.to_sec()),
            self._clock(),
            str(s.current_errors),
        )

    def _adopt_limits(self, robot: franky.Robot) -> None:
        """Plan with the velocity limits franky's motion generator enforces where they are
        tighter than the model's (franky-control 2.0 uses the Panda's 2.175 rad/s on joints 1-4
        of an FR3 too): a waypoint faster than them makes its planner fail (error -100), and
        the retiming must slow the plan down to what the arm will really run. Positions are
        planned :data:`POSITION_MARGIN_RAD` inside the model's limits."""
        franky_limits = np.array(robot.joint_velocity_limit.max, dtype=np.float64).reshape(-1)
        limits = self.arm.limits  # the model's: a reconnect must not narrow them again
        velocity = limits.velocity
        if franky_limits.shape == limits.velocity.shape:
            velocity = np.minimum(limits.velocity, franky_limits)
        margin = POSITION_MARGIN_RAD
        self._planner.limits = JointLimits(limits.lower + margin, limits.upper - margin, velocity)
        accel = np.array(robot.joint_acceleration_limit.max, dtype=np.float64).reshape(-1)
        if accel.shape == limits.velocity.shape:
            self._accel = accel

    def _check_end_effector(self) -> None:
        assert self._last is not None
        gap = float(np.linalg.norm(self.arm.fk(self._last.q)[:3] - self._last.tool_pose[:3]))
        if gap > EE_MISMATCH_M:
            log.warning(
                "franka: the arm's end effector is %.1f mm from the model's %r frame at the "
                "same joints: the tool poses are the arm's, the IK is the model's (set the "
                "hand in Desk, or give --tool-frame / --arm a model that matches)",
                gap * 1e3,
                self.arm.tool_frame,
            )

    def _move(self, robot: franky.Robot, motion: franky.Motion) -> None:
        """Start or take over a motion: a control loop franky starts for it inherits the
        priority libfranka chose at connect (:mod:`.scheduling`), the caller keeps its own."""
        with scheduled(self._control):
            robot.move(motion, asynchronous=True)

    def _halt(self, motion: Motion) -> None:
        """End the motion now (lock held): the arm decelerates along its path."""
        assert self._robot is not None and self._last is not None
        self._halt_robot_time = self._last.robot_time
        self._motion = motion
        try:
            self._move(self._robot, franky.JointStopMotion())
        except franky.Exception as exc:
            self._fault = fault_line("the stop failed", str(exc))
            self._motion = Motion.FAULT

    def _frozen(self, robot_time: float) -> float:
        return (
            robot_time
            if self._motion is Motion.EXECUTING
            else min(robot_time, self._halt_robot_time)
        )

    def _source_progress(self, robot_time: float) -> float:
        assert self._segment is not None
        return to_source_time(self._segment.plan, self._segment.progress(self._frozen(robot_time)))

    def _monitor(self) -> None:
        """Read the arm, give the hand its commands, watch the feed and the errors."""
        while not self._watch.is_set():
            robot = self._robot
            if robot is None:
                return
            try:
                m = self._read(robot)
            except Exception as exc:  # franky.Exception, or RuntimeError("Net Exception")
                with self._lock:
                    self._fail(fault_line("the connection to the arm failed", str(exc)))
                self._watch.wait(0.1)
                continue
            with self._lock:
                self._last = m
                try:
                    self._step(robot, m)
                except Exception as exc:  # franky raises RuntimeError too (its planner)
                    self._fail(fault_line("the arm's motion failed", str(exc)))
            self._watch.wait(MONITOR_PERIOD_S)

    def _step(self, robot: franky.Robot, m: Measurement) -> None:
        """One monitor tick (lock held)."""
        if self._fault is None and m.errors not in ("", "[]"):
            self._fail(fault_line("the arm reports errors", m.errors))
        if self._motion is not Motion.EXECUTING or self._segment is None:
            self._note_rest(m)
            return
        segment = self._segment
        if self._stalled(segment, m):
            return
        if not segment.started:
            # A motion from rest starts a few control cycles after it is commanded (~0.1 s on
            # franky-sim): its progress counts from then, not from the command.
            late = m.robot_time - segment.robot_start > START_TIMEOUT_S
            if robot.is_in_control or late:
                segment.started = True
                segment.robot_start = segment.robot_start if late else m.robot_time
            else:
                return
        progress = segment.progress(m.robot_time)
        times = segment.plan.joints.times
        while segment.events and times[segment.events[0][0]] <= progress:
            sample, width = segment.events.pop(0)
            if self._hand is not None:
                self._hand.command(width, sample)
        timeout = self.config.watchdog_timeout
        if timeout is not None and self._clock() - self._last_feed > timeout:
            self._halt(Motion.WATCHDOG)
            self._lapsed_at = time.monotonic()
            return
        end = float(times[-1])
        overrun = max(OVERRUN_MIN_S, OVERRUN_FRACTION * (end - float(times[0])))
        overdue = segment.elapsed(m.robot_time) - end
        if robot.is_in_control and overdue > overrun:
            gaps = np.abs(m.q - segment.path.q[-1])
            joint = int(np.argmax(gaps))
            self._fail(
                f"the motion did not end: still in control {overdue:.1f} s of the arm's "
                f"clock after its planned end at {end:.2f} s, joint {joint + 1} "
                f"{gaps[joint]:.4f} rad from its last waypoint; {RECOVER_HINT}"
            )
            log.debug("franka: overrun at q %s dq %s, goal %s", m.q, m.dq, segment.path.q[-1])
            self._halt_motion()
            return
        if not robot.is_in_control and progress >= end:
            try:
                robot.join_motion(0.0)
            except Exception as exc:  # franky.Exception, or its planner's RuntimeError
                self._fail(fault_line("the motion was aborted", str(exc)))
                return
            self._halt_robot_time = m.robot_time
            self._motion = Motion.FINISHED
        elif not robot.is_in_control and m.robot_time - segment.robot_start > segment.path.blend:
            try:  # the motion ended before its end: franky says why
                robot.join_motion(0.0)
            except Exception as exc:
                self._fail(fault_line("the motion was aborted", str(exc)))

    def _stalled(self, segment: Segment, m: Measurement) -> bool:
        """Whether the arm's clock has stood still for :data:`STALL_S` (then a fault)."""
        if m.robot_time > segment.clock_seen or segment.clock_advanced_at is None:
            segment.clock_seen = m.robot_time
            segment.clock_advanced_at = m.time
            return False
        still = m.time - segment.clock_advanced_at
        if still < STALL_S:
            return False
        self._fail(
            f"the arm's state stopped advancing: its clock stood at {m.robot_time:.3f} s for "
            f"{still:.1f} s during the motion (the control loop lost the arm); {RECOVER_HINT}"
        )
        self._halt_motion()  # should the loop come back, the old motion must not run on unwatched
        return True

    def _halt_motion(self) -> None:
        """Hand the arm a stop motion after a fault (lock held); a failure is logged."""
        if self._robot is None:
            return
        try:
            self._move(self._robot, franky.JointStopMotion())
        except Exception as exc:  # franky.Exception, or its planner's RuntimeError
            log.warning("franka: the stop after the fault failed: %s", " ".join(str(exc).split()))

    def _note_rest(self, m: Measurement) -> None:
        """After a watchdog stop, the time from the lapse to the arm at rest (the figure)."""
        lapsed = self._lapsed_at
        if lapsed is not None and float(np.max(np.abs(m.dq[STILL_JOINTS]))) < AT_REST_RAD_S:
            self.stop_latency = time.monotonic() - lapsed
            self._lapsed_at = None

    def _fail(self, reason: str) -> None:
        """An error state (lock held): the motion is over, the reason kept until recovery."""
        if self._fault is None:
            log.warning("franka: %s", reason)
        self._fault = reason
        if self._motion is Motion.EXECUTING and self._last is not None:
            self._halt_robot_time = self._last.robot_time
        self._motion = Motion.FAULT
        self._generation += 1


def _motion(path: Waypoints) -> franky.JointWaypointMotion:
    """franky's waypoint motion of ``path`` (minimum times in whole milliseconds)."""
    steps = np.maximum(np.round(path.dt * 1000.0), 1).astype(int)
    points = [
        franky.JointWaypoint(
            franky.JointState(q.tolist(), dq.tolist()), minimum_time=franky.Duration(int(ms))
        )
        for q, dq, ms in zip(path.q, path.dq, steps, strict=True)
    ]
    return franky.JointWaypointMotion(points)
