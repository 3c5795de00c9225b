"""Inverse kinematics of a whole tool trajectory, warm-started sample to sample.

Consecutive samples of a demonstration are close, so the solution of one sample is an excellent
start for the next (a few Gauss–Newton iterations) and keeps the arm on one IK branch: no elbow
flips between samples. Random restarts are used only when a warm start fails, and only a few
(``restarts``), because on a trajectory a restart can land on another branch — the feasibility
report then shows it as a joint-speed spike.

A driver that joins a trajectory mid-way (a new trajectory while executing the old one) solves
from ``start_index`` forwards with the arm's current joints, and backwards from there for the
earlier samples, so the whole plan lies on the branch the arm is on.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .arm import ArmModel
from .avoid import avoid
from .collision import ArmCollision
from .errors import InvalidTrajectory
from .feasibility import DEFAULT_LIMIT_MARGIN, FeasibilityReport, assess
from .ik import IKOptions, IKResult, solve_pose
from .trajectory import JointTrajectory, ToolTrajectory

Array = NDArray[np.float64]

#: Random restarts per sample when its warm start fails.
TRAJECTORY_RESTARTS = 3


@dataclass(frozen=True, eq=False)
class TrajectoryPlan:
    """A tool trajectory with its joint solution and feasibility.

    Attributes:
        tool: the trajectory that was solved.
        joints: the joint trajectory (same times and gripper); unreachable samples carry the
            closest joint vector IK found, and are listed in ``report.unreachable``.
        report: reach, limits and speeds.
        start_index: the sample the solve started from (warm-started with ``q_start``).
        iterations: IK iterations over all samples.
    """

    tool: ToolTrajectory
    joints: JointTrajectory
    report: FeasibilityReport
    start_index: int
    iterations: int


def solve_trajectory(
    arm: ArmModel,
    trajectory: ToolTrajectory,
    q_start: ArrayLike | None = None,
    start_index: int = 0,
    options: IKOptions | None = None,
    restarts: int = TRAJECTORY_RESTARTS,
    limit_margin: float = DEFAULT_LIMIT_MARGIN,
) -> TrajectoryPlan:
    """Solve every sample of ``trajectory``; never raises for unreachable samples (see report).

    ``q_start`` is the arm's current joint vector [rad]: the start of the solve at
    ``start_index``. Without it the start sample is solved cold (from ``arm.home()`` with the
    full number of restarts of ``options``).
    """
    opts = options or IKOptions()
    n = trajectory.n
    if not 0 <= start_index < n:
        raise InvalidTrajectory(f"start_index {start_index} is outside 0..{n - 1}")
    solve = functools.partial(
        _solve, arm, trajectory, q_start, start_index, opts, restarts, limit_margin
    )
    if not trajectory.obstacles:
        return solve(None)
    # With obstacles: the plain solution if it is clear of them (swinging the elbow costs joint
    # speed), else one swung clear by the arm's redundancy (.avoid), whichever collides less.
    collision = ArmCollision(arm, trajectory.obstacles)
    plain = solve(collision)
    if not plain.report.collisions or arm.n_joints <= 6:
        # Clear already; or an arm without a redundant joint (a UR): it has no self-motion to
        # swing along, and the report says that its collisions are refused, not avoided.
        return plain
    avoided = solve(collision, avoid_too=True)
    return avoided if len(avoided.report.collisions) < len(plain.report.collisions) else plain


def _solve(
    arm: ArmModel,
    trajectory: ToolTrajectory,
    q_start: ArrayLike | None,
    start_index: int,
    opts: IKOptions,
    restarts: int,
    limit_margin: float,
    collision: ArmCollision | None,
    avoid_too: bool = False,
) -> TrajectoryPlan:
    """:func:`solve_trajectory`'s work: with ``collision``, the clearances are measured, and with
    ``avoid_too`` every solution near an obstacle is swung clear of it too."""
    n = trajectory.n
    q = np.zeros((n, arm.n_joints))
    p_err = np.zeros(n)
    r_err = np.zeros(n)
    iterations = 0

    def clear(result: IKResult, i: int) -> IKResult:
        if collision is None or not avoid_too:
            return result
        return avoid(arm, collision, result, trajectory.poses[i], opts)

    # The start sample: warm from the arm's joints, with the full restart budget if that fails.
    first = clear(
        solve_pose(arm, trajectory.poses[start_index], q_start, opts, restarts=opts.restarts),
        start_index,
    )
    q[start_index], p_err[start_index], r_err[start_index] = (
        first.q,
        first.position_error,
        first.orientation_error,
    )
    iterations += first.iterations
    for order in (range(start_index + 1, n), range(start_index - 1, -1, -1)):
        last_good = first.q
        for i in order:
            # A seed per sample keeps restarts reproducible and independent of the order.
            res = clear(
                solve_pose(
                    arm,
                    trajectory.poses[i],
                    last_good,
                    opts,
                    restarts=restarts,
                    seed=opts.seed + i,
                    validate=False,
                ),
                i,
            )
            q[i], p_err[i], r_err[i] = res.q, res.position_error, res.orientation_error
            iterations += res.iterations
            # An unreachable sample's best effort is often a stretched, singular arm: the next
            # sample starts from the last reached one instead.
            if res.reached:
                last_good = res.q
    joints = JointTrajectory(trajectory.times, q, trajectory.gripper)
    clearances = None if collision is None else collision.clearances(q)
    report = assess(
        arm,
        joints,
        p_err,
        r_err,
        opts.position_tolerance,
        opts.orientation_tolerance,
        limit_margin,
        clearances,
    )
    return TrajectoryPlan(trajectory, joints, report, start_index, iterations)
