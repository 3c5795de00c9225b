"""Kinesthetic teaching: the robot's own tool-pose stream recorded into a demonstration.

The state loop hands every measurement to :meth:`Recorder.add` while a recording runs; at the
end :meth:`Recorder.demonstration` trims the still head and tail (the arm waiting for the hand
to move it, or for ``teach stop``), keeping one still sample at each end, and rebases the times
to start at 0 s. Stillness is within :data:`STILL_M` and :data:`STILL_RAD`, and the same gripper.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from shared.contract.messages import DemonstrationMsg, ReferenceEntry
from shared.engine.pose import quat_angle
from shared.errors import PbdError

Array = NDArray[np.float64]

STILL_M = 1e-5  # [m] a tool closer than this to where it was has not moved
STILL_RAD = 1e-4  # [rad] ... nor turned


class TeachError(PbdError, ValueError):
    """A recording cannot become a demonstration (too short); the text says why."""


class Recorder:
    """One recording: timed tool poses and gripper openings, and the scene's references."""

    def __init__(self, name: str, references: tuple[ReferenceEntry, ...], max_samples: int):
        self.name = name
        self.references = references
        self.max_samples = max_samples
        self._times: list[float] = []
        self._poses: list[Array] = []
        self._gripper: list[float] = []

    @property
    def n(self) -> int:
        """Samples recorded so far."""
        return len(self._times)

    @property
    def full(self) -> bool:
        """Whether the recording reached ``max_samples`` (later samples are dropped)."""
        return self.n >= self.max_samples

    def add(self, t_s: float, tool_pose: Array, gripper: float | None) -> None:
        """Record the tool pose at driver time ``t_s`` [s] and the gripper opening [m]."""
        if self.full or (self._times and t_s <= self._times[-1]):
            return  # full, or the same measurement twice (a poll faster than the clock)
        self._times.append(t_s)
        self._poses.append(np.array(tool_pose, dtype=np.float64))
        self._gripper.append(math.nan if gripper is None else float(gripper))

    def demonstration(self) -> DemonstrationMsg:
        """The recording as a demonstration (version 0: not stored), still ends trimmed."""
        if self.n < 2:
            raise TeachError(f"teach {self.name!r}: recorded {self.n} sample(s), need at least 2")
        times = np.array(self._times)
        poses = np.array(self._poses)
        gripper = np.array(self._gripper)
        first, last = _moving_span(poses, gripper)
        keep = slice(first, last + 1)
        has_gripper = not bool(np.all(np.isnan(gripper)))
        return DemonstrationMsg(
            name=self.name,
            times=times[keep] - times[first],
            poses=poses[keep],
            references=self.references,
            gripper=gripper[keep] if has_gripper else None,
        )


def _same(a: Array, b: Array, ga: float, gb: float) -> bool:
    same_gripper = (math.isnan(ga) and math.isnan(gb)) or ga == gb
    close = float(np.linalg.norm(a[:3] - b[:3])) <= STILL_M
    return same_gripper and close and float(quat_angle(a[3:], b[3:])) <= STILL_RAD


def _moving_span(poses: Array, gripper: Array) -> tuple[int, int]:
    """First and last sample to keep: one still sample before the motion and one after."""
    n = poses.shape[0]
    first = 0
    while first + 1 < n and _same(poses[first + 1], poses[0], gripper[first + 1], gripper[0]):
        first += 1
    last = n - 1
    while last - 1 > first and _same(poses[last - 1], poses[-1], gripper[last - 1], gripper[-1]):
        last -= 1
    if last - first < 1:  # never moved: keep the whole (still) recording
        return 0, n - 1
    return first, last
