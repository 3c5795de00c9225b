"""Trajectories a driver executes: tool poses in time, and the joint trajectory solved for them.

A :class:`ToolTrajectory` is what the engine produces (``AdaptedTrajectory``, ``Demonstration``):
times [s], tool poses ``[x, y, z, qx, qy, qz, qw]`` in the base frame, and optional gripper
values [m] (NaN: no command at that sample, keep the previous one). Times are trajectory time:
a driver plays sample ``i`` at ``times[i] - times[0]`` seconds after it starts.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from shared.conventions import check_pose

from .errors import InvalidTrajectory

Array = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Sphere:
    """An obstacle for the whole arm (:mod:`.collision`): ``center`` (3,) [m] in the robot base
    frame, ``radius`` [m] ≥ 0."""

    name: str
    center: Array
    radius: float

    def __post_init__(self) -> None:
        center = np.asarray(self.center, dtype=np.float64).reshape(-1)
        if center.shape != (3,) or not np.all(np.isfinite(center)):
            raise InvalidTrajectory(f"obstacle {self.name!r}: center must be 3 finite numbers")
        if not (np.isfinite(self.radius) and self.radius >= 0.0):
            raise InvalidTrajectory(
                f"obstacle {self.name!r}: radius must be ≥ 0, got {self.radius!r}"
            )
        object.__setattr__(self, "center", center)
        object.__setattr__(self, "radius", float(self.radius))


class HasToolTrajectory(Protocol):
    """Anything with ``times``, ``poses``, ``gripper``: a Demonstration, an AdaptedTrajectory."""

    @property
    def times(self) -> Array: ...

    @property
    def poses(self) -> Array: ...

    @property
    def gripper(self) -> Array | None: ...


def _times(times: ArrayLike, n: int, what: str) -> Array:
    arr = np.array(times, dtype=np.float64).reshape(-1)
    if arr.shape != (n,):
        raise InvalidTrajectory(f"{what}: {arr.size} times for {n} samples")
    if not np.all(np.isfinite(arr)):
        raise InvalidTrajectory(f"{what}: times contain NaN or infinity")
    back = np.flatnonzero(np.diff(arr) < 0.0)
    if back.size:
        raise InvalidTrajectory(f"{what}: sample {int(back[0]) + 1} goes back in time")
    return arr


def _gripper(gripper: ArrayLike | None, n: int, what: str) -> Array | None:
    if gripper is None:
        return None
    arr = np.array(gripper, dtype=np.float64).reshape(-1)
    if arr.shape != (n,):
        raise InvalidTrajectory(f"{what}: {arr.size} gripper values for {n} samples")
    if np.any(np.isinf(arr)):
        raise InvalidTrajectory(f"{what}: a gripper value is infinite (use NaN for 'no command')")
    return arr


@dataclass(frozen=True, eq=False)
class ToolTrajectory:
    """Tool poses in time: ``times`` (n,) [s], ``poses`` (n, 7), ``gripper`` (n,) [m] or None,
    and the ``obstacles`` the whole arm must keep clear of (:mod:`.collision`)."""

    times: Array
    poses: Array
    gripper: Array | None = None
    obstacles: tuple[Sphere, ...] = ()

    def __post_init__(self) -> None:
        poses = check_pose(self.poses, "tool trajectory", InvalidTrajectory)
        if poses.ndim != 2 or poses.shape[0] < 1:
            raise InvalidTrajectory("tool trajectory: poses must be (n, 7) with n ≥ 1")
        n = poses.shape[0]
        object.__setattr__(self, "poses", poses)
        object.__setattr__(self, "times", _times(self.times, n, "tool trajectory"))
        object.__setattr__(self, "gripper", _gripper(self.gripper, n, "tool trajectory"))
        object.__setattr__(self, "obstacles", tuple(self.obstacles))

    @property
    def n(self) -> int:
        """Number of samples."""
        return int(self.poses.shape[0])

    @property
    def duration(self) -> float:
        """Time from the first to the last sample [s]."""
        return float(self.times[-1] - self.times[0])

    @staticmethod
    def of(source: HasToolTrajectory) -> ToolTrajectory:
        """The tool trajectory of a Demonstration, an AdaptedTrajectory message, or the like;
        the bounding spheres of its ``obstacles`` (``id``, ``pose``, ``radius``), if it has any."""
        obstacles = tuple(
            o
            if isinstance(o, Sphere)
            else Sphere(str(o.id), np.asarray(o.pose, dtype=np.float64)[:3], float(o.radius))
            for o in getattr(source, "obstacles", ())
        )
        return ToolTrajectory(source.times, source.poses, source.gripper, obstacles)


@dataclass(frozen=True, eq=False)
class JointTrajectory:
    """Joint positions in time: ``times`` (n,) [s], ``q`` (n, j) [rad], ``gripper`` as above."""

    times: Array
    q: Array
    gripper: Array | None = None

    def __post_init__(self) -> None:
        q = np.array(self.q, dtype=np.float64)
        if q.ndim != 2 or q.shape[0] < 1:
            raise InvalidTrajectory(f"joint trajectory: q must be (n, joints), got {q.shape}")
        n = q.shape[0]
        object.__setattr__(self, "q", q)
        object.__setattr__(self, "times", _times(self.times, n, "joint trajectory"))
        object.__setattr__(self, "gripper", _gripper(self.gripper, n, "joint trajectory"))

    @property
    def n(self) -> int:
        """Number of samples."""
        return int(self.q.shape[0])

    def index_at(self, t: float) -> int:
        """The last sample due at trajectory time ``t`` [s] (0 before the start)."""
        return max(int(np.searchsorted(self.times, t, side="right")) - 1, 0)

    def nearest_index(self, t: float) -> int:
        """The sample whose time is closest to ``t`` [s] (the earlier one on a tie)."""
        i = self.index_at(t)
        if i + 1 < self.n and self.times[i + 1] - t < t - self.times[i]:
            return i + 1
        return i

    def q_at(self, t: float) -> Array:
        """Joint positions at trajectory time ``t`` [s], linear between samples, held outside."""
        i = self.index_at(t)
        if i + 1 >= self.n or t <= self.times[i]:
            held: Array = self.q[i].copy()
            return held
        t0, t1 = self.times[i], self.times[i + 1]
        # t0 < t < t1 here, so the division is safe even with repeated sample times.
        w = (t - t0) / (t1 - t0)
        result: Array = (1.0 - w) * self.q[i] + w * self.q[i + 1]
        return result

    def gripper_held(self, t: float) -> float | None:
        """The last gripper command (non-NaN value) at or before trajectory time ``t``."""
        if self.gripper is None:
            return None
        past = self.gripper[: self.index_at(t) + 1]
        given = past[~np.isnan(past)]
        return float(given[-1]) if given.size else None

    def gripper_at(self, t: float) -> float | None:
        """Gripper opening [m] at ``t``, linear between commanded samples (as the joints)."""
        if self.gripper is None:
            return None
        given = ~np.isnan(self.gripper)
        if not np.any(given):
            return None
        if t < self.times[given][0]:
            # Before its first command the gripper keeps what it had.
            return None
        return float(np.interp(t, self.times[given], self.gripper[given]))
