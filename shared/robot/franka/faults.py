"""Franka error states in words: what the arm refused or stopped for, and what to do about it.

libfranka reports a stopped motion as an exception whose text names the error flags, e.g.
``libfranka: Move command aborted: motion aborted by reflex! ["joint_reflex"]``, and the robot
state carries the same flags (``current_errors``, ``last_motion_errors``; franky prints them as
``[joint_reflex, ...]``). This module turns either into one line for ``RobotStatus.error``:
the flags, what they mean, and that recovery is an explicit command. Pure: no franky import.
"""

from __future__ import annotations

import re
from collections.abc import Iterable

#: What an error flag means, for the ones an operator meets (libfranka's ``Errors``).
MEANINGS: dict[str, str] = {
    "joint_reflex": "a collision: a joint torque exceeded its threshold",
    "cartesian_reflex": "a collision: a force at the tool exceeded its threshold",
    "joint_position_limits_violation": "a joint moved past its limit",
    "cartesian_position_limits_violation": "the arm moved past a virtual wall",
    "self_collision_avoidance_violation": "the arm would have hit itself",
    "joint_velocity_violation": "a joint exceeded its velocity limit",
    "cartesian_velocity_violation": "the tool exceeded its velocity limit",
    "power_limit_violation": "the motion needed more power than allowed",
    "instability_detected": "the controller became unstable",
    "tau_j_range_violation": "a torque sensor reading was out of range",
    "communication_constraints_violation": (
        "the 1 kHz control loop missed packets (a real-time kernel and a direct wired link are "
        "needed)"
    ),
    "joint_motion_generator_position_limits_violation": "the commanded motion left a joint limit",
    "joint_motion_generator_velocity_limits_violation": "the commanded motion was too fast",
    "joint_motion_generator_velocity_discontinuity": "the commanded motion was too abrupt",
    "joint_motion_generator_acceleration_discontinuity": "the commanded motion was too abrupt",
    "joint_position_motion_generator_start_pose_invalid": (
        "the motion did not start where the arm is"
    ),
    "max_goal_pose_deviation_violation": "the arm did not reach its goal (blocked?)",
    "max_path_pose_deviation_violation": "the arm deviated from its path (blocked?)",
}

#: What every fault line ends with: recovery is never automatic.
RECOVER_HINT = "clear the cause, then `pbd robot recover`"

_FLAGS = re.compile(r"\[([^\]]*)\]")


def error_names(text: str) -> list[str]:
    """The error flags named in ``text`` (franky's ``str(errors)`` or an exception message)."""
    names: list[str] = []
    for group in _FLAGS.findall(text):
        for raw in group.split(","):
            name = raw.strip().strip("\"'")
            if name and name not in names:
                names.append(name)
    return names


def describe(names: Iterable[str]) -> str:
    """``joint_reflex (a collision: …), …`` for the given flags."""
    parts = [f"{n} ({MEANINGS[n]})" if n in MEANINGS else n for n in names]
    return ", ".join(parts)


def fault_line(what: str, text: str) -> str:
    """One line: ``what`` happened, the flags in ``text`` explained (or the text itself)."""
    names = error_names(text)
    reason = describe(names) if names else " ".join(text.split())
    return f"{what}: {reason}; {RECOVER_HINT}"
