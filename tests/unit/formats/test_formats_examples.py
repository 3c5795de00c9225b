"""The bundled example generator: a plausible pick-and-place and its moved scene."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from shared.engine.pose import quat_angle
from shared.examples.make_examples import write_examples
from shared.formats import read_demonstration, read_scene


def test_examples_are_deterministic_and_plausible(tmp_path: Path) -> None:
    demo_path, scene_path = write_examples(tmp_path)
    first = demo_path.read_text(encoding="utf-8"), scene_path.read_text(encoding="utf-8")
    write_examples(tmp_path)
    assert (demo_path.read_text(encoding="utf-8"), scene_path.read_text(encoding="utf-8")) == first

    demo = read_demonstration(demo_path)
    assert 150 <= demo.n <= 300
    assert np.allclose(np.diff(demo.times), 0.02)  # 50 Hz
    reach = np.linalg.norm(demo.poses[:, :2], axis=1)
    assert np.all((reach > 0.3) & (reach < 0.75))
    assert np.all(demo.poses[:, 2] > 0.05)  # above the table
    # Smooth and hand-paced: under 0.75 m/s, so no jump of more than 1.5 cm between samples.
    assert np.max(np.linalg.norm(np.diff(demo.poses[:, :3], axis=0), axis=1)) < 0.015
    assert demo.gripper is not None
    assert demo.gripper[0] == 0.0
    assert demo.gripper[-1] == 0.0
    assert np.max(demo.gripper) == 1.0
    assert {r.id for r in demo.references} == {"cup", "tray"}
    assert all(0.04 <= r.radius <= 0.06 for r in demo.references)

    scene = read_scene(scene_path)
    cup, moved = demo.reference("cup"), scene.references["cup"]
    assert abs(np.linalg.norm(moved.pose[:3] - cup.pose[:3]) - 0.15) < 0.005
    assert math.isclose(float(quat_angle(moved.pose[3:], cup.pose[3:])), math.pi / 2)
    assert np.array_equal(scene.references["tray"].pose, demo.reference("tray").pose)
    assert scene.robot_start is not None
    assert 0.0 < np.linalg.norm(scene.robot_start[:3] - demo.poses[0, :3]) < 0.05
