"""A serial arm loaded from a URDF with Pinocchio, and its forward kinematics.

Units: joint positions [rad] (revolute) or [m] (prismatic), velocity limits in the same units per
second, tool poses ``[x, y, z, qx, qy, qz, qw]`` of the tool frame in the robot base frame
(quaternion xyzw, as everywhere in the project, see :mod:`shared.engine.pose`).

The bundled model (:func:`bundled_urdf`) is a 7-DoF arm with KUKA LWR IV-like geometry written for
this project; any other URDF can be loaded by path with the name of its tool frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from .errors import RobotModelError, UnknownFrame

Array = NDArray[np.float64]

#: The frame that carries the tool centre point of the bundled arm (0.1 m beyond its flange).
DEFAULT_TOOL_FRAME = "tcp"

_MODELS = Path(__file__).resolve().parent / "models"


def bundled_urdf() -> Path:
    """Path of the bundled 7-DoF LWR-like arm (``models/lwr7.urdf``)."""
    return _MODELS / "lwr7.urdf"


@dataclass(frozen=True)
class JointLimits:
    """Position limits ``lower``/``upper`` [rad] and speed limits ``velocity`` [rad/s], per joint.

    A URDF without a velocity limit (0 or missing) gets ``inf``: nothing is checked for it.
    """

    lower: Array
    upper: Array
    velocity: Array


class ArmModel:
    """A kinematic chain with a named tool frame.

    Not thread-safe: the Pinocchio workspace (``data``) is shared by every call, which is what
    makes repeated solves cheap. Give each thread its own :class:`ArmModel`.

    The attributes ``_model``, ``_data`` and ``_tool_id`` are the Pinocchio objects, for the
    solvers of this package only (Pinocchio has no type stubs, so they stay out of the public API).
    """

    def __init__(self, model: Any, tool_frame: str, source: str) -> None:
        if model.nq != model.nv:
            raise RobotModelError(
                f"{source}: {model.nq} position variables for {model.nv} velocities; only "
                "revolute and prismatic joints with limits are supported (a 'continuous' joint "
                "has two position variables: give it type='revolute' and limits)"
            )
        if model.nq == 0:
            raise RobotModelError(f"{source}: the model has no movable joint")
        if not model.existFrame(tool_frame):
            raise UnknownFrame(tool_frame, (f.name for f in model.frames))
        self._model: Any = model
        self._data: Any = model.createData()
        self._tool_id: int = int(model.getFrameId(tool_frame))
        self.tool_frame = tool_frame
        self.source = source
        self.name: str = str(model.name)
        # names[0] is the 'universe' pseudo-joint.
        self.joint_names: tuple[str, ...] = tuple(str(n) for n in model.names[1:])
        velocity = np.array(model.velocityLimit, dtype=np.float64)
        velocity[~(velocity > 0.0)] = np.inf
        self.limits = JointLimits(
            lower=np.array(model.lowerPositionLimit, dtype=np.float64),
            upper=np.array(model.upperPositionLimit, dtype=np.float64),
            velocity=velocity,
        )

    def copy(self) -> ArmModel:
        """The same arm with its own Pinocchio workspace (for another thread)."""
        return ArmModel(self._model, self.tool_frame, self.source)

    @property
    def n_joints(self) -> int:
        """Number of joints (= length of a joint vector)."""
        return int(self._model.nq)

    def home(self) -> Array:
        """The middle of the joint ranges (straight up for the bundled arm) [rad]."""
        lo, hi = self.limits.lower, self.limits.upper
        # Unlimited joints (±1e308 in Pinocchio) start at zero.
        mid = np.where(np.isfinite(hi - lo) & (hi - lo < 1e6), 0.5 * (lo + hi), 0.0)
        result: Array = mid.astype(np.float64)
        return result

    def check_joints(self, q: ArrayLike, what: str = "joint vector") -> Array:
        """``q`` as a float array of shape (n_joints,), or :class:`RobotModelError`."""
        arr = np.array(q, dtype=np.float64).reshape(-1)
        if arr.shape != (self.n_joints,):
            raise RobotModelError(
                f"{what}: {self.name} has {self.n_joints} joints, got {arr.size} values"
            )
        if not np.all(np.isfinite(arr)):
            raise RobotModelError(f"{what}: contains NaN or infinite values")
        return arr

    def within_limits(self, q: ArrayLike, tolerance: float = 1e-9) -> bool:
        """Whether every joint of ``q`` lies inside its position limits (± ``tolerance``)."""
        arr = self.check_joints(q)
        lo, hi = self.limits.lower, self.limits.upper
        return bool(np.all(arr >= lo - tolerance) and np.all(arr <= hi + tolerance))

    def fk(self, q: ArrayLike) -> Array:
        """Tool pose ``[x, y, z, qx, qy, qz, qw]`` in the base frame for the joint vector ``q``."""
        arr = self.check_joints(q)
        pin.forwardKinematics(self._model, self._data, arr)
        placement = pin.updateFramePlacement(self._model, self._data, self._tool_id)
        pose: Array = np.array(pin.SE3ToXYZQUAT(placement), dtype=np.float64)
        return pose

    def fk_many(self, qs: ArrayLike) -> Array:
        """Tool poses (n, 7) for joint vectors (n, n_joints)."""
        arr = np.array(qs, dtype=np.float64).reshape(-1, self.n_joints)
        return np.array([self.fk(q) for q in arr], dtype=np.float64).reshape(-1, 7)

    def __repr__(self) -> str:
        return f"ArmModel({self.name!r}, {self.n_joints} joints, tool={self.tool_frame!r})"


def load_arm(urdf: str | Path | None = None, tool_frame: str = DEFAULT_TOOL_FRAME) -> ArmModel:
    """Load an arm from a URDF file (the bundled LWR-like arm when ``urdf`` is None).

    Raises :class:`RobotModelError` when the file is missing or not a URDF Pinocchio can read,
    and :class:`UnknownFrame` (listing the frames there are) when ``tool_frame`` is not in it.
    """
    path = bundled_urdf() if urdf is None else Path(urdf)
    if not path.is_file():
        raise RobotModelError(f"URDF file not found: {path} (give the path of a .urdf file)")
    try:
        model = pin.buildModelFromUrdf(str(path))
    except (RuntimeError, ValueError) as exc:
        raise RobotModelError(f"{path}: not a URDF that Pinocchio can read: {exc}") from exc
    return ArmModel(model, tool_frame, str(path))


def arm_from_xml(xml: str, tool_frame: str = DEFAULT_TOOL_FRAME) -> ArmModel:
    """Load an arm from URDF text (e.g. received from another process)."""
    try:
        model = pin.buildModelFromXML(xml)
    except (RuntimeError, ValueError) as exc:
        raise RobotModelError(f"URDF text that Pinocchio cannot read: {exc}") from exc
    return ArmModel(model, tool_frame, "<urdf text>")
