"""Whether a solved joint trajectory can be executed as demonstrated.

Four checks per trajectory, each reported with sample indices and never hidden by clipping:

- reach: samples whose tool pose IK could not reach (position or orientation error above the
  tolerance of :class:`~shared.robot.ik.IKOptions`);
- joint limits: samples where a joint sits on (within ``limit_margin`` of) one of its limits —
  legal, but the arm has no room left there and IK may have bent elsewhere to get around it;
- speed: joint speeds at the demonstrated timing, by finite differences over the sample times,
  against the velocity limits. ``time_scale`` is how many times slower the trajectory would have
  to run for every joint to stay within its limit;
- collisions: samples where some collision body of the arm comes closer than a margin to one of
  the trajectory's obstacles (:mod:`.collision`; only when it has obstacles).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .arm import ArmModel
from .collision import Clearances
from .errors import DriverError
from .trajectory import JointTrajectory

Array = NDArray[np.float64]

#: A joint this close to a position limit [rad] counts as at the limit.
DEFAULT_LIMIT_MARGIN = 1e-3
#: An arm body closer than this to an obstacle [m] counts as a collision: the bodies are simple
#: shapes, the obstacle its bounding sphere, and a real arm tracks its joints with some error.
COLLISION_MARGIN = 0.01
COLLISION_MARGIN_MM = COLLISION_MARGIN * 1e3


def joint_speeds(times: Array, q: Array) -> Array:
    """Speeds (n-1, j) [rad/s] between consecutive samples: ``|q[i+1] - q[i]| / (t[i+1] - t[i])``.

    Two samples at the same time with different joint positions give ``inf`` (an instant jump);
    with the same positions, 0.
    """
    dq = np.abs(np.diff(q, axis=0))
    dt = np.diff(times)[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        speed = np.where(dt > 0.0, dq / np.where(dt > 0.0, dt, 1.0), np.where(dq > 0, np.inf, 0))
    result: Array = speed.astype(np.float64)
    return result


@dataclass(frozen=True, eq=False)
class Retiming:
    """How a trajectory was slowed down to keep its joints within their velocity limits.

    Attributes:
        source_times: (n,) sample times as given [s].
        times: (n,) sample times as executed [s]; no segment is shorter than before.
    """

    source_times: Array
    times: Array

    @property
    def factors(self) -> Array:
        """(n-1,) how many times longer each segment takes (1: unchanged; inf: it had none)."""
        before, after = np.diff(self.source_times), np.diff(self.times)
        with np.errstate(divide="ignore", invalid="ignore"):
            result: Array = np.where(
                before > 0.0, after / before, np.where(after > before, np.inf, 1.0)
            )
        return result

    @property
    def slowed(self) -> int:
        """Number of segments that take longer than given."""
        return int(np.count_nonzero(self.factors > 1.0))

    @property
    def duration(self) -> float:
        """Executed duration [s]."""
        return float(self.times[-1] - self.times[0])

    def summary(self) -> str:
        """One line for logs."""
        factors = self.factors
        finite = factors[np.isfinite(factors)]
        most = f"up to {float(finite.max()):.2f}x" if finite.size else "none timed"
        if finite.size < factors.size:
            most += f", {factors.size - finite.size} of no duration given one"
        before = float(self.source_times[-1] - self.source_times[0])
        return (
            f"slowed {self.slowed} segments ({most}) to keep the joints within their speed "
            f"limits: {before:.2f} s -> {self.duration:.2f} s"
        )


@dataclass(frozen=True, eq=False)
class FeasibilityReport:
    """Reach, limits and speed of one joint trajectory (see the module docstring).

    Attributes:
        position_errors: (n,) tool position error per sample [m].
        orientation_errors: (n,) tool orientation error per sample [rad].
        unreachable: indices of the samples IK could not reach.
        at_limit: indices of the samples with a joint at a position limit.
        at_limit_joints: (n, j) which joints are at a limit, per sample.
        speeds: (n-1, j) joint speeds between consecutive samples [rad/s].
        velocity_limits: (j,) [rad/s].
        too_fast: indices i of the segments (sample i to i+1) with a joint above its limit.
        retiming: how the timing was changed before these speeds were measured (None: the
            trajectory's own timing; :mod:`shared.robot.retime`).
        clearances: per sample, the closest pair of arm body and obstacle (None: no obstacles).
        collisions: indices of the samples closer than the collision margin to an obstacle.
        redundancy: joints beyond the 6 a tool pose fixes (1 for a 7-joint arm, 0 for a UR);
            without any, nothing can swing clear of an obstacle and the summary says so.
    """

    position_errors: Array
    orientation_errors: Array
    unreachable: tuple[int, ...]
    at_limit: tuple[int, ...]
    at_limit_joints: NDArray[np.bool_]
    speeds: Array
    velocity_limits: Array
    too_fast: tuple[int, ...]
    retiming: Retiming | None = None
    clearances: Clearances | None = None
    collisions: tuple[int, ...] = ()
    redundancy: int = 1

    @property
    def n(self) -> int:
        """Number of samples."""
        return int(self.position_errors.shape[0])

    @property
    def max_speed(self) -> Array:
        """(j,) largest speed of each joint [rad/s] (zeros for a single sample)."""
        if self.speeds.shape[0] == 0:
            return np.zeros(self.velocity_limits.shape)
        result: Array = self.speeds.max(axis=0)
        return result

    @property
    def time_scale(self) -> float:
        """Largest speed-to-limit ratio over all joints: > 1 means too fast by that factor."""
        ratio = self.max_speed / self.velocity_limits
        return float(np.max(ratio)) if ratio.size else 0.0

    @property
    def reachable(self) -> bool:
        """Every sample reached."""
        return not self.unreachable

    @property
    def feasible(self) -> bool:
        """Every sample reached, clear of the obstacles, every joint within its velocity limit."""
        return self.feasible_from(0)

    def feasible_from(self, start: int) -> bool:
        """Feasible from sample ``start`` on (a driver joining a trajectory mid-way)."""
        return self.safe_from(start) and not any(i >= start for i in self.too_fast)

    def safe_from(self, start: int) -> bool:
        """From sample ``start`` on, every sample reached and clear of the obstacles (what a
        driver enforces even when it executes too-fast trajectories as they are)."""
        return not any(i >= start for i in self.unreachable) and not any(
            i >= start for i in self.collisions
        )

    def summary(self, start: int = 0) -> str:
        """One line for logs and error replies."""
        bad_reach = [i for i in self.unreachable if i >= start]
        bad_speed = [i for i in self.too_fast if i >= start]
        parts = [f"{self.n} samples" + (f" (from sample {start})" if start else "")]
        if bad_reach:
            worst = int(np.argmax(self.position_errors))
            parts.append(
                f"{len(bad_reach)} unreachable (first {bad_reach[0]}, worst error "
                f"{self.position_errors[worst] * 1e3:.1f} mm at sample {worst})"
            )
        bad_collision = [i for i in self.collisions if i >= start]
        if bad_collision and self.clearances is not None:
            worst = bad_collision[int(np.argmin(self.clearances.distance[bad_collision]))]
            parts.append(
                f"the arm comes within {COLLISION_MARGIN_MM:g} mm of an obstacle at "
                f"{len(bad_collision)} samples (first {bad_collision[0]}; closest "
                f"{self.clearances.distance[worst] * 1e3:.1f} mm at sample {worst}: "
                f"{self.clearances.body[worst]} and {self.clearances.obstacle[worst]!r})"
            )
            if self.redundancy <= 0:
                parts.append(NO_REDUNDANCY)
        if bad_speed:
            parts.append(
                f"joints too fast on {len(bad_speed)} segments (first {bad_speed[0]}): run "
                f"{self.time_scale:.2f}x slower"
            )
        if self.retiming is not None:
            parts.append(self.retiming.summary())
        if self.at_limit:
            parts.append(f"{len(self.at_limit)} samples at a joint limit")
        if not bad_reach and not bad_speed and not bad_collision:
            parts.append("feasible")
        return "; ".join(parts)


#: What a collision of an arm without a redundant joint adds to the summary: its policy.
NO_REDUNDANCY = (
    "the arm has no redundant joint (a 6-D tool pose fixes all its joints): nothing can swing "
    "clear without moving the tool, so the path is refused rather than bent; move the obstacle "
    "or demonstrate a path around it"
)


def assess(
    arm: ArmModel,
    joints: JointTrajectory,
    position_errors: Array,
    orientation_errors: Array,
    position_tolerance: float,
    orientation_tolerance: float,
    limit_margin: float = DEFAULT_LIMIT_MARGIN,
    clearances: Clearances | None = None,
) -> FeasibilityReport:
    """The feasibility report of ``joints`` given the IK errors of its samples (and, with
    obstacles, the clearances of its samples)."""
    lo, hi = arm.limits.lower, arm.limits.upper
    unreachable = np.flatnonzero(
        (position_errors > position_tolerance) | (orientation_errors > orientation_tolerance)
    )
    at_limit_joints = (joints.q <= lo + limit_margin) | (joints.q >= hi - limit_margin)
    speeds = joint_speeds(joints.times, joints.q)
    too_fast = np.flatnonzero(np.any(speeds > arm.limits.velocity, axis=1))
    return FeasibilityReport(
        position_errors=position_errors,
        orientation_errors=orientation_errors,
        unreachable=tuple(int(i) for i in unreachable),
        at_limit=tuple(int(i) for i in np.flatnonzero(at_limit_joints.any(axis=1))),
        at_limit_joints=at_limit_joints,
        speeds=speeds,
        velocity_limits=arm.limits.velocity.copy(),
        too_fast=tuple(int(i) for i in too_fast),
        clearances=clearances,
        collisions=()
        if clearances is None
        else tuple(int(i) for i in np.flatnonzero(clearances.distance < COLLISION_MARGIN)),
        redundancy=arm.n_joints - 6,
    )


class InfeasibleTrajectory(DriverError):
    """A trajectory refused by a driver: samples out of reach or in an obstacle, joints too fast.

    The full :class:`FeasibilityReport` is in ``report``; the robot keeps doing what it did before
    the refused command.
    """

    def __init__(self, report: FeasibilityReport, start_index: int = 0) -> None:
        self.report = report
        self.start_index = start_index
        super().__init__(report.summary(start_index))
