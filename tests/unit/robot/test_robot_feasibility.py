"""The feasibility report: joint speeds against hand computation, limits, too-fast segments."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.typing import NDArray
from robot_testkit import smooth_joints, tool_trajectory

from shared.robot import (
    FeasibilityReport,
    JointTrajectory,
    joint_speeds,
    load_arm,
    solve_trajectory,
)
from shared.robot.feasibility import assess

Array = NDArray[np.float64]

ARM = load_arm()
VMAX_A3 = float(ARM.limits.velocity[2])  # [rad/s] velocity limit of the third joint, 128°/s


def test_joint_speeds_by_hand() -> None:
    times = np.array([0.0, 0.1, 0.3, 0.3, 0.3])
    q = np.array([[0.0, 0.0], [0.2, -0.1], [0.2, 0.3], [0.2, 0.3], [0.5, 0.3]])
    speeds = joint_speeds(times, q)
    expected = [[2.0, 1.0], [0.0, 2.0], [0.0, 0.0], [math.inf, 0.0]]
    np.testing.assert_allclose(speeds, expected)


def _report(times: Array, q: Array) -> FeasibilityReport:
    joints = JointTrajectory(times, q)
    zeros = np.zeros(len(times))
    return assess(ARM, joints, zeros, zeros, 1e-4, 1e-3)


def test_too_fast_segments_and_time_scale() -> None:
    n = 6
    times = np.arange(n, dtype=np.float64) * 0.1
    q = np.tile(np.array([0.1, 0.5, 0.0, -1.0, 0.0, 0.5, 0.0]), (n, 1))
    # Third joint: 0.2 rad per 0.1 s (2.0 rad/s, allowed), then 0.25 rad in 0.1 s (2.5 rad/s).
    q[:, 2] = [0.0, 0.2, 0.4, 0.65, 0.9, 0.9]
    report = _report(times, q)
    assert math.degrees(VMAX_A3) == pytest.approx(128.0, abs=1e-4)
    assert report.too_fast == (2, 3)
    np.testing.assert_allclose(report.max_speed[2], 2.5)
    np.testing.assert_allclose(report.time_scale, 2.5 / VMAX_A3)
    assert report.reachable and not report.feasible
    assert report.feasible_from(4)
    assert "1.12x slower" in report.summary()


def test_samples_at_a_joint_limit_are_listed() -> None:
    times = np.array([0.0, 1.0, 2.0])
    q = np.zeros((3, 7))
    q[1, 1] = ARM.limits.upper[1]
    q[2, 6] = ARM.limits.lower[6] + 1e-4
    report = _report(times, q)
    assert report.at_limit == (1, 2)
    assert report.at_limit_joints[1].tolist() == [False, True] + [False] * 5
    assert report.at_limit_joints[2, 6]


def test_report_speeds_of_a_solved_trajectory_are_its_finite_differences() -> None:
    t, q = smooth_joints(80, 2.0, speed=3.0)
    plan = solve_trajectory(ARM, tool_trajectory(ARM, t, q), q_start=q[0])
    by_hand = np.abs(np.diff(plan.joints.q, axis=0)) / (t[1] - t[0])
    np.testing.assert_allclose(plan.report.speeds, by_hand, rtol=1e-12)
    np.testing.assert_allclose(plan.report.max_speed, by_hand.max(axis=0))


def test_fast_demonstration_is_flagged_and_its_slow_copy_is_not() -> None:
    t, q = smooth_joints(100, 4.0, speed=1.0)
    slow = solve_trajectory(ARM, tool_trajectory(ARM, t, q), q_start=q[0]).report
    # The same path in a tenth of the time: ten times the joint speeds.
    fast = solve_trajectory(ARM, tool_trajectory(ARM, t / 10.0, q), q_start=q[0]).report
    assert slow.feasible and slow.time_scale < 1.0
    assert not fast.feasible and fast.too_fast
    np.testing.assert_allclose(fast.time_scale, 10.0 * slow.time_scale, rtol=1e-6)
