"""The blueprint hides the collision shapes of every bundled arm, not only the default one's
(with ``--arm fr3`` they had covered the FR3's meshes in the scene view)."""

from __future__ import annotations

import re
from pathlib import Path

from shared.recording import paths
from shared.recording.blueprint import ARM_NAMES, HIDDEN_IN_SCENE
from shared.robot.arms import ARMS

ROBOT_NAME = re.compile(r'<robot\s+name="([^"]+)"')


def test_every_bundled_arms_collision_shapes_are_hidden_in_the_scene() -> None:
    names = set()
    for spec in ARMS.values():
        found = ROBOT_NAME.search(Path(spec.urdf).read_text())
        assert found, spec.urdf
        names.add(found.group(1))
    assert names == set(ARM_NAMES)
    for name in names:
        assert f"{paths.ROBOT}/{name}/collision_geometries" in HIDDEN_IN_SCENE
