"""Retiming of too-fast segments (shared.robot.retime) on IK-solved plans of the bundled arm."""

from __future__ import annotations

import numpy as np
from robot_testkit import smooth_joints

from shared.robot import ToolTrajectory, TrajectoryPlan, load_arm, solve_trajectory
from shared.robot.feasibility import joint_speeds
from shared.robot.retime import SPEED_FRACTION, from_source_time, retime_plan, to_source_time

ARM = load_arm()
T, Q = smooth_joints(61, 1.5)
POSES = ARM.fk_many(Q)


def _plan(times: np.ndarray) -> TrajectoryPlan:
    return solve_trajectory(ARM, ToolTrajectory(times, POSES), Q[0])


def test_a_feasible_plan_is_returned_unchanged() -> None:
    plan = _plan(T)
    assert plan.report.feasible
    assert retime_plan(ARM, plan) is plan


def test_only_the_too_fast_segments_get_longer_and_just_enough() -> None:
    times = T.copy()
    times[31:] = T[30] + (T[31:] - T[30]) / 10.0  # the second half 10x too quick
    plan = _plan(times)
    assert plan.report.too_fast and min(plan.report.too_fast) >= 30
    retimed = retime_plan(ARM, plan)
    retiming = retimed.report.retiming
    assert retiming is not None
    np.testing.assert_array_equal(retimed.joints.q, plan.joints.q)
    np.testing.assert_array_equal(retimed.tool.poses, plan.tool.poses)
    assert np.all(retiming.factors[:30] == 1.0) and retiming.slowed > 0
    ratio = np.max(joint_speeds(retimed.joints.times, retimed.joints.q) / ARM.limits.velocity, 1)
    assert np.all(ratio <= SPEED_FRACTION + 1e-9)
    # Just enough: every stretched segment has a joint at the fraction of its limit.
    stretched = retiming.factors > 1.0
    np.testing.assert_allclose(ratio[stretched], SPEED_FRACTION, rtol=1e-9)
    assert retimed.report.feasible


def test_repeated_given_times_map_to_the_first_of_their_samples() -> None:
    times = T.copy()
    times[1:4] = 0.0  # four samples at t = 0, the arm moving between them
    retimed = retime_plan(ARM, _plan(times))
    retiming = retimed.report.retiming
    assert retiming is not None and np.all(np.isinf(retiming.factors[:3]))
    assert from_source_time(retimed, 0.0) == retimed.joints.times[0] == 0.0
    assert retimed.joints.times[3] > 0.0
    assert from_source_time(retimed, float(times[10])) == retimed.joints.times[10]


def test_time_maps_go_back_and_forth() -> None:
    times = T / 5.0
    retimed = retime_plan(ARM, _plan(times))
    assert retimed.report.retiming is not None
    for i in (0, 17, 60):
        assert from_source_time(retimed, float(times[i])) == retimed.joints.times[i]
        assert to_source_time(retimed, float(retimed.joints.times[i])) == times[i]
