"""Slow a plan down for the arm's joint accelerations (franky's motion generator limits them).

The shared retiming (:mod:`shared.robot.retime`) keeps each joint under its velocity limit; a
real arm's motion generator also limits acceleration and jerk, and franky's planner fails
(error -111) on waypoints it cannot reach in time. Here the plan's peak joint acceleration,
second differences over the waypoints' samples, is kept under :data:`ACCEL_FRACTION` of
franky's limits by stretching the whole timeline by ``s = sqrt(peak / allowed)`` (accelerations
scale with 1/s²): a demonstration already within the limits is not touched. Uniform, so the
demonstrated rhythm is kept; the report's retiming says so.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from ..feasibility import Retiming
from ..trajectory import JointTrajectory
from ..trajectory_ik import TrajectoryPlan
from .waypoints import thin

Array = NDArray[np.float64]

#: Share of franky's acceleration limits a plan may use (its jerk limit needs the rest).
ACCEL_FRACTION = 0.5


def peak_ratio(times: Array, q: Array, accel_limits: Array) -> float:
    """Largest |q̈_j| / (ACCEL_FRACTION · limit_j) over the waypoints' samples."""
    keep = thin(times, 0)
    if keep.size < 3:
        return 0.0
    t, qk = times[keep], q[keep]
    dt = np.diff(t)
    if np.any(dt <= 0.0):
        return 0.0
    velocity = np.diff(qk, axis=0) / dt[:, None]
    accel = np.diff(velocity, axis=0) / (0.5 * (dt[1:] + dt[:-1]))[:, None]
    return float(np.max(np.abs(accel) / (ACCEL_FRACTION * accel_limits)))


def limit_acceleration(plan: TrajectoryPlan, accel_limits: Array) -> TrajectoryPlan:
    """``plan`` stretched uniformly until its accelerations are within the limits."""
    joints = plan.joints
    ratio = peak_ratio(joints.times, joints.q, accel_limits)
    if ratio <= 1.0:
        return plan
    scale = math.sqrt(ratio)
    t0 = float(joints.times[0])
    times = t0 + (joints.times - t0) * scale
    given = plan.report.retiming
    source = joints.times.copy() if given is None else given.source_times
    report = replace(
        plan.report,
        speeds=plan.report.speeds / scale,
        retiming=Retiming(source_times=source, times=times),
    )
    new = JointTrajectory(times, joints.q, joints.gripper)
    return replace(plan, tool=replace(plan.tool, times=times), joints=new, report=report)
