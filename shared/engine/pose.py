"""Vectorised rigid-body maths on unit quaternions and poses.

Conventions, fixed once for the whole project:
- quaternions are ``[qx, qy, qz, qw]`` (xyzw, as Pinocchio's ``SE3ToXYZQUAT``, Rerun, ROS, scipy);
- a pose is ``[x, y, z, qx, qy, qz, qw]``: position [m] and orientation of a frame in the world
  (= robot base) frame;
- rotation vectors are axis·angle [rad], expressed in the world frame;
- every function broadcasts over leading axes, so one call handles a whole trajectory.

These kernels sit on the engine's hot path (several calls per force evaluation), which is why they
are written out instead of going through ``scipy.spatial.transform.Rotation`` objects; the tests
check them against scipy.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

# Below this rotation angle [rad] the series expansions of exp/log are used (no 0/0).
_SMALL_ANGLE = 1e-8


def quat_mul(a: Array, b: Array) -> Array:
    """Hamilton product ``a ⊗ b`` (apply ``b`` first, then ``a``)."""
    ax, ay, az, aw = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bx, by, bz, bw = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack(
        (
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ),
        axis=-1,
    )


def quat_conj(q: Array) -> Array:
    """Conjugate, the inverse of a unit quaternion."""
    result: Array = q * np.array([-1.0, -1.0, -1.0, 1.0])
    return result


def cross(a: Array, b: Array) -> Array:
    """Cross product over the last axis (``np.cross`` costs several times more on small arrays)."""
    ax, ay, az = a[..., 0], a[..., 1], a[..., 2]
    bx, by, bz = b[..., 0], b[..., 1], b[..., 2]
    return np.stack((ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx), axis=-1)


def quat_rotate(q: Array, v: Array) -> Array:
    """Rotate vectors ``v`` (…, 3) by unit quaternions ``q`` (…, 4)."""
    u = q[..., :3]
    w = q[..., 3:4]
    t = 2.0 * cross(u, v)
    result: Array = v + w * t + cross(u, t)
    return result


def quat_normalize(q: Array) -> Array:
    """Scale quaternions to unit length."""
    result: Array = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return result


def quat_log(q: Array) -> Array:
    """Rotation vector [rad] of a unit quaternion, on the shortest arc (angle in [0, π]).

    ``q`` and ``-q`` are the same rotation; the sign is flipped so that ``w ≥ 0`` first, which
    is what makes the result the shortest rotation (the paper's torque needs this, see
    docs/algorithm.md, "Torque").
    """
    q = np.where(q[..., 3:4] < 0.0, -q, q)
    v = q[..., :3]
    s = np.linalg.norm(v, axis=-1, keepdims=True)
    w = q[..., 3:4]
    angle = 2.0 * np.arctan2(s, w)
    # angle / s → 2 / w as s → 0 (w → 1). The floor on w only keeps the unused branch finite
    # for half-turns (w = 0), where np.where would otherwise warn about a division by zero.
    scale = np.where(
        s > _SMALL_ANGLE, angle / np.maximum(s, _SMALL_ANGLE), 2.0 / np.maximum(w, 0.5)
    )
    result: Array = v * scale
    return result


def quat_exp(r: Array) -> Array:
    """Unit quaternion of a rotation vector ``r`` [rad] (the inverse of :func:`quat_log`)."""
    theta = np.linalg.norm(r, axis=-1, keepdims=True)
    half = 0.5 * theta
    # sin(θ/2)/θ → 1/2 − θ²/48 as θ → 0.
    k = np.where(
        theta > _SMALL_ANGLE, np.sin(half) / np.maximum(theta, _SMALL_ANGLE), 0.5 - theta**2 / 48.0
    )
    return np.concatenate((r * k, np.cos(half)), axis=-1)


def quat_angle(a: Array, b: Array) -> Array:
    """Rotation angle [rad] between orientations ``a`` and ``b`` (shortest arc, in [0, π]).

    Computed as ``2·atan2(|v|, |w|)`` of ``a⁻¹ ⊗ b``, which stays accurate for tiny angles where
    ``2·arccos(a·b)`` loses half its digits.
    """
    d = quat_mul(quat_conj(a), b)
    result: Array = 2.0 * np.arctan2(np.linalg.norm(d[..., :3], axis=-1), np.abs(d[..., 3]))
    return result


def pose_compose(a: Array, b: Array) -> Array:
    """``a · b`` for poses ``[p, q]``: the frame ``b`` expressed in ``a``'s parent frame."""
    p = a[..., :3] + quat_rotate(a[..., 3:], b[..., :3])
    q = quat_mul(a[..., 3:], b[..., 3:])
    return np.concatenate((p, q), axis=-1)


def pose_inverse(a: Array) -> Array:
    """Inverse of poses ``[p, q]``."""
    qi = quat_conj(a[..., 3:])
    return np.concatenate((-quat_rotate(qi, a[..., :3]), qi), axis=-1)


def relative_pose(frame: Array, target: Array) -> Array:
    """``frame⁻¹ · target``: ``target`` expressed in ``frame`` (e.g. ``(t_j^D)⁻¹ t_i^D``)."""
    return pose_compose(pose_inverse(frame), target)
