"""Rigid-body maths on one pose at a time, in Python floats.

The same operations as :mod:`.pose`, with its conventions (xyzw quaternions, poses
``[x, y, z, qx, qy, qz, qw]`` [m], rotation vectors axis·angle [rad]), for callers that handle a
handful of poses per call: perception composes ~8 single poses per marker and frame. A NumPy
operation on a 7-vector costs a few microseconds whatever its size, so :func:`.pose.pose_compose`
of two single poses took ~50 µs (a dozen array operations); here it is a few microseconds of
float arithmetic. Arrays go in and come out; the tests check every function against
:mod:`.pose` to rounding.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .pose import Array

Quat = tuple[float, float, float, float]

# As :data:`.pose._SMALL_ANGLE`: below this angle [rad] the series expansions are used.
_SMALL_ANGLE = 1e-8


def _mul(a: Sequence[float], b: Sequence[float]) -> Quat:
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    )


def _rotate(q: Sequence[float], v: Sequence[float]) -> tuple[float, float, float]:
    """``v`` rotated by ``q`` as :func:`.pose.quat_rotate`: ``v + w·t + u × t``, t = 2·u × v."""
    ux, uy, uz, w = q
    vx, vy, vz = v
    tx, ty, tz = 2.0 * (uy * vz - uz * vy), 2.0 * (uz * vx - ux * vz), 2.0 * (ux * vy - uy * vx)
    return (
        vx + w * tx + (uy * tz - uz * ty),
        vy + w * ty + (uz * tx - ux * tz),
        vz + w * tz + (ux * ty - uy * tx),
    )


def _log(q: Sequence[float]) -> tuple[float, float, float]:
    """Rotation vector of a unit quaternion on the shortest arc, as :func:`.pose.quat_log`."""
    x, y, z, w = q
    if w < 0.0:
        x, y, z, w = -x, -y, -z, -w
    s = math.sqrt(x * x + y * y + z * z)
    scale = 2.0 * math.atan2(s, w) / s if s > _SMALL_ANGLE else 2.0 / max(w, 0.5)
    return x * scale, y * scale, z * scale


def _exp(r: Sequence[float]) -> Quat:
    """Unit quaternion of a rotation vector, as :func:`.pose.quat_exp`."""
    x, y, z = r
    theta = math.sqrt(x * x + y * y + z * z)
    k = math.sin(0.5 * theta) / theta if theta > _SMALL_ANGLE else 0.5 - theta**2 / 48.0
    return x * k, y * k, z * k, math.cos(0.5 * theta)


def compose(a: Array, b: Array) -> Array:
    """``a · b`` for two poses: the frame ``b`` expressed in ``a``'s parent frame."""
    av, bv = a.tolist(), b.tolist()
    qa = av[3:]
    px, py, pz = _rotate(qa, bv[:3])
    return np.array((av[0] + px, av[1] + py, av[2] + pz, *_mul(qa, bv[3:])))


def inverse(a: Array) -> Array:
    """The inverse of a pose."""
    x, y, z, qx, qy, qz, qw = a.tolist()
    conj = (-qx, -qy, -qz, qw)
    px, py, pz = _rotate(conj, (x, y, z))
    return np.array((-px, -py, -pz, *conj))


def quat_angle(a: Array, b: Array) -> float:
    """Rotation angle [rad] between orientations ``a`` and ``b`` (shortest arc, in [0, π])."""
    ax, ay, az, aw = a.tolist()
    x, y, z, w = _mul((-ax, -ay, -az, aw), b.tolist())
    return 2.0 * math.atan2(math.sqrt(x * x + y * y + z * z), abs(w))


def from_rotvec(rvec: Array, tvec: Array) -> Array:
    """The pose of OpenCV's ``(rvec, tvec)``: rotation vector [rad], translation [m]."""
    return np.array((*np.ravel(tvec).tolist(), *_exp(np.ravel(rvec).tolist())))


def z_axis(q: Array) -> Array:
    """The third column of the rotation matrix of unit quaternion ``q``: the frame's z axis."""
    x, y, z, w = q.tolist()
    return np.array((2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y)))


def slerp(a: Array, b: Array, alpha: float) -> Array:
    """``a ⊗ exp(α·log(a⁻¹ ⊗ b))``, renormalised, ``w ≥ 0``: from ``a`` (α = 0) to ``b`` (α = 1)
    on the shortest arc."""
    qa = a.tolist()
    ax, ay, az, aw = qa
    rx, ry, rz = _log(_mul((-ax, -ay, -az, aw), b.tolist()))
    x, y, z, w = _mul(qa, _exp((alpha * rx, alpha * ry, alpha * rz)))
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    sign = -1.0 if w / norm < 0.0 else 1.0
    return np.array((sign * x / norm, sign * y / norm, sign * z / norm, sign * w / norm))
