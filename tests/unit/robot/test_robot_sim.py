"""The simulator's own behaviour: timing, smooth retargeting, blends, interpolation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from robot_testkit import ANG_TOL, POS_TOL, connected_driver, pose_errors, smooth_joints

from shared.robot import (
    DriverState,
    ManualClock,
    Motion,
    RobotDriver,
    SimDriver,
    ToolTrajectory,
    load_arm,
)

ARM = load_arm()
T, Q = smooth_joints(201, 4.0)  # samples every 20 ms
POSES = ARM.fk_many(Q)
DT = 0.01  # [s] polling step of the tests below


def test_after_t_seconds_the_tool_is_at_the_sample_due_at_t() -> None:
    driver, clock = connected_driver("sim", ARM, Q[0])
    driver.execute(ToolTrajectory(T, POSES))
    for t in (0.4, 1.0, 1.62, 2.5, 3.98):
        clock.advance(t - clock())
        state = driver.state()
        i = round(t / 0.02)
        pos, ang = pose_errors(state.tool_pose, POSES[i])
        assert pos <= POS_TOL and ang <= ANG_TOL, (t, pos, ang)
        assert state.progress == pytest.approx(t)


def test_between_samples_the_joints_are_interpolated_not_held() -> None:
    driver, clock = connected_driver("sim", ARM, Q[0])
    plan_report = driver.execute(ToolTrajectory(T, POSES))
    assert plan_report.feasible
    clock.advance(1.01)  # half way between samples 50 and 51
    joints = driver.state().joint_positions
    assert isinstance(driver, SimDriver)
    plan = driver.plan
    assert plan is not None
    expected = 0.5 * (plan.joints.q[50] + plan.joints.q[51])
    np.testing.assert_allclose(joints, expected, atol=1e-12)


def _poll(driver: RobotDriver, clock: ManualClock, steps: int) -> list[DriverState]:
    """The states seen polling every DT seconds, ``steps`` times."""
    states = []
    for _ in range(steps):
        clock.advance(DT)
        states.append(driver.state())
    return states


def test_retarget_mid_execution_blends_without_a_jump() -> None:
    driver, clock = connected_driver("sim", ARM, Q[0])
    driver.execute(ToolTrajectory(T, POSES))
    before = _poll(driver, clock, 150)
    shifted = POSES.copy()
    shifted[:, 0] += 0.05  # 5 cm: switching without a blend would jump 5 cm in one step
    driver.execute(ToolTrajectory(T, shifted))
    after = _poll(driver, clock, 150)
    states = before + after
    xyz = np.array([s.tool_pose[:3] for s in states])
    q = np.array([s.joint_positions for s in states])
    step = np.linalg.norm(np.diff(xyz, axis=0), axis=1)
    nominal = np.linalg.norm(np.diff(POSES[:, :3], axis=0), axis=1).max() / 2.0  # per 10 ms
    # The blend adds at most 1.5 · 5 cm / 0.3 s = 0.25 m/s, i.e. 2.5 mm per 10 ms step.
    assert step.max() <= nominal + 0.0026
    assert np.all(np.abs(np.diff(q, axis=0)) / DT <= ARM.limits.velocity)
    # ... and it lands on the new trajectory, at the sample matching the progress.
    pos, ang = pose_errors(after[-1].tool_pose, shifted[150])
    assert after[-1].progress == pytest.approx(3.0)
    assert pos <= POS_TOL and ang <= ANG_TOL


def test_a_far_start_is_blended_within_the_velocity_limits() -> None:
    # The arm starts 0.6 rad away (per joint) from the plan: the blend takes long enough.
    q_far = np.clip(Q[0] + 0.6, ARM.limits.lower, ARM.limits.upper)
    driver, clock = connected_driver("sim", ARM, q_far)
    driver.execute(ToolTrajectory(T, POSES))
    states = _poll(driver, clock, 410)
    q = np.array([q_far] + [s.joint_positions for s in states])
    speeds = np.abs(np.diff(q, axis=0)) / DT
    assert np.all(speeds <= ARM.limits.velocity)
    assert states[-1].motion is Motion.FINISHED
    pos, _ = pose_errors(states[-1].tool_pose, POSES[-1])
    assert pos <= POS_TOL


def test_gripper_is_interpolated_between_commands_and_held_where_none() -> None:
    gripper = np.full(T.shape, math.nan)
    gripper[50], gripper[150] = 0.08, 0.0  # open at 1 s, closed at 3 s, nothing between
    driver, clock = connected_driver("sim", ARM, Q[0])
    driver.execute(ToolTrajectory(T, POSES, gripper))
    clock.advance(0.5)
    assert driver.state().gripper == pytest.approx(0.0)  # before the first command: as it was
    clock.advance(1.5)
    assert driver.state().gripper == pytest.approx(0.04)
    clock.advance(2.0)
    assert driver.state().gripper == pytest.approx(0.0)


def test_mock_jumps_from_sample_to_sample() -> None:
    driver, clock = connected_driver("mock", ARM, Q[0])
    driver.execute(ToolTrajectory(T, POSES))
    clock.advance(1.019)  # just before sample 51 is due
    np.testing.assert_array_equal(driver.state().tool_pose, POSES[50])
