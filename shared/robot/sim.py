"""The simulated arm: the IK joint trajectory played at the demonstrated timing.

Joints are interpolated linearly between samples (a sample is reached exactly at its time), the
tool pose is their forward kinematics, the gripper opening is interpolated like the joints.
Joining a plan away from where the arm is (a retarget, or a first trajectory that does not start
at the arm) blends the difference out:

    q(t) = clip(q_plan(τ) + (1 − s(u))·(q_switch − q_plan(τ_switch)), limits),
    u = (t − t_switch) / T,

with the smoothstep ``s`` (so the blend adds no velocity step when it ends). ``T`` is at least
``blend_time`` and long enough that the blend's own peak speed, 1.5·|offset|/T, stays below
``blend_speed_fraction`` of each joint's velocity limit.

Limitations: kinematic only (no dynamics, no tracking error, no acceleration limits), and
``stop()`` halts instantly.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .playback import PlaybackDriver, Segment, smoothstep

Array = NDArray[np.float64]

# Peak speed of the smoothstep blend per unit offset and duration: max s'(u) = 1.5.
_SMOOTHSTEP_PEAK = 1.5
# Offsets below this [rad] need no blend (IK noise between two solves of the same pose).
_NO_BLEND = 1e-9


class SimDriver(PlaybackDriver):
    """A Pinocchio-based kinematic simulator of the arm (backend ``"sim"``)."""

    def _blend_duration(self, offset: Array) -> float:
        largest = float(np.max(np.abs(offset))) if offset.size else 0.0
        if largest < _NO_BLEND:
            return 0.0
        ratio = np.abs(offset) / (self.config.blend_speed_fraction * self.arm.limits.velocity)
        return max(self.config.blend_time, _SMOOTHSTEP_PEAK * float(np.max(ratio)))

    def _pose_at(self, segment: Segment, t: float) -> tuple[Array, Array, float | None]:
        joints = segment.plan.joints
        tau = segment.progress(t)
        # fade: how much of the joining offset is left (1 at the switch, 0 once blended).
        fade = 0.0
        if segment.blend > 0.0:
            fade = 1.0 - smoothstep((t - segment.t_switch) / segment.blend)
        q = joints.q_at(tau)
        if fade > 0.0:
            q = q + fade * (segment.q_switch - joints.q_at(segment.tau_switch))
        # The blend of two in-limit configurations can overshoot a limit by a hair: clip.
        q = np.clip(q, self.arm.limits.lower, self.arm.limits.upper)
        return q, self.arm.fk(q), self._gripper(segment, tau, fade)

    @staticmethod
    def _gripper(segment: Segment, tau: float, fade: float) -> float | None:
        joints = segment.plan.joints
        target = joints.gripper_at(tau)
        if target is None:
            return segment.gripper_switch
        start = joints.gripper_at(segment.tau_switch)
        if fade > 0.0 and segment.gripper_switch is not None and start is not None:
            return target + fade * (segment.gripper_switch - start)
        return target
