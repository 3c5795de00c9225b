"""Helpers of the robot tests: an FK written without Pinocchio, reachable targets, drivers.

The independent FK reads the URDF with ``xml.etree`` and composes the joint transforms with
scipy, so a wrong axis, sign or offset in either the URDF or the Pinocchio path shows up.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from shared.engine.pose import quat_angle
from shared.robot import ArmModel, DriverConfig, ManualClock, RobotDriver, ToolTrajectory
from shared.robot.backends import make_driver

Array = NDArray[np.float64]

#: IK accuracy the brief asks for: 0.1 mm and 0.1°.
POS_TOL = 1e-4
ANG_TOL = math.radians(0.1)


def _vector(text: str | None, default: str) -> Array:
    return np.array([float(v) for v in (text or default).split()], dtype=np.float64)


def etree_fk(urdf: Path, tip_link: str, q: Array) -> Array:
    """Pose [x, y, z, qx, qy, qz, qw] of ``tip_link`` by composing the URDF joints by hand."""
    root = ET.parse(urdf).getroot()
    by_child = {j.find("child").get("link"): j for j in root.iter("joint")}  # type: ignore[union-attr]
    chain = []
    link = tip_link
    while link in by_child:
        chain.append(by_child[link])
        link = by_child[link].find("parent").get("link")  # type: ignore[union-attr,assignment]
    chain.reverse()
    T = np.eye(4)
    k = 0
    for joint in chain:
        origin = joint.find("origin")
        xyz = _vector(None if origin is None else origin.get("xyz"), "0 0 0")
        rpy = _vector(None if origin is None else origin.get("rpy"), "0 0 0")
        step = np.eye(4)
        # URDF rpy: fixed-axis roll about x, then pitch about y, then yaw about z.
        step[:3, :3] = Rotation.from_euler("xyz", rpy).as_matrix()
        step[:3, 3] = xyz
        T = T @ step
        if joint.get("type") != "fixed":
            axis_el = joint.find("axis")
            axis = _vector(None if axis_el is None else axis_el.get("xyz"), "1 0 0")
            turn = np.eye(4)
            turn[:3, :3] = Rotation.from_rotvec(axis * q[k]).as_matrix()
            T = T @ turn
            k += 1
    quat = Rotation.from_matrix(T[:3, :3]).as_quat()  # xyzw
    return np.concatenate((T[:3, 3], quat))


def pose_errors(a: Array, b: Array) -> tuple[Array, Array]:
    """Position [m] and rotation-angle [rad] differences between poses (…, 7)."""
    pos: Array = np.linalg.norm(a[..., :3] - b[..., :3], axis=-1)
    return pos, quat_angle(a[..., 3:], b[..., 3:])


def random_joints(arm: ArmModel, n: int, seed: int) -> Array:
    """n joint vectors drawn uniformly within the limits."""
    rng = np.random.default_rng(seed)
    result: Array = rng.uniform(arm.limits.lower, arm.limits.upper, (n, arm.n_joints))
    return result


def smooth_joints(n: int, duration: float, speed: float = 1.0) -> tuple[Array, Array]:
    """Times (n,) [s] and a smooth joint path (n, 7) [rad] well inside the bundled arm's limits.

    ``speed`` scales the swing frequency (1: at most ~0.5 rad/s per joint).
    """
    t = np.linspace(0.0, duration, n)
    centre = np.array([0.2, 0.6, -0.3, -1.2, 0.4, 0.9, 0.1])
    amplitude = np.array([0.4, 0.3, 0.3, 0.3, 0.3, 0.3, 0.4])
    phase = 2.0 * math.pi * speed * t[:, None] / 4.0 * np.array([1.0, 0.7, 1.3, 0.9, 0.5, 1.1, 1.7])
    return t, centre + amplitude * np.sin(phase)


def tool_trajectory(
    arm: ArmModel, t: Array, q: Array, gripper: Array | None = None
) -> ToolTrajectory:
    """The tool trajectory the arm traces along joint path ``q`` at times ``t``."""
    return ToolTrajectory(t, arm.fk_many(q), gripper)


def connected_driver(
    backend: str, arm: ArmModel, q_initial: Array, watchdog: float | None = None
) -> tuple[RobotDriver, ManualClock]:
    """A connected driver of ``backend`` on a manual clock (watchdog off unless given)."""
    clock = ManualClock()
    config = DriverConfig(arm=arm, clock=clock, q_initial=q_initial, watchdog_timeout=watchdog)
    driver = make_driver(backend, config)
    driver.connect()
    return driver, clock
