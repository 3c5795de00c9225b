"""The cell from Python: a small, synchronous, typed client of the running system.

One import gives everything::

    from shared.client import connect

    with connect() as cell:                                   # the hub of make up
        moved = cell.scene.move("cup", [0.59, -0.03, 0.045], rpy_deg=[0, 0, 120])
        traj = cell.engine.wait_converged(timeout_s=10.0, scene_seq=moved.scene.seq)
        print(traj.positions[-1], traj.gripper)              # (n, 3) [m], (n,) [m]
        cell.robot.execute(traj)                              # holds the dead man's switch

Units are SI (metres, seconds, radians unless a name says ``_deg``), poses ``[x, y, z, qx, qy,
qz, qw]`` in the world (= robot base) frame, times Unix seconds. Every call that waits has a
timeout; every error is a :class:`ClientError` whose text is the one line ``pbd`` prints.
docs/client.md is the guide (threading, what happens when the hub goes away).
"""

from __future__ import annotations

from shared.contract.demostore_api import DemoDeleted, DemoInfo, DemoRef
from shared.contract.messages import (
    DemonstrationMsg,
    EngineStatus,
    Observation,
    ReferenceEntry,
    ReferencePoses,
    RobotState,
    SceneUpdate,
)
from shared.contract.robot_api import RobotStatus

from .cell import DEFAULT_ENDPOINT, DEFAULT_SECURE_ENDPOINT, Cell, connect
from .demos import Demos, Stored
from .engine import Engine
from .errors import (
    ClientError,
    HubUnreachable,
    NotConverged,
    Refused,
    RobotFailed,
    Timeout,
    Unavailable,
    UnknownName,
)
from .perception import Perception
from .robot import Execution, Robot
from .rotations import quat_from_rpy, rpy_from_quat
from .scene import Moved, SceneControl
from .subscription import Subscription
from .trajectory import Trajectory

__all__ = [
    "DEFAULT_ENDPOINT",
    "DEFAULT_SECURE_ENDPOINT",
    "Cell",
    "ClientError",
    "DemoDeleted",
    "DemoInfo",
    "DemoRef",
    "DemonstrationMsg",
    "Demos",
    "Engine",
    "EngineStatus",
    "Execution",
    "HubUnreachable",
    "Moved",
    "NotConverged",
    "Observation",
    "Perception",
    "ReferenceEntry",
    "ReferencePoses",
    "Refused",
    "Robot",
    "RobotFailed",
    "RobotState",
    "RobotStatus",
    "SceneControl",
    "SceneUpdate",
    "Stored",
    "Subscription",
    "Timeout",
    "Trajectory",
    "Unavailable",
    "UnknownName",
    "connect",
    "quat_from_rpy",
    "rpy_from_quat",
]
