"""Slow down the segments of a joint trajectory that the arm cannot follow at their timing.

An adapted trajectory keeps the demonstrated timing, but the adaptation may have stretched a
part of it: a robot that starts far from the demonstrated start must cover the extra distance
in the time the demonstration took for its first samples. Executed as timed, that part would
exceed joint velocity limits. Retiming stretches only those segments, each by just as much as
its fastest joint needs, and leaves every other segment at its demonstrated duration:

    Δt'_i = max(Δt_i, max_j |Δq_ij| / (f · v_j)),

with v_j the joint's velocity limit [rad/s] and f = :data:`SPEED_FRACTION` < 1, so that the
stretched segments run a little below the limits rather than exactly on them. Nothing is
retimed unless some segment is really above a limit. Poses, joints and gripper
commands are kept; only the times change, and the plan's
:class:`~shared.robot.feasibility.Retiming` keeps the old ones, so that a retarget can find "the
same moment" on the demonstrated time axis (:func:`to_source_time`, :func:`from_source_time`).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from .arm import ArmModel
from .feasibility import Retiming, joint_speeds
from .trajectory import JointTrajectory
from .trajectory_ik import TrajectoryPlan

Array = NDArray[np.float64]

#: Stretched segments run their limiting joint at this fraction of its velocity limit.
SPEED_FRACTION = 0.95


def retime_plan(arm: ArmModel, plan: TrajectoryPlan) -> TrajectoryPlan:
    """``plan`` with its too-fast segments stretched (module docstring).

    Returns ``plan`` itself when no segment exceeds a limit. The new plan's report has the
    speeds of the new times and carries the :class:`Retiming`; reach, joint limits and
    clearances do not depend on the timing and are kept.
    """
    report = plan.report
    if not report.too_fast:
        return plan
    joints = plan.joints
    dt = np.diff(joints.times)
    step = np.abs(np.diff(joints.q, axis=0))
    need = np.max(step / (arm.limits.velocity * SPEED_FRACTION), axis=1)
    times = joints.times[0] + np.concatenate(([0.0], np.cumsum(np.maximum(dt, need))))
    new_joints = JointTrajectory(times, joints.q, joints.gripper)
    # Only the speeds change with the timing; reach, limits and clearances stay as assessed.
    speeds = joint_speeds(times, joints.q)
    new_report = replace(
        report,
        speeds=speeds,
        too_fast=tuple(int(i) for i in np.flatnonzero(np.any(speeds > arm.limits.velocity, 1))),
        retiming=Retiming(source_times=joints.times.copy(), times=times),
    )
    tool = replace(plan.tool, times=times)
    return replace(plan, tool=tool, joints=new_joints, report=new_report)


def to_source_time(plan: TrajectoryPlan, tau: float) -> float:
    """The given-timing time [s] of progress ``tau`` on ``plan`` (identity if not retimed)."""
    retiming = plan.report.retiming
    if retiming is None:
        return tau
    return float(np.interp(tau, retiming.times, retiming.source_times))


def from_source_time(plan: TrajectoryPlan, tau: float) -> float:
    """The progress [s] on ``plan`` of given-timing time ``tau`` (identity if not retimed).

    Samples may share a given time (an instant jump that retiming gave a duration); ``tau`` on
    such a time maps to the *first* of them, so that playback does not skip the stretched
    segments (``np.interp`` would return the last).
    """
    retiming = plan.report.retiming
    if retiming is None:
        return tau
    source, times = retiming.source_times, retiming.times
    i = int(np.searchsorted(source, tau, side="left"))
    if i >= source.size:
        return float(times[-1])
    if i == 0 or source[i] == tau:
        return float(times[i])
    w = (tau - source[i - 1]) / (source[i] - source[i - 1])
    return float(times[i - 1] + w * (times[i] - times[i - 1]))
