"""Scenes for the engine's tests, without Zenoh: the bundled example, a moved scene, and the
check that samples follow a moved reference (pure functions: unit tests import them too)."""

from __future__ import annotations

import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from shared.contract.messages import ReferenceEntry, SceneUpdate
from shared.engine.model import Demonstration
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
