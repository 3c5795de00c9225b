"""Conversions between OpenCV's (R, t) / rotation vectors and the project's 7-number poses.

Poses are ``[x, y, z, qx, qy, qz, qw]`` (metres, xyzw), see :mod:`shared.engine.pose`. Names say
which frame a transform maps between: ``pose_base_camera`` is the camera frame expressed in the
robot base frame. The camera frame is OpenCV's: x right, y down, z along the optical axis.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

Array = NDArray[np.float64]


def pose_from_rt(rotation: Array, translation: Array) -> Array:
    """The pose of a frame given its 3×3 rotation matrix and its origin [m]."""
    quat = Rotation.from_matrix(np.asarray(rotation, dtype=np.float64)).as_quat()
    return np.concatenate((np.asarray(translation, dtype=np.float64).reshape(3), quat))


def pose_from_rvec(rvec: Array, tvec: Array) -> Array:
    """The pose of OpenCV's ``(rvec, tvec)`` (rotation vector [rad], translation [m])."""
    quat = Rotation.from_rotvec(np.asarray(rvec, dtype=np.float64).reshape(3)).as_quat()
    return np.concatenate((np.asarray(tvec, dtype=np.float64).reshape(3), quat))


def rotation_of(pose: Array) -> Array:
    """The 3×3 rotation matrix of a pose."""
    matrix: Array = Rotation.from_quat(np.asarray(pose[3:7], dtype=np.float64)).as_matrix()
    return matrix


def rvec_tvec(pose: Array) -> tuple[Array, Array]:
    """OpenCV's ``(rvec, tvec)`` of a pose, as (3, 1) arrays."""
    rvec = Rotation.from_quat(np.asarray(pose[3:7], dtype=np.float64)).as_rotvec()
    return rvec.reshape(3, 1), np.asarray(pose[:3], dtype=np.float64).reshape(3, 1)


def look_at(
    eye: Sequence[float] | Array,
    target: Sequence[float] | Array,
    up: Sequence[float] = (0, 0, 1),
) -> Array:
    """The pose of an OpenCV camera at ``eye`` [m] looking at ``target`` [m], image top to ``up``.

    Raises ValueError when the viewing direction is parallel to ``up`` (pick another ``up``).
    """
    eye_a = np.asarray(eye, dtype=np.float64)
    z = np.asarray(target, dtype=np.float64) - eye_a
    z /= np.linalg.norm(z)
    x = np.cross(z, np.asarray(up, dtype=np.float64))
    if np.linalg.norm(x) < 1e-9:
        raise ValueError("look_at: viewing direction is parallel to up")
    x /= np.linalg.norm(x)
    y = np.cross(z, x)  # image down, so that up appears at the top
    return pose_from_rt(np.column_stack((x, y, z)), eye_a)
