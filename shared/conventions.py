"""The pose conventions of the whole project, and the one check every pose goes through.

- A pose is seven numbers ``[x, y, z, qx, qy, qz, qw]``: a frame's position [m] and its
  orientation as a unit quaternion in **xyzw** order (as Pinocchio's ``SE3ToXYZQUAT``, Rerun,
  ROS and scipy; Pinocchio's ``Quaternion(w, x, y, z)`` from scalars is the exception), in the
  world = robot base frame, right-handed, unless a name says otherwise
  (``pose_base_camera``: the camera frame in the base frame).
- A quaternion within :data:`QUAT_NORM_TOLERANCE` of unit length is renormalised (files and
  senders round their digits); one within :data:`QUAT_EXACT_TOLERANCE` is kept bit for bit;
  one farther is a mistake (wrong order, Euler angles, a typo) and is refused.

The engine's model, the message contract, the file formats, perception and the robot all check
poses here, so that they agree at the border. Only NumPy, ``math`` and the project's base error
are imported: any module can use this one.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from shared.errors import PbdError

Array = NDArray[np.float64]

#: The layout of a pose, as error messages spell it.
POSE_LAYOUT = "[x, y, z, qx, qy, qz, qw]"

#: How far from unit length a quaternion may be before it is refused rather than normalised [-].
QUAT_NORM_TOLERANCE = 1e-3

#: Quaternions closer than this to unit length are kept bit for bit [-]: dividing by a norm of
#: 1 ± 1 ulp would move the last digit, so a file read and written again would change.
QUAT_EXACT_TOLERANCE = 1e-12


class PoseError(PbdError, ValueError):
    """A pose that breaks the conventions: not 7 numbers, not finite, or not a unit quaternion."""


def quaternion_norms(poses: Array) -> Array:
    """The quaternion length of every pose of ``poses`` (…, 7) [-], shape (…)."""
    q = poses[..., 3:]
    # What np.linalg.norm computes for real input, to the bit, without its dispatch (a third of
    # validating a single pose).
    return np.asarray(np.sqrt(np.add.reduce(q * q, axis=-1)), dtype=np.float64)


def first_off_unit(norms: Array) -> int | None:
    """The flat index of the first quaternion length off 1 by more than the tolerance, or None."""
    off = np.abs(np.atleast_1d(norms) - 1.0)
    if not off.size or off.max() <= QUAT_NORM_TOLERANCE:  # the common case, in one reduction
        return None
    bad = np.flatnonzero((off > QUAT_NORM_TOLERANCE).ravel())  # NaN lengths are not "off"
    return int(bad[0]) if bad.size else None


def normalised(poses: Array, norms: Array) -> Array:
    """``poses`` with every quaternion farther than :data:`QUAT_EXACT_TOLERANCE` from unit
    length divided by its length ``norms`` (the others untouched); a new array."""
    out = np.array(poses, dtype=np.float64)
    off = np.abs(norms - 1.0) > QUAT_EXACT_TOLERANCE
    out[..., 3:] /= np.where(off, norms, 1.0)[..., None]
    return out


def unit_pose(pose: Array) -> Array | None:
    """One valid pose (7,) as the array path of :func:`check_pose` returns it, to the bit:
    ``pose`` itself when its quaternion is within :data:`QUAT_EXACT_TOLERANCE` of unit length,
    a normalised copy when within :data:`QUAT_NORM_TOLERANCE`; None when the pose is not
    finite or farther off (the array path then says why).

    In Python floats (the length as :func:`quaternion_norms` sums it, left to right): a dozen
    NumPy calls on 7 numbers cost ~10 µs, and a scene update's poses are each checked at two
    borders.
    """
    x, y, z, qx, qy, qz, qw = pose.tolist()
    norm = math.sqrt(((qx * qx + qy * qy) + qz * qz) + qw * qw)
    if not all(map(math.isfinite, (x, y, z, qx, qy, qz, qw))):
        return None
    if not abs(norm - 1.0) <= QUAT_NORM_TOLERANCE:
        return None
    if abs(norm - 1.0) <= QUAT_EXACT_TOLERANCE:
        return pose
    out = pose.copy()
    out[3:] /= norm
    return out


def check_pose(pose: Any, what: str, error: type[Exception] = PoseError) -> Array:
    """``pose`` as a float array of shape (…, 7) with unit quaternions, or raise ``error``.

    ``what`` names the pose in the message (``"IK target: quaternion length 1.2 is not 1 …"``);
    ``error`` lets a package raise its own type (the engine's ``InvalidScene``…).
    """
    arr = np.array(pose, dtype=np.float64)
    if arr.shape == (7,) and (checked := unit_pose(arr)) is not None:
        return checked
    if arr.shape[-1:] != (7,):
        raise error(f"{what}: a pose has 7 numbers {POSE_LAYOUT}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise error(f"{what}: pose contains NaN or infinite numbers")
    norms = quaternion_norms(arr)
    first = first_off_unit(norms)
    if first is not None:
        raise error(
            f"{what}: quaternion length {norms.ravel()[first]:.6g} is not 1 (at index {first}); "
            f"poses are {POSE_LAYOUT}"
        )
    return normalised(arr, norms)
