"""The engine's data model: demonstrations, references, scenes and adapted results.

Units and frames: positions in metres, poses ``[x, y, z, qx, qy, qz, qw]`` in the robot base frame,
times in seconds (:mod:`shared.conventions`; :mod:`shared.engine.pose` for the maths). The model
validates on construction, so an object of these classes is always safe to adapt; file formats
and messages build them and report where a bad value came from.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from shared.conventions import QUAT_EXACT_TOLERANCE as QUAT_EXACT_TOLERANCE
from shared.conventions import QUAT_NORM_TOLERANCE as QUAT_NORM_TOLERANCE
from shared.conventions import check_pose as check_pose  # re-exported: its home is conventions

from .errors import InvalidDemonstration, InvalidScene

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Reference:
    """An object or marker: a reference particle of the simulation.

    ``radius`` is the bounding-sphere radius [m]; it sets d_max (III-C) and the obstacle distance.
    """

    id: str
    pose: Array
    radius: float

    def __post_init__(self) -> None:
        if not isinstance(self.id, str) or not self.id:
            raise InvalidScene(f"reference id must be a non-empty string, got {self.id!r}")
        object.__setattr__(
            self, "pose", check_pose(self.pose, f"reference {self.id!r}", InvalidScene)
        )
        radius = float(self.radius)
        if not np.isfinite(radius) or radius < 0.0:
            raise InvalidScene(f"reference {self.id!r}: radius must be ≥ 0 m, got {self.radius!r}")
        object.__setattr__(self, "radius", radius)


@dataclass(frozen=True)
class Demonstration:
    """One demonstrated trajectory with the references seen while it was recorded.

    Attributes:
        name: a human-readable name (the store's key).
        times: (n,) sample times [s], non-decreasing.
        poses: (n, 7) tool-centre-point poses.
        references: the references of the demonstration, ids unique.
        gripper: (n,) gripper value per sample (NaN where a sample has none), or None.
        extras: per-sample extra fields, carried through adaptation unchanged.
    """

    name: str
    times: Array
    poses: Array
    references: tuple[Reference, ...]
    gripper: Array | None = None
    extras: tuple[Mapping[str, Any], ...] = ()

    def __post_init__(self) -> None:
        times = np.array(self.times, dtype=np.float64).reshape(-1)
        poses = check_pose(
            self.poses, f"demonstration {self.name!r}: samples", InvalidDemonstration
        )
        if poses.ndim != 2:
            raise InvalidDemonstration(f"demonstration {self.name!r}: poses must be (n, 7)")
        n = poses.shape[0]
        if n < 2:
            raise InvalidDemonstration(
                f"demonstration {self.name!r}: needs at least 2 samples, has {n}"
            )
        if times.shape != (n,):
            raise InvalidDemonstration(
                f"demonstration {self.name!r}: {times.size} times for {n} samples"
            )
        if not np.all(np.isfinite(times)):
            raise InvalidDemonstration(
                f"demonstration {self.name!r}: times contain NaN or infinity"
            )
        if np.any(np.diff(times) < 0.0):
            first = int(np.flatnonzero(np.diff(times) < 0.0)[0]) + 1
            raise InvalidDemonstration(
                f"demonstration {self.name!r}: sample {first} goes back in time "
                "(t must not decrease)"
            )
        ids = [r.id for r in self.references]
        if len(set(ids)) != len(ids):
            raise InvalidDemonstration(f"demonstration {self.name!r}: reference ids repeat: {ids}")
        gripper = None
        if self.gripper is not None:
            gripper = np.array(self.gripper, dtype=np.float64).reshape(-1)
            if gripper.shape != (n,):
                raise InvalidDemonstration(
                    f"demonstration {self.name!r}: {gripper.size} gripper values for {n} samples"
                )
            if np.any(np.isinf(gripper)):
                raise InvalidDemonstration(
                    f"demonstration {self.name!r}: gripper value is infinite"
                )
        extras = tuple(self.extras) if self.extras else tuple({} for _ in range(n))
        if len(extras) != n:
            raise InvalidDemonstration(
                f"demonstration {self.name!r}: {len(extras)} extra-field records for {n} samples"
            )
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "poses", poses)
        object.__setattr__(self, "references", tuple(self.references))
        object.__setattr__(self, "gripper", gripper)
        object.__setattr__(self, "extras", extras)

    @property
    def n(self) -> int:
        """Number of samples."""
        return int(self.poses.shape[0])

    def reference(self, ref_id: str) -> Reference:
        """The reference called ``ref_id``."""
        for ref in self.references:
            if ref.id == ref_id:
                return ref
        raise KeyError(ref_id)

    def subset(self, keep: NDArray[np.intp]) -> Demonstration:
        """The demonstration restricted to the samples at indices ``keep`` (in order)."""
        return Demonstration(
            name=self.name,
            times=self.times[keep],
            poses=self.poses[keep],
            references=self.references,
            gripper=None if self.gripper is None else self.gripper[keep],
            extras=tuple(self.extras[int(i)] for i in keep),
        )

    def with_poses(
        self, poses: Array, references: Sequence[Reference], name: str | None = None
    ) -> Demonstration:
        """A copy with new sample poses and references; times, gripper and extras unchanged."""
        return Demonstration(
            name=self.name if name is None else name,
            times=self.times,
            poses=poses,
            references=tuple(references),
            gripper=self.gripper,
            extras=self.extras,
        )


@dataclass(frozen=True)
class Scene:
    """A new situation: where the references are now, where the robot starts, extra obstacles.

    Attributes:
        references: current poses of (some of) the demonstration's references, by id. A reference
            of the demonstration that is missing here keeps its demonstrated pose.
        robot_start: the robot's current tool pose, or None to keep the demonstrated start.
        obstacles: objects that are not part of the demonstration; they only repel (III-B, ϕ_c).
    """

    references: Mapping[str, Reference] = field(default_factory=dict)
    robot_start: Array | None = None
    obstacles: tuple[Reference, ...] = ()

    def __post_init__(self) -> None:
        refs = dict(self.references)
        for key, ref in refs.items():
            if key != ref.id:
                raise InvalidScene(f"scene reference keyed {key!r} has id {ref.id!r}")
        object.__setattr__(self, "references", refs)
        if self.robot_start is not None:
            start = check_pose(self.robot_start, "scene robot_start", InvalidScene)
            if start.shape != (7,):
                raise InvalidScene("scene robot_start: must be one pose of 7 numbers")
            object.__setattr__(self, "robot_start", start)
        object.__setattr__(self, "obstacles", tuple(self.obstacles))

    @staticmethod
    def of(
        references: Sequence[Reference],
        robot_start: Any = None,
        obstacles: Sequence[Reference] = (),
    ) -> Scene:
        """Build a scene from a list of references."""
        ids = [r.id for r in references]
        if len(set(ids)) != len(ids):
            raise InvalidScene(f"scene reference ids repeat: {ids}")
        return Scene({r.id: r for r in references}, robot_start, tuple(obstacles))

    @staticmethod
    def of_demonstration(demo: Demonstration) -> Scene:
        """The demonstrated situation itself (adapting to it is playback)."""
        return Scene.of(demo.references, demo.poses[0])


@dataclass(frozen=True)
class AdaptationStats:
    """How an adaptation went.

    Attributes:
        iterations: RK4 steps taken since the last scene change.
        converged: whether the stop criterion was met (else the step budget ran out).
        energy: kinetic energy E of the system at the end (III-D) [J, with unit masses].
        residual: largest net force or torque on any particle at the end [N or N·m].
        seconds: wall-clock time of the adaptation [s].
        min_clearance: smallest distance from a sample to the bounding sphere of a reference that
            acts on it as an obstacle [m] (negative: inside); None when no obstacle is near.
        distance: the estimated distance to equilibrium ‖F‖/λ_min at the end [m or rad]: with
            ``energy`` the quantity the stop criterion compares (with ``EngineParams.tol``); 0
            for a solve, and not written to result files.
    """

    iterations: int
    converged: bool
    energy: float
    residual: float
    seconds: float
    min_clearance: float | None
    distance: float = 0.0


@dataclass(frozen=True)
class AdaptationResult:
    """The adapted trajectory, as a demonstration in the new scene (it can be adapted again)."""

    demonstration: Demonstration
    stats: AdaptationStats
