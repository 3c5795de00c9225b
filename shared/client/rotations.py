"""Roll, pitch and yaw ⇄ quaternions (xyzw), without SciPy (the client imports in a blink).

Roll, pitch and yaw [rad] are rotations about the fixed x, y and z axes, applied in that order
(R = Rz(yaw) · Ry(pitch) · Rx(roll)): SciPy's ``Rotation.from_euler("xyz", ...)``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


def quat_from_rpy(roll: float, pitch: float, yaw: float) -> Array:
    """The unit quaternion ``[qx, qy, qz, qw]`` of fixed-axis roll, pitch, yaw [rad]."""
    cr, sr = math.cos(roll / 2.0), math.sin(roll / 2.0)
    cp, sp = math.cos(pitch / 2.0), math.sin(pitch / 2.0)
    cy, sy = math.cos(yaw / 2.0), math.sin(yaw / 2.0)
    return np.array(
        [
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy,
        ]
    )


def rpy_from_quat(quat: Array) -> tuple[float, float, float]:
    """Fixed-axis roll, pitch, yaw [rad] of a quaternion ``[qx, qy, qz, qw]`` (pitch in
    [-π/2, π/2])."""
    x, y, z, w = (float(v) for v in quat / np.linalg.norm(quat))
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw
