"""Inverse kinematics of whole trajectories: warm starts, unreachable samples, validation."""

from __future__ import annotations

import numpy as np
import pytest
from robot_testkit import ANG_TOL, POS_TOL, pose_errors, smooth_joints, tool_trajectory

from shared.engine.model import Demonstration
from shared.robot import InvalidTrajectory, ToolTrajectory, load_arm, solve_trajectory

ARM = load_arm()


def test_smooth_path_is_solved_warm_accurately_and_without_branch_flips() -> None:
    t, q = smooth_joints(200, 4.0)
    trajectory = tool_trajectory(ARM, t, q)
    plan = solve_trajectory(ARM, trajectory, q_start=q[0])
    assert plan.report.reachable
    pos, ang = pose_errors(ARM.fk_many(plan.joints.q), trajectory.poses)
    assert pos.max() <= POS_TOL and ang.max() <= ANG_TOL
    assert np.all(plan.joints.q >= ARM.limits.lower) and np.all(plan.joints.q <= ARM.limits.upper)
    # Warm starts: a couple of Gauss–Newton steps per sample, not a cold solve each.
    assert plan.iterations / trajectory.n < 4.0
    # The path moves each joint < 0.02 rad per sample: a flip to another branch would jump more.
    assert np.abs(np.diff(plan.joints.q, axis=0)).max() < 0.1


def test_cold_start_solves_the_whole_trajectory_too() -> None:
    t, q = smooth_joints(100, 4.0)
    plan = solve_trajectory(ARM, tool_trajectory(ARM, t, q))
    assert plan.report.reachable


def test_unreachable_samples_are_reported_by_index_and_the_rest_solved() -> None:
    t, q = smooth_joints(150, 3.0)
    poses = ARM.fk_many(q)
    far = [40, 41, 97]
    poses[far, 0] += 2.0  # 2 m away: out of reach of a 1.28 m arm
    plan = solve_trajectory(ARM, ToolTrajectory(t, poses), q_start=q[0])
    report = plan.report
    assert report.unreachable == tuple(far)
    assert np.all(report.position_errors[far] > 0.5)
    others = np.setdiff1d(np.arange(150), far)
    assert report.position_errors[others].max() <= POS_TOL
    assert not report.feasible
    assert "3 unreachable (first 40" in report.summary()


def test_solve_from_a_middle_sample_goes_both_ways() -> None:
    t, q = smooth_joints(120, 3.0)
    plan = solve_trajectory(ARM, tool_trajectory(ARM, t, q), q_start=q[60], start_index=60)
    assert plan.report.reachable
    assert plan.start_index == 60
    # Warm-started at the arm's joints, the start sample stays on the arm's branch.
    assert np.abs(plan.joints.q[60] - q[60]).max() < 1e-3


def test_start_index_outside_the_trajectory_is_refused() -> None:
    t, q = smooth_joints(10, 1.0)
    with pytest.raises(InvalidTrajectory, match="start_index 10"):
        solve_trajectory(ARM, tool_trajectory(ARM, t, q), start_index=10)


def test_tool_trajectory_validates_its_fields() -> None:
    pose = np.array([0.5, 0.0, 0.5, 0.0, 0.0, 0.0, 1.0])
    with pytest.raises(InvalidTrajectory, match="back in time"):
        ToolTrajectory(np.array([0.0, 1.0, 0.5]), np.tile(pose, (3, 1)))
    with pytest.raises(InvalidTrajectory, match="2 times for 3"):
        ToolTrajectory(np.array([0.0, 1.0]), np.tile(pose, (3, 1)))
    with pytest.raises(InvalidTrajectory, match="gripper"):
        ToolTrajectory(np.array([0.0, 1.0]), np.tile(pose, (2, 1)), gripper=np.zeros(1))
    with pytest.raises(InvalidTrajectory, match="quaternion"):
        ToolTrajectory(np.zeros(1), np.array([[0.5, 0.0, 0.5, 0.0, 0.0, 0.0, 3.0]]))


def test_a_demonstration_converts_to_a_tool_trajectory() -> None:
    t, q = smooth_joints(5, 1.0)
    demo = Demonstration("d", t, ARM.fk_many(q), (), gripper=np.linspace(0, 0.08, 5))
    trajectory = ToolTrajectory.of(demo)
    np.testing.assert_array_equal(trajectory.poses, demo.poses)
    assert trajectory.gripper is not None and trajectory.gripper[-1] == pytest.approx(0.08)
