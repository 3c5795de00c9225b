"""Scenes for the engine's tests, without Zenoh: the bundled example, a moved scene, and the
check that samples follow a moved reference (pure functions: unit tests import them too)."""

from __future__ import annotations

import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from shared.contract.messages import ReferenceEntry, SceneUpdate
from shared.engine.examples import moved_target_scene
from shared.engine.model import Demonstration, Reference, Scene
from shared.engine.pose import pose_compose, relative_pose
from shared.formats import read_demonstration

EXAMPLE = Path(__file__).resolve().parents[2] / "shared" / "examples" / "pick_place.json"


def example() -> Demonstration:
    """The bundled pick-and-place demonstration (291 samples; references cup and tray)."""
    return read_demonstration(EXAMPLE)


def moved_scene(
    demo: Demonstration, ref_id: str, xyz: Sequence[float], yaw_deg: float, seq: int
) -> SceneUpdate:
    """The demonstrated scene with ``ref_id`` at ``xyz`` [m], upright, turned ``yaw_deg``."""
    refs = []
    for ref in demo.references:
        pose = ref.pose
        if ref.id == ref_id:
            quat = Rotation.from_euler("z", yaw_deg, degrees=True).as_quat()
            pose = np.concatenate((np.asarray(xyz, dtype=np.float64), quat))
        refs.append(ReferenceEntry(ref.id, pose, ref.radius))
    return SceneUpdate(tuple(refs), time.time(), seq)


def target_error(
    demo: Demonstration, ref_id: str, ref_now: np.ndarray, poses: np.ndarray, near_m: float = 0.025
) -> float:
    """Largest distance [m] of the samples the demonstration had within ``near_m`` of ``ref_id``
    from where they belong relative to the reference's new pose ``ref_now``."""
    ref = demo.reference(ref_id)
    near = np.flatnonzero(np.linalg.norm(demo.poses[:, :3] - ref.pose[:3], axis=1) < near_m)
    assert near.size >= 3, "the check needs samples at the reference"
    assert poses.shape == demo.poses.shape
    want = pose_compose(ref_now, relative_pose(ref.pose, demo.poses[near]))
    return float(np.max(np.linalg.norm(poses[near, :3] - want[:, :3], axis=1)))


#: The direct solver's test scenes (:func:`solver_scene`).
SOLVER_SCENES = ("moved", "moved+start", "moved+obstacle")


def solver_scene(demo: Demonstration, kind: str) -> Scene:
    """The target of :func:`~shared.engine.examples.pick_and_place` moved 15 cm and turned 90°;
    with "moved+start" also a new, tilted robot start (its orientation turns about a
    non-vertical axis, so the rotations no longer commute), with "moved+obstacle" a ball on the
    demonstrated path that still touches the adapted one."""
    moved = moved_target_scene(demo, 0.15, 90.0)
    refs = list(moved.references.values())
    if kind == "moved":
        return moved
    if kind == "moved+start":
        start = demo.poses[0].copy()
        start[:3] += [0.05, -0.05, 0.03]
        tilt = Rotation.from_euler("xy", [30.0, 20.0], degrees=True)
        start[3:] = (tilt * Rotation.from_quat(start[3:])).as_quat()
        return Scene.of(refs, start)
    ball = Reference("ball", np.array([0.50, -0.15, 0.36, 0.0, 0.0, 0.0, 1.0]), 0.03)
    return Scene.of(refs, demo.poses[0], obstacles=[ball])
