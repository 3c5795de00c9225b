"""The engine's adapted trajectory as NumPy arrays, with the figures of how it was reached.

Frames and units: every pose is the tool centre point in the world (= robot base) frame,
``[x, y, z, qx, qy, qz, qw]`` (metres; quaternion xyzw); times are seconds from the
demonstration's start; Unix times are ``time.time()`` seconds (docs/messages.md, "Conventions").
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from shared.contract.lineage import trajectory_digest
from shared.contract.messages import (
    AdaptedTrajectory,
    DemonstrationMsg,
    ReferenceEntry,
    ReferenceState,
)

Array = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Trajectory:
    """One adapted trajectory of the engine (read-only arrays).

    Attributes:
        message: the wire message it came in (``pbd.adapted_trajectory/1``).
        arrived: Unix time it was received [s]; None when it was asked for (the engine's
            current one), where a latency would mean nothing.
        extras: the demonstration's per-sample records (empty when it has none, or when not
            fetched: :meth:`Engine.trajectory` fetches them).
    """

    message: AdaptedTrajectory
    arrived: float | None = None
    extras: tuple[Mapping[str, Any], ...] = field(default=())

    @property
    def times(self) -> Array:
        """(n,) sample times [s] from the demonstration's start."""
        return self.message.times

    @property
    def poses(self) -> Array:
        """(n, 7) tool poses ``[x, y, z, qx, qy, qz, qw]`` [m], world frame."""
        return self.message.poses

    @property
    def positions(self) -> Array:
        """(n, 3) tool positions [m], world frame."""
        return self.message.poses[:, :3]

    @property
    def quaternions(self) -> Array:
        """(n, 4) tool orientations, quaternions xyzw, world frame."""
        return self.message.poses[:, 3:]

    @property
    def gripper(self) -> Array | None:
        """(n,) gripper opening [m] (NaN where a sample has none), None without a gripper."""
        return self.message.gripper

    @property
    def demo_name(self) -> str:
        """The demonstration it adapts."""
        return self.message.demo_name

    @property
    def converged(self) -> bool:
        """Whether the engine calls it converged (its residual under the tolerances)."""
        return self.message.converged

    @property
    def scene_seq(self) -> int:
        """The ``seq`` of the scene it answers."""
        return self.message.scene_seq

    @property
    def iteration(self) -> int:
        """RK4 steps since the scene changed (0 for the direct solver's answer)."""
        return self.message.iteration

    @property
    def energy(self) -> float:
        """Kinetic energy of the particle system [J, unit masses]."""
        return self.message.energy

    @property
    def residual(self) -> float:
        """Largest net force [N] or torque [N·m] on a particle."""
        return self.message.residual

    @property
    def seq(self) -> int | None:
        """Its number in the engine's session (lineage), None from older engines."""
        return self.message.seq

    @property
    def obstacles(self) -> tuple[ReferenceEntry, ...]:
        """The scene's obstacles it was adapted around (world frame, radius [m])."""
        return self.message.obstacles

    @property
    def references(self) -> tuple[ReferenceState, ...]:
        """The references it rests on, with their states (current, lost, stale, …)."""
        return self.message.references

    @property
    def latency_s(self) -> float | None:
        """Arrival − the scene's observation time [s], None when it was asked for."""
        return None if self.arrived is None else self.arrived - self.message.source_time

    def as_demonstration(self, references: tuple[ReferenceEntry, ...] = ()) -> DemonstrationMsg:
        """This trajectory as a demonstration (version 0: not stored), with ``references``
        (e.g. the scene's objects it was adapted to) and its extras: ``pbd trajectory export``
        writes it as ``pbd.demonstration/1``, and ``cell.demos.put`` would store it."""
        return DemonstrationMsg(
            name=self.demo_name,
            times=self.times,
            poses=self.poses,
            references=references,
            gripper=self.gripper,
            extras=self.extras,
        )

    def to_csv(self) -> str:
        """CSV ``t,x,y,z,qx,qy,qz,qw[,gripper]`` (the columns ``pbd guide`` and ``pbd adapt``
        read), floats written so that they read back exactly."""
        gripper = self.gripper
        header = "t,x,y,z,qx,qy,qz,qw" + (",gripper" if gripper is not None else "")
        rows = [header]
        for i, t in enumerate(self.times):
            values = [float(t), *(float(v) for v in self.poses[i])]
            if gripper is not None:
                values.append(float(gripper[i]))
            rows.append(",".join("" if v != v else repr(v) for v in values))  # NaN: empty cell
        return "\n".join(rows) + "\n"

    @cached_property
    def digest(self) -> str:
        """SHA-256 of its times, poses and gripper: what ``robot.execute`` approves."""
        return trajectory_digest(self.message)
