"""Inverse kinematics of single poses: accuracy, limits, unreachable targets, restarts."""

from __future__ import annotations

import numpy as np
import pytest
from robot_testkit import ANG_TOL, POS_TOL, pose_errors, random_joints

from shared.robot import IKOptions, InvalidTrajectory, load_arm, solve_pose

ARM = load_arm()


def test_random_reachable_targets_are_reached_within_01mm_and_01deg() -> None:
    # Reachable by construction: the FK of joint vectors within the limits.
    targets = ARM.fk_many(random_joints(ARM, 60, seed=11))
    for target in targets:
        result = solve_pose(ARM, target)
        assert result.reached
        # Checked on the FK of the returned joints, not on the solver's own error numbers.
        pos, ang = pose_errors(ARM.fk(result.q), target)
        assert pos <= POS_TOL and ang <= ANG_TOL
        assert abs(pos - result.position_error) < 1e-9
        assert ARM.within_limits(result.q, tolerance=0.0)


def test_most_cold_starts_need_no_restart() -> None:
    targets = ARM.fk_many(random_joints(ARM, 60, seed=12))
    results = [solve_pose(ARM, t, restarts=0) for t in targets]
    assert np.mean([r.reached for r in results]) >= 0.9


def test_targets_that_need_joints_on_their_limits_are_reached() -> None:
    q = random_joints(ARM, 20, seed=13)
    # Put two joints of each target exactly on a limit: the active set must let them sit there.
    q[:, 1] = ARM.limits.upper[1]
    q[:, 3] = ARM.limits.lower[3]
    first_attempt = 0
    for target in ARM.fk_many(q):
        result = solve_pose(ARM, target)
        assert result.reached
        assert ARM.within_limits(result.q, tolerance=0.0)
        first_attempt += result.attempts == 1
    # Plain clipping at the limits stalls here (15 of 20 without restarts when measured).
    assert first_attempt >= 18


def test_far_target_is_reported_unreachable_with_its_error() -> None:
    result = solve_pose(ARM, [2.0, 0.0, 0.5, 0.0, 0.0, 0.0, 1.0])
    assert not result.reached
    # Full reach is 0.968 m from the shoulder at (0, 0, 0.31).
    assert result.position_error > 2.0 - 1.0 - 0.01
    assert result.attempts == IKOptions().restarts + 1
    assert ARM.within_limits(result.q, tolerance=0.0)


def test_warm_start_near_the_solution_takes_few_iterations() -> None:
    q = random_joints(ARM, 10, seed=14)
    for qi in q:
        nudged = np.clip(qi + 0.01, ARM.limits.lower, ARM.limits.upper)
        result = solve_pose(ARM, ARM.fk(qi), q_init=nudged)
        assert result.reached and result.attempts == 1
        assert result.iterations <= 5


def test_results_are_reproducible() -> None:
    target = ARM.fk(random_joints(ARM, 1, seed=15)[0])
    a = solve_pose(ARM, target, q_init=np.full(7, 0.1))
    b = solve_pose(ARM, target, q_init=np.full(7, 0.1))
    np.testing.assert_array_equal(a.q, b.q)


def test_bad_target_is_refused() -> None:
    with pytest.raises(InvalidTrajectory, match="7 numbers"):
        solve_pose(ARM, np.tile([0.5, 0, 0.5, 0, 0, 0, 1.0], (2, 1)))
    with pytest.raises(InvalidTrajectory, match="quaternion"):
        solve_pose(ARM, [0.5, 0, 0.5, 0, 0, 0, 2.0])
