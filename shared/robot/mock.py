"""The perfect arm: the tool is exactly at the commanded sample, at the sample's time.

No interpolation and no blend: at progress τ the tool pose *is* the last sample due at τ (it
jumps from sample to sample), the joints are that sample's IK solution and the gripper its last
command. Useful to test what a service sends, independent of any arm's behaviour between samples.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .playback import PlaybackDriver, Segment

Array = NDArray[np.float64]


class MockDriver(PlaybackDriver):
    """Backend ``"mock"``: the same contract as ``"sim"``, with exact sample poses."""

    def _blend_duration(self, offset: Array) -> float:
        return 0.0

    def _pose_at(self, segment: Segment, t: float) -> tuple[Array, Array, float | None]:
        plan = segment.plan
        k = plan.joints.index_at(segment.progress(t))
        held = plan.joints.gripper_held(segment.progress(t))
        gripper = segment.gripper_switch if held is None else held
        return plan.joints.q[k].copy(), plan.tool.poses[k].copy(), gripper
