"""Deterministic example tasks for tests, benchmarks and documentation.

:func:`pick_and_place` is a table-top task with three references: the tool starts above the table,
bows over to a ``target`` object, descends onto it and grasps (gripper 0 → 1), lifts, carries it to
a ``tray`` and releases it there; a ``box`` stands beside the path and is not touched. Poses are in
a robot base frame with z up; the tool points down (its z axis along −z of the base) and turns
about the vertical on the way.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import PchipInterpolator
from scipy.spatial.transform import Rotation, Slerp

from .model import Demonstration, Reference, Scene

Array = NDArray[np.float64]

_DOWN = Rotation.from_euler("x", 180.0, degrees=True)


def pose(xyz: tuple[float, float, float], yaw_deg: float = 0.0) -> Array:
    """A pose at ``xyz`` [m] with the tool pointing down, turned ``yaw_deg`` about the vertical."""
    rot = Rotation.from_euler("z", yaw_deg, degrees=True) * _DOWN
    return np.concatenate((np.asarray(xyz, dtype=np.float64), rot.as_quat()))


def pick_and_place(n: int = 300, duration: float = 6.0) -> Demonstration:
    """The example task with ``n`` samples over ``duration`` [s] (uniform in time)."""
    # Via points (position [m], yaw [deg], gripper) and their share of the path's time.
    via = [
        ((0.40, -0.30, 0.40), 0.0, 0.0, 0.00),
        ((0.52, -0.10, 0.32), 20.0, 0.0, 0.20),
        ((0.55, 0.10, 0.16), 45.0, 0.0, 0.38),
        ((0.55, 0.10, 0.10), 45.0, 0.0, 0.48),  # at the target: grasp
        ((0.55, 0.10, 0.10), 45.0, 1.0, 0.52),
        ((0.50, 0.20, 0.25), 60.0, 1.0, 0.68),
        ((0.32, 0.30, 0.20), 90.0, 1.0, 0.88),
        ((0.30, 0.30, 0.15), 90.0, 1.0, 0.96),  # at the tray: release
        ((0.30, 0.30, 0.15), 90.0, 0.0, 1.00),
    ]
    s = np.array([v[3] for v in via])
    xyz = np.array([v[0] for v in via])
    u = np.linspace(0.0, 1.0, n)
    # PCHIP: a smooth path that does not overshoot, and stands still between repeated via points.
    path = PchipInterpolator(s, xyz, axis=0)
    yaw = Slerp(s, Rotation.from_euler("z", np.array([[v[1]] for v in via]), degrees=True))
    rot = yaw(u) * _DOWN
    positions = path(u)
    grip = np.interp(u, s, [v[2] for v in via])
    gripper = np.where(grip > 0.5, 1.0, 0.0)
    # A hand never holds perfectly still: a 0.1 mm drift keeps the dwell samples distinct, so
    # that ``n`` is also the number of particles after the zero-distance filter.
    positions[:, 2] += 1e-4 * u
    poses = np.concatenate((positions, rot.as_quat()), axis=1)
    refs = (
        Reference("target", pose((0.55, 0.10, 0.08), 45.0), 0.04),
        Reference("tray", pose((0.30, 0.30, 0.13), 90.0), 0.04),
        Reference("box", pose((0.20, -0.05, 0.10)), 0.04),
    )
    return Demonstration(
        name="pick_and_place",
        times=np.linspace(0.0, duration, n),
        poses=poses,
        references=refs,
        gripper=gripper,
    )


def moved_target_scene(demo: Demonstration, shift: float = 0.15, yaw_deg: float = 90.0) -> Scene:
    """The demonstrated scene with the ``target`` moved ``shift`` [m] along y and turned
    ``yaw_deg`` about the vertical through its centre; everything else (and the start) unchanged."""
    target = demo.reference("target")
    turn = Rotation.from_euler("z", yaw_deg, degrees=True)
    moved = np.concatenate(
        (
            target.pose[:3] + np.array([0.0, shift, 0.0]),
            (turn * Rotation.from_quat(target.pose[3:])).as_quat(),
        )
    )
    refs = [Reference("target", moved, target.radius)] + [
        r for r in demo.references if r.id != "target"
    ]
    return Scene.of(refs, demo.poses[0])
