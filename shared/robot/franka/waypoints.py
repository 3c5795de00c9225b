"""An IK plan as joint waypoints for the arm's own motion generator (franky's Ruckig).

The plan's samples become waypoints ``(q_i, q̇_i, Δt_i)``: the joints of sample ``i``, the
velocity through it (central differences over the plan's, possibly retimed, sample times; zero
at the last sample, where the arm stops) and the time since the previous waypoint as the
waypoint's minimum time. franky then plans a jerk-limited path through them at 1 kHz inside the
control loop; a segment its acceleration limits cannot make in ``Δt_i`` takes a little longer.

Not every sample: franky plans each waypoint as its own jerk-limited move onto a position *and*
a velocity, and such a move takes tens of milliseconds however close the next sample is, so a
demonstration at 100 Hz (or a fast retimed one at 300 Hz) fed sample by sample runs many times
slower than its timing (measured on franky-sim: a 0.28 s plan of 101 samples still running
after 9 s). Waypoints are therefore at least :data:`MIN_SEGMENT_S` apart (the last sample always
one); between them the motion generator's own smooth path stands in for the samples, which the
path error of docs/robot.md measures.

The first waypoint is the join sample, reached from where the arm is: after a blend long enough
that the blend's own peak speed stays below ``speed_fraction`` of each joint's limit (the rule
of the kinematic simulator's blend, :mod:`shared.robot.sim`), and no shorter than one sample
interval. Pure: no franky import.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..trajectory import JointTrajectory

Array = NDArray[np.float64]

#: Peak speed of a smooth blend per unit offset and duration (smoothstep: 1.5).
_PEAK = 1.5
#: The shortest time franky is given for a waypoint [s] (its control period is 1 ms).
MIN_STEP_S = 0.002
#: Waypoints are at least this far apart in the plan's time [s] (module docstring): at 50 ms
#: a 2 s motion ran in 2.03 s, every sample (10 ms) in 2.16 s, on franky-sim.
MIN_SEGMENT_S = 0.05


@dataclass(frozen=True, eq=False)
class Waypoints:
    """Waypoints from sample ``join`` on.

    Attributes:
        q: (m, j) joints [rad].
        dq: (m, j) joint velocities through each waypoint [rad/s].
        dt: (m,) minimum time of each waypoint since the previous one [s] (the first: the blend).
        join: the plan's sample of the first waypoint.
        samples: (m,) the plan's sample of each waypoint.
        blend: time given to reach the first waypoint from the arm [s].
    """

    q: Array
    dq: Array
    dt: Array
    join: int
    blend: float
    samples: NDArray[np.int64]


def blend_time(offset: Array, velocity_limits: Array, minimum: float, fraction: float) -> float:
    """Time [s] to absorb a joint ``offset`` [rad] at ``fraction`` of the velocity limits."""
    ratio = np.abs(offset) / (fraction * velocity_limits)
    peak = _PEAK * float(np.max(ratio)) if ratio.size else 0.0
    return max(minimum, peak)


def waypoints(
    joints: JointTrajectory,
    join: int,
    q_now: Array,
    velocity_limits: Array,
    blend_minimum: float,
    speed_fraction: float,
) -> Waypoints:
    """The waypoints of ``joints`` from sample ``join`` for an arm at ``q_now`` [rad]."""
    times, q = joints.times, joints.q
    with np.errstate(divide="ignore", invalid="ignore"):  # repeated times: no velocity
        dq = np.gradient(q, times, axis=0) if times.size > 1 else np.zeros_like(q)
    dq = np.where(np.isfinite(dq), dq, 0.0)
    dq[-1] = 0.0  # the arm stops at the end
    dq = np.clip(dq, -velocity_limits, velocity_limits)
    keep = thin(times, join)
    interval = float(np.min(np.diff(times[keep]))) if keep.size > 1 else MIN_STEP_S
    minimum = max(blend_minimum if _moved(q[join], q_now) else 0.0, MIN_STEP_S)
    minimum = min(minimum, interval) if not _moved(q[join], q_now) else minimum
    blend = blend_time(q[join] - q_now, velocity_limits, minimum, speed_fraction)
    dt = np.concatenate(([blend], np.maximum(np.diff(times[keep]), MIN_STEP_S)))
    return Waypoints(q[keep].copy(), dq[keep].copy(), dt, join, blend, keep)


def thin(times: Array, join: int) -> NDArray[np.int64]:
    """The samples from ``join`` that become waypoints: ``join``, then every sample at least
    :data:`MIN_SEGMENT_S` after the last one kept, and the last sample."""
    keep = [join]
    for i in range(join + 1, times.size):
        if times[i] - times[keep[-1]] >= MIN_SEGMENT_S or i == times.size - 1:
            keep.append(i)
    return np.array(keep, dtype=np.int64)


def _moved(a: Array, b: Array) -> bool:
    return bool(np.max(np.abs(a - b)) > 1e-3)  # [rad]: beyond IK noise and sensor noise


#: Gripper openings closer than this [m] are the same command.
GRIPPER_SAME_M = 0.005


def gripper_events(
    joints: JointTrajectory, join: int, width_now: float | None
) -> list[tuple[int, float]]:
    """``(sample, opening [m])`` commands for the hand from sample ``join`` on.

    A change of the demonstrated opening is one command, given at the sample where the change
    starts, with the opening it ends at (a demonstration's gripper may ramp over a few samples;
    the hand moves at its own speed). A first opening that differs from ``width_now`` is
    commanded at the join sample. NaN samples keep the last command.
    """
    if joints.gripper is None:
        return []
    events: list[tuple[int, float]] = []
    last = width_now
    g = joints.gripper
    i = join
    while i < joints.n:
        if np.isnan(g[i]) or (last is not None and abs(g[i] - last) <= GRIPPER_SAME_M):
            i += 1
            continue
        start = i
        while i + 1 < joints.n and not np.isnan(g[i + 1]) and abs(g[i + 1] - g[i]) > 1e-6:
            i += 1  # follow the ramp to where it settles
        events.append((start, float(g[i])))
        last = float(g[i])
        i += 1
    return events
