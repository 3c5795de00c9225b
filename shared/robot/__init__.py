"""The robot library: a 7-DoF arm model, kinematics with Pinocchio, and driver backends.

Conventions as in the rest of the project: SI units (m, s, rad), tool poses
``[x, y, z, qx, qy, qz, qw]`` of the tool frame in the robot base frame (quaternion xyzw).

- :mod:`.arm`: load a URDF (the bundled LWR-like arm by default), forward kinematics;
- :mod:`.ik`, :mod:`.trajectory_ik`: inverse kinematics of a pose and of a trajectory;
- :mod:`.feasibility`: reach, joint limits and joint speeds of a solved trajectory;
- :mod:`.driver`, :mod:`.backends`: the ``RobotDriver`` interface and its ``sim``/``mock``
  backends (:mod:`.sim`, :mod:`.mock`, sharing :mod:`.playback`).
"""

from .arm import DEFAULT_TOOL_FRAME, ArmModel, JointLimits, arm_from_xml, bundled_urdf, load_arm
from .backends import BACKENDS, make_driver, register_backend
from .clock import Clock, ManualClock, monotonic_clock
from .driver import DriverConfig, DriverState, Motion, RobotDriver
from .errors import (
    DriverError,
    InvalidTrajectory,
    NotConnected,
    RobotError,
    RobotModelError,
    UnknownBackend,
    UnknownFrame,
)
from .feasibility import FeasibilityReport, InfeasibleTrajectory, joint_speeds
from .ik import IKOptions, IKResult, solve_pose
from .mock import MockDriver
from .sim import SimDriver
from .trajectory import JointTrajectory, ToolTrajectory
from .trajectory_ik import TrajectoryPlan, solve_trajectory

__all__ = [
    "BACKENDS",
    "DEFAULT_TOOL_FRAME",
    "ArmModel",
    "Clock",
    "DriverConfig",
    "DriverError",
    "DriverState",
    "FeasibilityReport",
    "IKOptions",
    "IKResult",
    "InfeasibleTrajectory",
    "InvalidTrajectory",
    "JointLimits",
    "JointTrajectory",
    "ManualClock",
    "MockDriver",
    "Motion",
    "NotConnected",
    "RobotDriver",
    "RobotError",
    "RobotModelError",
    "SimDriver",
    "ToolTrajectory",
    "TrajectoryPlan",
    "UnknownBackend",
    "UnknownFrame",
    "arm_from_xml",
    "bundled_urdf",
    "joint_speeds",
    "load_arm",
    "make_driver",
    "monotonic_clock",
    "register_backend",
    "solve_pose",
    "solve_trajectory",
]
