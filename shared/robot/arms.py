"""The arm models a robot can run with, by name: ``--arm NAME`` or ``--arm PATH.urdf``.

| name | joints | model |
|---|---|---|
| ``lwr7`` | 7 | the LWR IV-like arm written for this project (the default) |
| ``fr3`` | 7 | Franka Research 3 with the Franka Hand: franka_description's kinematics and limits |
| ``panda`` | 7 | Franka Emika Panda: the FR3's kinematics with the Panda's limits |
| ``ur5e`` | 6 | Universal Robots UR5e (UR's DH parameters) with a parallel gripper |

Every bundled model names its tool centre point ``tcp``; for the Franka arms that is libfranka's
default end effector of the Franka Hand (0.1034 m beyond the flange, turned −45° about z), the
tool pose franky reports, so that our IK and the arm agree on where the tool is. The collision
bodies are simple shapes written for this project (cylinders, spheres, boxes around the
housings), not the makers' meshes: distance queries stay ~15 µs per sample.

Each arm also carries a *ready seed*: joints near which the tool points down in front of the
base, where a simulated arm rests at start (:func:`services.robot.guide.ready_joints`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from .arm import DEFAULT_TOOL_FRAME, ArmModel, load_arm
from .errors import RobotModelError

Array = NDArray[np.float64]

_MODELS = Path(__file__).resolve().parent / "models"


@dataclass(frozen=True)
class ArmSpec:
    """A bundled arm model.

    Attributes:
        name: what ``--arm`` accepts.
        urdf: the model file.
        ready_seed: (j,) joints [rad] the IK of the resting pose starts from.
        summary: one line for ``--help`` and the logs.
    """

    name: str
    urdf: Path
    ready_seed: tuple[float, ...]
    summary: str


ARMS: dict[str, ArmSpec] = {
    spec.name: spec
    for spec in (
        ArmSpec(
            "lwr7",
            _MODELS / "lwr7.urdf",
            (0.0, 0.5, 0.0, -1.6, 0.0, 1.04, 0.0),
            "7-DoF LWR IV-like arm written for this project",
        ),
        ArmSpec(
            "fr3",
            _MODELS / "fr3.urdf",
            (0.0, 0.0, 0.0, -2.2, 0.0, 2.2, 0.785),
            "Franka Research 3 with the Franka Hand (7 joints)",
        ),
        ArmSpec(
            "panda",
            _MODELS / "panda.urdf",
            (0.0, 0.0, 0.0, -2.2, 0.0, 2.2, 0.785),
            "Franka Emika Panda with the Franka Hand (7 joints)",
        ),
        ArmSpec(
            "ur5e",
            _MODELS / "ur5e.urdf",
            (0.0, -1.9, -1.6, -1.2, 1.57, 0.0),
            "Universal Robots UR5e with a parallel gripper (6 joints: no redundancy)",
        ),
    )
}

#: The arm of ``--arm`` when none is given.
DEFAULT_ARM = "lwr7"


def arm_choice(value: str) -> str:
    """``value`` if it names a bundled arm or an existing ``.urdf`` file, else a
    :class:`RobotModelError` saying what would be valid (for argparse ``type=``)."""
    if value in ARMS:
        return value
    path = Path(value)
    if path.suffix == ".urdf" and path.is_file():
        return value
    known = ", ".join(sorted(ARMS))
    what = "no such file" if path.suffix == ".urdf" else "not a bundled arm"
    raise RobotModelError(f"--arm {value!r}: {what} (give one of {known}, or PATH.urdf)")


def resolve_arm(value: str = DEFAULT_ARM, tool_frame: str = DEFAULT_TOOL_FRAME) -> ArmModel:
    """The arm named ``value`` (a bundled name or a URDF path) with its tool frame."""
    spec = ARMS.get(value)
    return load_arm(spec.urdf if spec is not None else arm_choice(value), tool_frame)


def ready_seed(arm: ArmModel) -> Array:
    """The bundled ready seed of ``arm`` (matched by its URDF file), else ``arm.home()``."""
    source = Path(arm.source).resolve()
    for spec in ARMS.values():
        if spec.urdf.resolve() == source and len(spec.ready_seed) == arm.n_joints:
            return np.array(spec.ready_seed, dtype=np.float64)
    return arm.home()
