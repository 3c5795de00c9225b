"""Sample filtering before linking (IV-A): remove neighbouring samples at zero distance."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .model import Demonstration

#: Orientation change [rad] below which a sample counts as not rotated.
MIN_ROTATION = 1e-9


def duplicate_free_indices(demo: Demonstration, min_distance: float) -> NDArray[np.intp]:
    """Indices of the samples kept by the zero-distance filter.

    A sample is dropped when, compared with the last kept sample, it moved less than
    ``min_distance`` [m] *and* turned less than :data:`MIN_ROTATION` *and* carries the same gripper
    value and extra fields. The paper filters on distance only; the two extra conditions keep what
    a zero-distance filter would wrongly lose: a sample that only rotates in place is real
    motion, and a robot standing still while the gripper closes is the most important moment of a
    grasp.
    """
    # Plain floats: the comparison is sequential (against the last kept sample), and scalar
    # maths on Python floats costs a microsecond where a NumPy call on one row costs ten.
    positions = demo.poses[:, :3].tolist()
    quats = demo.poses[:, 3:].tolist()
    grip = None if demo.gripper is None else demo.gripper.tolist()
    keep = [0]
    for i in range(1, demo.n):
        last = keep[-1]  # the last kept sample, not the predecessor: slow motion adds up
        moved = math.dist(positions[i], positions[last]) >= min_distance
        turned = _angle(quats[last], quats[i]) >= MIN_ROTATION
        changed = demo.extras[i] != demo.extras[last] or (
            grip is not None and not _same(grip[i], grip[last])
        )
        if moved or turned or changed:
            keep.append(i)
    return np.asarray(keep, dtype=np.intp)


def _angle(a: list[float], b: list[float]) -> float:
    """Rotation angle [rad] from quaternion ``a`` to ``b`` (xyzw), as :func:`pose.quat_angle`."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    # The vector part and the scalar part of conj(a) ⊗ b.
    x = aw * bx - ax * bw - ay * bz + az * by
    y = aw * by + ax * bz - ay * bw - az * bx
    z = aw * bz - ax * by + ay * bx - az * bw
    w = aw * bw + ax * bx + ay * by + az * bz
    return 2.0 * math.atan2(math.sqrt(x * x + y * y + z * z), abs(w))


def _same(a: float, b: float) -> bool:
    return a == b or (math.isnan(a) and math.isnan(b))


def remove_duplicates(demo: Demonstration, min_distance: float) -> Demonstration:
    """The demonstration without its zero-distance duplicates (:func:`duplicate_free_indices`)."""
    keep = duplicate_free_indices(demo, min_distance)
    return demo if keep.size == demo.n else demo.subset(keep)
