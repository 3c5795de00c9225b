"""The simulated guiding hand: a path for the arm, approached from where the arm is.

A hand takes the arm from where it rests to the start of the path, then along the path. The
approach is one extra sample (the arm's current pose) before the path, spaced so that no joint
goes faster than :data:`APPROACH_SPEED_FRACTION` of its limit (at least :data:`MIN_APPROACH_S`),
using the IK solution of the path's first pose from the current joints, which is where the
driver's own warm-started solve will land. Then the driver plays the path at its own timing:
a path too fast for the arm is refused like any trajectory.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from shared.engine.pose import quat_angle
from shared.robot import ArmModel, InvalidTrajectory, ToolTrajectory, solve_pose
from shared.robot.arms import ready_seed

Array = NDArray[np.float64]

APPROACH_SPEED_FRACTION = 0.3  # of each joint's velocity limit
MIN_APPROACH_S = 0.5  # [s]
AT_START_M = 1e-4  # [m] closer than this (and AT_START_RAD) the approach is skipped
AT_START_RAD = 1e-3  # [rad]


def guided(arm: ArmModel, path: ToolTrajectory, q_now: Array, tool_now: Array) -> ToolTrajectory:
    """``path`` preceded by the approach from the arm's joints ``q_now`` [rad] (tool pose
    ``tool_now``); ``path`` itself when the tool is already at its first pose.

    Raises :class:`InvalidTrajectory` when the path's first pose is out of reach.
    """
    start = path.poses[0]
    gap_m = float(np.linalg.norm(start[:3] - tool_now[:3]))
    if gap_m <= AT_START_M and float(quat_angle(start[3:], tool_now[3:])) <= AT_START_RAD:
        return path
    ik = solve_pose(arm, start, q_now)
    if not ik.reached:
        raise InvalidTrajectory(
            f"the path's first pose is out of reach ({ik.position_error * 1000:.1f} mm away)"
        )
    ratio = np.abs(ik.q - q_now) / (APPROACH_SPEED_FRACTION * arm.limits.velocity)
    approach_s = max(MIN_APPROACH_S, float(np.max(ratio)))
    times = np.concatenate(([path.times[0] - approach_s], path.times))
    poses = np.vstack((tool_now, path.poses))
    gripper = None
    if path.gripper is not None:
        gripper = np.concatenate(([np.nan], path.gripper))  # NaN: keep the gripper as it is
    return ToolTrajectory(times, poses, gripper)


#: Where the simulated arm rests at start: 0.45 m in front of the base, 0.35 m up, the tool
#: pointing down (180° about y; 180° about x would put joint 7 at its limit). The bundled arm's
#: home, straight up, is singular: IK from it fails even for reachable poses.
READY_POSE = np.array([0.45, 0.0, 0.35, 0.0, 1.0, 0.0, 0.0])


def ready_joints(arm: ArmModel) -> Array:
    """Joints [rad] putting the tool at :data:`READY_POSE`, solved from the arm's ready seed
    (:mod:`shared.robot.arms`: elbow bent, wrist down), or ``arm.home()`` if IK fails (an arm
    that cannot reach it)."""
    seed = np.clip(ready_seed(arm), arm.limits.lower, arm.limits.upper)
    ik = solve_pose(arm, READY_POSE, seed)
    return ik.q if ik.reached else arm.home()
