"""What the robot driver records: the arm model once, its joint motion, the executed tool path.

The model is rerun's own URDF import (``log_file_from_path``, static). Joints are animated as
rerun 0.41 intends: :class:`rerun.urdf.UrdfTree` turns each joint value into a ``Transform3D``
between the joint's named parent and child frames, and all of them go to one entity
(:data:`~shared.recording.paths.ROBOT_JOINTS`), so no forward kinematics is needed here.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import rerun as rr
from numpy.typing import ArrayLike, NDArray
from rerun.urdf import UrdfJoint, UrdfTree

from . import paths
from .recorder import Recorder

#: The project's bundled 7-DoF arm (found by path: importing shared.robot loads Pinocchio).
BUNDLED_URDF = Path(__file__).resolve().parents[1] / "robot" / "models" / "lwr7.urdf"

PATH_COLOR = (250, 200, 40)


class RobotLogger:
    """Logs the arm of one robot driver.

    Args:
        recorder: where to log; with a disabled recorder every method returns at once.
        urdf: the arm's URDF file.
        max_path_points: the tool path keeps this many newest points (bounded memory and cost).
        min_path_step: a new tool-path point only after the tool moved this far [m].
    """

    def __init__(
        self,
        recorder: Recorder,
        urdf: Path = BUNDLED_URDF,
        *,
        max_path_points: int = 2000,
        min_path_step: float = 1e-3,
    ) -> None:
        self.recorder = recorder
        self.urdf = urdf
        self.tree = UrdfTree.from_file_path(urdf)
        #: Movable joints in URDF order: the order of a joint-position vector.
        self.joints: tuple[UrdfJoint, ...] = tuple(
            j for j in self.tree.joints() if j.joint_type != "fixed"
        )
        self.min_path_step = min_path_step
        self._path: deque[NDArray[np.float64]] = deque(maxlen=max_path_points)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the movable joints, in the order :meth:`log_joint_state` expects values."""
        return tuple(j.name for j in self.joints)

    def log_model(self) -> None:
        """The arm's geometry and fixed transforms, static (once per recording).

        The URDF's root link is tied to the root of the entity tree (identity: the world is the
        robot base): without that edge the viewer's 3-D view has two unconnected frame trees,
        takes the arm's as its frame and cannot place the trajectories, objects and paths.
        """
        if self.recorder.enabled:
            self.recorder.log_file(self.urdf, entity_path_prefix=paths.ROBOT, static=True)
            self.recorder.log(
                paths.ROBOT_BASE,
                rr.Transform3D(
                    parent_frame=paths.WORLD_FRAME, child_frame=self.tree.root_link().name
                ),
                static=True,
            )

    def log_joint_state(
        self,
        positions: Mapping[str, float] | Sequence[float] | NDArray[np.float64],
        source_time: float,
        tcp_position: ArrayLike | None = None,
    ) -> None:
        """Pose the arm at joint ``positions`` [rad] measured at ``source_time`` [s, epoch].

        ``positions`` is a mapping joint name → value, or values in :attr:`joint_names` order.
        ``tcp_position`` (3,) [m, base frame], if given, extends the executed tool path.
        Malformed positions raise ValueError even when recording is off, so that ``RERUN=off``
        does not hide a caller's bug.
        """
        values = self._values(positions)
        rec = self.recorder
        if not rec.enabled:
            return
        rec.set_time(source_time=source_time)
        for joint, value in zip(self.joints, values, strict=True):
            # clamp=False: show what the robot reports, even past a limit (and warn nowhere).
            rec.log(paths.ROBOT_JOINTS, joint.compute_transform(float(value), clamp=False))
        if tcp_position is not None:
            self._extend_path(np.asarray(tcp_position, dtype=np.float64).reshape(3))

    def _values(
        self, positions: Mapping[str, float] | Sequence[float] | NDArray[np.float64]
    ) -> list[float]:
        if isinstance(positions, Mapping):
            missing = [n for n in self.joint_names if n not in positions]
            if missing:
                raise ValueError(f"joint positions lack {missing}; joints: {self.joint_names}")
            return [float(positions[n]) for n in self.joint_names]
        values = [float(v) for v in np.asarray(positions, dtype=np.float64).reshape(-1)]
        if len(values) != len(self.joints):
            raise ValueError(
                f"{len(values)} joint positions for {len(self.joints)} joints {self.joint_names}"
            )
        return values

    def _extend_path(self, p: NDArray[np.float64]) -> None:
        if self._path and np.linalg.norm(p - self._path[-1]) < self.min_path_step:
            return  # standing still: nothing new to draw, and no need to re-log the strip
        self._path.append(p)
        if len(self._path) >= 2:
            strip = np.array(self._path, dtype=np.float32)
            self.recorder.log(paths.ROBOT_TOOL_PATH, rr.LineStrips3D([strip], colors=[PATH_COLOR]))
