"""Sample filtering before linking (IV-A): remove neighbouring samples at zero distance."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .model import Demonstration
from .pose import quat_angle

#: Orientation change [rad] below which a sample counts as not rotated.
MIN_ROTATION = 1e-9


def duplicate_free_indices(demo: Demonstration, min_distance: float) -> NDArray[np.intp]:
    """Indices of the samples kept by the zero-distance filter.

    A sample is dropped when, compared with its predecessor, it moved less than ``min_distance``
    [m] *and* turned less than :data:`MIN_ROTATION` *and* carries the same gripper value and extra
    fields. The paper filters on distance only; the two extra conditions keep what a zero-distance
    filter would wrongly lose: a sample that only rotates in place is real motion, and a robot
    standing still while the gripper closes is the most important moment of a grasp.
    """
    poses = demo.poses
    moved = np.linalg.norm(np.diff(poses[:, :3], axis=0), axis=1) >= min_distance
    turned = quat_angle(poses[1:, 3:], poses[:-1, 3:]) >= MIN_ROTATION
    changed = np.array([demo.extras[i] != demo.extras[i - 1] for i in range(1, demo.n)], dtype=bool)
    if demo.gripper is not None:
        g = demo.gripper
        same = (g[1:] == g[:-1]) | (np.isnan(g[1:]) & np.isnan(g[:-1]))
        changed |= ~same
    keep = np.concatenate(([True], moved | turned | changed))
    return np.flatnonzero(keep).astype(np.intp)


def remove_duplicates(demo: Demonstration, min_distance: float) -> Demonstration:
    """The demonstration without its zero-distance duplicates (:func:`duplicate_free_indices`)."""
    keep = duplicate_free_indices(demo, min_distance)
    return demo if keep.size == demo.n else demo.subset(keep)
