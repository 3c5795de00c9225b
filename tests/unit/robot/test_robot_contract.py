"""The RobotDriver contract, run against every registered backend (sim and mock)."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.typing import NDArray
from robot_testkit import ANG_TOL, POS_TOL, connected_driver, pose_errors, smooth_joints

from shared.robot import (
    DriverConfig,
    InfeasibleTrajectory,
    ManualClock,
    Motion,
    NotConnected,
    RobotDriver,
    ToolTrajectory,
    UnknownBackend,
    load_arm,
    make_driver,
    register_backend,
)
from shared.robot.backends import CLOCKED

Array = NDArray[np.float64]
ARM = load_arm()
T, Q = smooth_joints(81, 2.0)  # samples every 25 ms
POSES = ARM.fk_many(Q)
GRIPPER = np.where(T < 1.0, 0.08, 0.0)  # open, then close at t = 1 s
TRAJECTORY = ToolTrajectory(T, POSES, GRIPPER)


@pytest.fixture(params=CLOCKED)
def backend(request: pytest.FixtureRequest) -> str:
    name: str = request.param
    return name


def _at_sample(driver: RobotDriver, i: int) -> None:
    state = driver.state()
    pos, ang = pose_errors(state.tool_pose, POSES[i])
    assert pos <= POS_TOL and ang <= ANG_TOL, (i, pos, ang)
    assert state.sample_index == i


def test_backend_satisfies_the_protocol(backend: str) -> None:
    assert isinstance(make_driver(backend, DriverConfig(arm=ARM)), RobotDriver)


def test_calls_before_connect_are_refused(backend: str) -> None:
    driver = make_driver(backend, DriverConfig(arm=ARM))
    assert not driver.connected
    with pytest.raises(NotConnected, match="connect"):
        driver.state()
    with pytest.raises(NotConnected):
        driver.execute(TRAJECTORY)


def test_idle_arm_reports_its_initial_joints_and_pose(backend: str) -> None:
    driver, clock = connected_driver(backend, ARM, Q[10])
    clock.advance(5.0)
    state = driver.state()
    assert state.motion is Motion.IDLE and state.progress is None
    np.testing.assert_allclose(state.joint_positions, Q[10])
    np.testing.assert_allclose(state.tool_pose, POSES[10], atol=1e-12)
    assert state.gripper == 0.0 and state.time == 5.0


def test_samples_are_reached_at_their_times_then_it_finishes(backend: str) -> None:
    driver, clock = connected_driver(backend, ARM, Q[0])
    report = driver.execute(TRAJECTORY)
    assert report.feasible and report.n == TRAJECTORY.n
    for i in range(0, TRAJECTORY.n, 8):
        clock.advance(float(T[i] - clock()))
        _at_sample(driver, i)
        state = driver.state()
        assert state.motion is Motion.EXECUTING or i == TRAJECTORY.n - 1
        assert state.gripper == pytest.approx(GRIPPER[i])
    clock.advance(1.5)
    state = driver.state()
    assert state.motion is Motion.FINISHED
    _at_sample(driver, TRAJECTORY.n - 1)
    assert state.gripper == pytest.approx(0.0)
    np.testing.assert_allclose(state.tool_pose, ARM.fk(state.joint_positions), atol=POS_TOL)


def test_unreachable_trajectory_is_refused_and_the_arm_keeps_going(backend: str) -> None:
    driver, clock = connected_driver(backend, ARM, Q[0])
    driver.execute(TRAJECTORY)
    clock.advance(0.5)
    poses = POSES.copy()
    poses[[60, 70], 2] += 2.0
    with pytest.raises(InfeasibleTrajectory, match="2 unreachable") as info:
        driver.execute(ToolTrajectory(T, poses))
    assert info.value.report.unreachable == (60, 70)
    clock.advance(0.5)
    assert driver.state().motion is Motion.EXECUTING
    _at_sample(driver, 40)


def _driver(
    backend: str, retime: bool = True, strict: bool = True
) -> tuple[RobotDriver, ManualClock]:
    clock = ManualClock()
    config = DriverConfig(
        arm=ARM, clock=clock, q_initial=Q[0], watchdog_timeout=None, retime=retime, strict=strict
    )
    driver = make_driver(backend, config)
    driver.connect()
    return driver, clock


def test_too_fast_trajectory_is_refused_without_retiming_unless_not_strict(backend: str) -> None:
    fast = ToolTrajectory(T / 20.0, POSES)
    driver, _ = _driver(backend, retime=False)
    with pytest.raises(InfeasibleTrajectory, match="too fast"):
        driver.execute(fast)
    assert driver.state().motion is Motion.IDLE
    lax, _ = _driver(backend, retime=False, strict=False)
    report = lax.execute(fast)
    assert report.too_fast and report.retiming is None


def test_too_fast_segments_are_slowed_down_and_the_others_keep_their_timing(backend: str) -> None:
    # The second half runs 8x faster than the first: only it needs more time.
    times = np.concatenate((T[:41], T[40] + (T[41:] - T[40]) / 8.0))
    driver, clock = _driver(backend)
    report = driver.execute(ToolTrajectory(times, POSES, GRIPPER))
    retiming = report.retiming
    assert retiming is not None and report.feasible and not report.too_fast
    np.testing.assert_array_equal(retiming.source_times, times)
    np.testing.assert_array_equal(retiming.times[:41], times[:41])
    assert retiming.slowed > 0 and np.all(retiming.factors[:40] == 1.0)
    assert np.all(np.max(report.speeds / report.velocity_limits, axis=1) <= 0.95 + 1e-9)
    assert "slowed" in report.summary()
    # It plays on the new timing: sample 60 is reached at its retimed time, and it ends there.
    clock.advance(float(retiming.times[60]))
    _at_sample(driver, 60)
    clock.advance(float(retiming.times[-1] - retiming.times[60]) + 0.01)
    assert driver.state().motion is Motion.FINISHED
    _at_sample(driver, TRAJECTORY.n - 1)


def test_a_retarget_of_a_retimed_trajectory_joins_at_the_same_sample(backend: str) -> None:
    times = np.concatenate((T[:41], T[40] + (T[41:] - T[40]) / 8.0))
    driver, clock = _driver(backend)
    first = driver.execute(ToolTrajectory(times, POSES)).retiming
    assert first is not None
    clock.advance(float(first.times[60]))
    shifted = POSES.copy()
    shifted[:, 1] += 0.005
    second = driver.execute(ToolTrajectory(times, shifted)).retiming
    assert second is not None
    # Joined at sample 60 of the new trajectory (its given time), not at the retimed clock time.
    assert driver.state().sample_index == 60
    clock.advance(float(second.times[-1] - second.times[60]) + 0.5)  # past the end and the blend
    state = driver.state()
    assert state.motion is Motion.FINISHED
    pos, ang = pose_errors(state.tool_pose, shifted[-1])
    assert pos <= POS_TOL and ang <= ANG_TOL


def test_a_retarget_inside_a_stretched_segment_keeps_the_progress_and_the_limits(
    backend: str,
) -> None:
    times = np.concatenate((T[:41], T[40] + (T[41:] - T[40]) / 8.0))
    driver, clock = _driver(backend)
    first = driver.execute(ToolTrajectory(times, POSES)).retiming
    assert first is not None
    # 70 % of the way through the stretched segment 60 → 61: the nearest sample is 61, but the
    # arm still has the rest of segment 60 to play.
    tau = float(first.times[60] + 0.7 * (first.times[61] - first.times[60]))
    clock.advance(tau)
    assert driver.state().progress == pytest.approx(tau)
    shifted = POSES.copy()
    shifted[:, 1] += 0.002
    report = driver.execute(ToolTrajectory(times, shifted))
    second = report.retiming
    assert second is not None
    # Same timing, nearly the same joints: the progress continues where it was (the retimed
    # clock), not at the given time of that moment (~0.45 s earlier).
    assert driver.state().progress == pytest.approx(tau, abs=0.01)
    assert second.factors[60] > 1.0  # the segment the arm is in was retimed too
    assert np.max(report.speeds[60:] / report.velocity_limits) <= 0.95 + 1e-9


def test_samples_at_one_time_are_played_from_the_first(backend: str) -> None:
    # Two samples with one time stamp and different poses: an instant jump, which retiming gives
    # a duration; playback must start at the first sample, not skip to the second.
    times = np.concatenate(([0.0], T[1:]))
    times[1] = 0.0
    driver, _clock = _driver(backend)
    report = driver.execute(ToolTrajectory(times, POSES))
    assert report.retiming is not None and report.retiming.factors[0] == np.inf
    assert "of no duration given" in report.summary()
    state = driver.state()
    assert state.progress == 0.0 and state.sample_index == 0


def test_stop_freezes_the_arm(backend: str) -> None:
    driver, clock = connected_driver(backend, ARM, Q[0])
    driver.execute(TRAJECTORY)
    clock.advance(0.5)
    driver.stop()
    frozen = driver.state()
    clock.advance(1.0)
    later = driver.state()
    assert later.motion is Motion.STOPPED
    np.testing.assert_array_equal(later.joint_positions, frozen.joint_positions)
    assert later.progress == pytest.approx(0.5)


def test_watchdog_stops_when_feeding_stops(backend: str) -> None:
    driver, clock = connected_driver(backend, ARM, Q[0], watchdog=0.2)
    driver.execute(TRAJECTORY)
    for _ in range(6):  # fed every 0.1 s up to t = 0.6 s
        clock.advance(0.1)
        driver.feed()
        assert driver.state().motion is Motion.EXECUTING
    clock.advance(1.0)  # no feed: the deadline was t = 0.8 s
    state = driver.state()
    assert state.motion is Motion.WATCHDOG
    assert state.progress == pytest.approx(0.8)
    _at_sample(driver, 32)
    driver.feed()  # too late: a new execute() is needed
    clock.advance(0.1)
    assert driver.state().motion is Motion.WATCHDOG


def test_disconnect_stops_motion(backend: str) -> None:
    driver, clock = connected_driver(backend, ARM, Q[0])
    driver.execute(TRAJECTORY)
    clock.advance(0.25)
    driver.disconnect()
    assert not driver.connected
    with pytest.raises(NotConnected):
        driver.state()
    clock.advance(1.0)
    driver.connect()
    state = driver.state()
    assert state.motion is Motion.STOPPED
    assert state.progress == pytest.approx(0.25)


def test_retarget_joins_the_new_trajectory_at_the_current_progress(backend: str) -> None:
    driver, clock = connected_driver(backend, ARM, Q[0])
    driver.execute(TRAJECTORY)
    clock.advance(1.0)
    shifted = POSES.copy()
    shifted[:, 1] += 0.01  # the engine moved the trajectory 1 cm sideways
    report = driver.execute(ToolTrajectory(T, shifted))
    assert report.feasible
    clock.advance(0.75)  # well after the blend
    state = driver.state()
    assert state.progress == pytest.approx(1.75)
    assert state.sample_index == 70
    pos, ang = pose_errors(state.tool_pose, shifted[70])
    assert pos <= POS_TOL and ang <= ANG_TOL


def test_a_new_trajectory_after_finishing_starts_from_its_beginning(backend: str) -> None:
    driver, clock = connected_driver(backend, ARM, Q[0])
    driver.execute(TRAJECTORY)
    clock.advance(3.0)
    assert driver.state().motion is Motion.FINISHED
    back = ToolTrajectory(T, POSES[::-1].copy())
    driver.execute(back)
    assert driver.state().progress == pytest.approx(0.0)


def test_unknown_backend_lists_the_known_ones() -> None:
    with pytest.raises(UnknownBackend, match=r"'kuka'.*franka, mock, sim"):
        make_driver("kuka")


def test_backends_are_registered_once() -> None:
    with pytest.raises(ValueError, match="already registered"):
        register_backend("sim", lambda config: make_driver("mock", config))


def test_advance_needs_a_manual_clock() -> None:
    from shared.robot import DriverError, SimDriver

    driver = SimDriver(DriverConfig(arm=ARM, clock=lambda: 12.0))
    driver.connect()
    with pytest.raises(DriverError, match="ManualClock"):
        driver.advance(0.1)
    manual = SimDriver(DriverConfig(arm=ARM, clock=ManualClock()))
    manual.connect()
    assert manual.advance(0.25).time == 0.25
