"""The RobotDriver contract on the franka backend, over the libfranka protocol (franky-sim).

The clauses of tests/unit/robot/test_robot_contract.py, in real time: the arm moves by itself,
so each test waits on the arm's state with a deadline instead of stepping a clock. franky-sim
runs slower than real time on a loaded machine; the trajectory's progress follows the arm's own
clock, so the deadlines are generous and no check depends on wall-clock speed.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
from franka_testkit import ARM, connect, sideways
from franky_sim_proc import FrankySim, franky_sim
from service_procs import wait_until

from shared.robot import (
    DriverError,
    InfeasibleTrajectory,
    Motion,
    NotConnected,
    RobotDriver,
    ToolTrajectory,
)

DONE_S = 120.0  # [s] wall-clock deadline of a 1-2 s trajectory on a slow simulation


def _until(driver: RobotDriver, motion: Motion, what: str) -> None:
    wait_until(lambda: driver.state().motion is motion, DONE_S, what, poll_s=0.02)


def _at_rest(driver: RobotDriver) -> bool:
    return driver.state().motion is not Motion.EXECUTING


def test_the_backend_satisfies_the_protocol_and_refuses_calls_before_connect(
    sim: FrankySim,
) -> None:
    from shared.robot import DriverConfig, make_driver

    d = make_driver("franka", DriverConfig(arm=ARM, address=sim.address, realtime=False))
    assert isinstance(d, RobotDriver) and not d.connected
    with pytest.raises(NotConnected, match="connect"):
        d.state()
    with pytest.raises(DriverError, match="--robot-ip"):
        make_driver("franka", DriverConfig(arm=ARM))


def test_the_idle_arm_reports_its_joints_its_tool_as_the_model_has_it_and_the_hand(
    driver: RobotDriver,
) -> None:
    state = driver.state()
    assert state.motion is Motion.IDLE and state.progress is None and state.fault is None
    # The arm's own O_T_EE and the FR3 model's FK of the measured joints agree: the model's
    # tcp is libfranka's default end effector of the hand.
    np.testing.assert_allclose(ARM.fk(state.joint_positions)[:3], state.tool_pose[:3], atol=1e-4)
    assert state.gripper is not None and 0.0 <= state.gripper <= 0.08


def test_a_trajectory_is_followed_to_its_end_with_the_hand_at_its_samples(
    driver: RobotDriver,
) -> None:
    start = driver.state().tool_pose
    path = sideways(start, 0.08, 1.5)
    report = driver.execute(path)
    assert report.feasible and report.n == path.n
    seen = []

    def record() -> bool:
        seen.append(driver.state())
        return _at_rest(driver)

    wait_until(record, DONE_S, "the trajectory to finish", poll_s=0.02)
    final = driver.state()
    assert final.motion is Motion.FINISHED and final.sample_index == path.n - 1
    assert float(np.linalg.norm(final.tool_pose[:3] - path.poses[-1, :3])) <= 0.002
    # On its way the tool stayed near the path (the nearest of its samples, anywhere).
    gaps = [np.min(np.linalg.norm(path.poses[:, :3] - s.tool_pose[:3], axis=1)) for s in seen]
    assert max(gaps) <= 0.01
    # The hand: opened at the first sample, closed at the sample where the demonstration does.
    hand = driver._hand  # type: ignore[attr-defined]
    assert hand is not None and [s for s, _ in hand.commands][-1] == 50
    wait_until(lambda: (driver.state().gripper or 1.0) < 0.005, DONE_S, "the hand closed")


def test_an_unreachable_trajectory_is_refused_and_the_arm_keeps_going(driver: RobotDriver) -> None:
    start = driver.state().tool_pose
    path = sideways(start, -0.06, 1.5)
    driver.execute(path)
    far = path.poses.copy()
    far[[70, 80], 2] += 2.0
    with pytest.raises(InfeasibleTrajectory, match="2 unreachable"):
        driver.execute(ToolTrajectory(path.times, far))
    assert driver.state().motion is Motion.EXECUTING
    _until(driver, Motion.FINISHED, "the first trajectory to finish")


def test_too_fast_is_refused_without_retiming_and_slowed_down_with_it(sim: FrankySim) -> None:
    strict = connect(sim.address, retime=False)
    try:
        start = strict.state().tool_pose
        fast = sideways(start, 0.3, 0.2)
        with pytest.raises(InfeasibleTrajectory, match="too fast"):
            strict.execute(fast)
        assert strict.state().motion is Motion.IDLE
    finally:
        strict.disconnect()
    retimed = connect(sim.address)
    try:
        report = retimed.execute(sideways(retimed.state().tool_pose, -0.3, 0.2))
        assert report.retiming is not None and report.retiming.duration > 0.2
        _until(retimed, Motion.FINISHED, "the slowed-down trajectory")
    finally:
        retimed.disconnect()


def test_stop_brings_the_arm_to_rest_and_freezes_the_progress(driver: RobotDriver) -> None:
    path = sideways(driver.state().tool_pose, 0.1, 2.0)
    driver.execute(path)
    wait_until(lambda: (driver.state().progress or 0.0) > 0.5, DONE_S, "half a second in")
    driver.stop()
    stopped = driver.state()
    assert stopped.motion is Motion.STOPPED
    wait_until(
        lambda: float(np.max(np.abs(driver._last.dq[:6]))) < 0.01,  # type: ignore[attr-defined]
        DONE_S,
        "the arm at rest",
    )
    assert driver.state().progress == stopped.progress  # frozen where it stopped


def test_the_watchdog_stops_the_arm_when_the_feed_lapses(sim: FrankySim) -> None:
    d = connect(sim.address, watchdog=0.3)
    try:
        d.execute(sideways(d.state().tool_pose, -0.1, 2.0))
        _until(d, Motion.WATCHDOG, "the watchdog")
        wait_until(lambda: d.stop_latency is not None, DONE_S, "the arm at rest")  # type: ignore[attr-defined]
        d.feed()  # too late: a new execute() is needed
        assert d.state().motion is Motion.WATCHDOG
    finally:
        d.disconnect()


def test_a_retarget_joins_at_the_current_progress_and_ends_on_the_new_path(
    driver: RobotDriver,
) -> None:
    path = sideways(driver.state().tool_pose, 0.08, 2.0)
    driver.execute(path)
    wait_until(lambda: (driver.state().progress or 0.0) > 0.6, DONE_S, "0.6 s in")
    shifted = ToolTrajectory(path.times, path.poses + np.r_[0.0, 0.0, 0.02, 0, 0, 0, 0])
    driver.execute(shifted)
    assert (driver.state().progress or 0.0) >= 0.6  # joined, not started over
    _until(driver, Motion.FINISHED, "the retargeted trajectory")
    end = driver.state().tool_pose
    assert float(np.linalg.norm(end[:3] - shifted.poses[-1, :3])) <= 0.002


def test_a_new_trajectory_after_finishing_starts_from_its_beginning(driver: RobotDriver) -> None:
    there = sideways(driver.state().tool_pose, 0.04, 1.0)
    driver.execute(there)
    _until(driver, Motion.FINISHED, "the first trajectory's end")
    back = ToolTrajectory(there.times, there.poses[::-1].copy())
    driver.execute(back)
    state = driver.state()
    assert state.motion is Motion.EXECUTING and state.progress == pytest.approx(0.0, abs=0.05)
    _until(driver, Motion.FINISHED, "the way back")
    end = driver.state().tool_pose[:3]
    assert float(np.linalg.norm(end - there.poses[0, :3])) <= 0.002


def test_disconnect_stops_the_motion(sim: FrankySim) -> None:
    d = connect(sim.address)
    d.execute(sideways(d.state().tool_pose, -0.08, 2.0))
    wait_until(lambda: (d.state().progress or 0.0) > 0.3, DONE_S, "0.3 s in")
    d.disconnect()
    assert not d.connected
    with pytest.raises(NotConnected):
        d.state()
    again = connect(sim.address)
    try:
        assert again.state().motion is Motion.IDLE
    finally:
        again.disconnect()


@contextmanager
def _moving_on_a_simulator_of_its_own() -> Iterator[tuple[FrankySim, RobotDriver]]:
    """A simulator for this test alone (it will be harmed) and a driver 0.2 s into a motion."""
    with franky_sim() as own:
        d = connect(own.address)
        try:
            d.execute(sideways(d.state().tool_pose, 0.08, 3.0))
            wait_until(lambda: (d.state().progress or 0.0) > 0.2, DONE_S, "0.2 s in")
            yield own, d
        finally:
            d.disconnect()


def test_a_lost_arm_is_a_fault_with_its_reason_and_recovery_is_explicit() -> None:
    with _moving_on_a_simulator_of_its_own() as (own, d):
        own.kill()
        _until(d, Motion.FAULT, "the fault")
        fault = d.state().fault
        assert fault is not None and "connection to the arm failed" in fault
        assert "pbd robot recover" in fault
        with pytest.raises(DriverError, match="error state"):
            d.execute(sideways(d.state().tool_pose, 0.01, 1.0))
        with pytest.raises(DriverError, match="recovery failed"):
            d.recover()


def test_a_frozen_arm_is_a_fault_with_its_reason_not_an_endless_motion() -> None:
    # The simulator stopped mid-motion (SIGSTOP) stands for a control loop that lost the arm:
    # the driver must say so within its stall time, not report "executing" for ever.
    with _moving_on_a_simulator_of_its_own() as (own, d):
        own.pause()
        try:
            _until(d, Motion.FAULT, "the fault")
        finally:
            own.resume()
        fault = d.state().fault
        assert fault is not None and "pbd robot recover" in fault, fault
        # libfranka's own receive timeout usually comes first; the driver's stall checks
        # (the arm's clock standing still, no state at all) are the net beneath it.
        reasons = ("UDP receive", "stopped advancing", "no state from the arm")
        assert any(r in fault for r in reasons), fault
        with pytest.raises(DriverError, match="error state"):
            d.execute(sideways(d.state().tool_pose, 0.01, 1.0))


class _NeverEnding:
    """The arm, except that franky says a motion is in control for ever (a motion that does
    not end: the driver must not report "executing" without limit)."""

    def __init__(self, robot: object) -> None:
        self._robot = robot

    @property
    def is_in_control(self) -> bool:
        return True

    def __getattr__(self, name: str) -> object:
        return getattr(self._robot, name)


def test_a_motion_that_does_not_end_is_stopped_as_a_fault_after_its_overrun(
    sim: FrankySim,
) -> None:
    d = connect(sim.address)
    try:
        d._robot = _NeverEnding(d._robot)  # type: ignore[attr-defined]
        d.execute(sideways(d.state().tool_pose, 0.03, 1.0))
        _until(d, Motion.FAULT, "the overrun fault")
        fault = d.state().fault
        assert fault is not None and "did not end" in fault and "pbd robot recover" in fault
    finally:
        d.disconnect()


def test_connecting_leaves_the_callers_scheduling_and_the_control_loop_gets_the_priority(
    sim: FrankySim,
) -> None:
    # libfranka raises the constructing thread to SCHED_FIFO 99 when it may (as root): the
    # caller keeps its own (processes it starts would inherit it), and the control loop franky
    # starts for a motion runs at what libfranka chose (under load it misses cycles otherwise).
    before = (os.sched_getscheduler(0), os.sched_getparam(0).sched_priority)
    d = connect(sim.address)
    try:
        assert (os.sched_getscheduler(0), os.sched_getparam(0).sched_priority) == before
        raised = d._control  # type: ignore[attr-defined]
        if raised is None:
            pytest.skip("this process may not raise a thread's priority (not root, no rtprio)")
        d.execute(sideways(d.state().tool_pose, 0.03, 1.0))
        wait_until(lambda: (d.state().progress or 0.0) > 0.1, DONE_S, "the motion")
        policies = [p for tid in os.listdir("/proc/self/task") if (p := _policy(tid))]
        assert (raised.policy, raised.priority) in policies, policies
        assert (os.sched_getscheduler(0), os.sched_getparam(0).sched_priority) == before
        _until(d, Motion.FINISHED, "the end")
    finally:
        d.disconnect()


def _policy(tid: str) -> tuple[int, int] | None:
    """(policy, real-time priority) of a thread of this process, from /proc (proc(5)); None
    for a thread that ended meanwhile."""
    try:
        stat = Path(f"/proc/self/task/{tid}/stat").read_text()
    except FileNotFoundError:
        return None
    fields = stat.rsplit(")", 1)[1].split()
    return int(fields[38]), int(fields[37])  # fields 41 (policy) and 40 (rt_priority)
