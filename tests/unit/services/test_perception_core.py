"""The perception service's pure parts: the core's scene logic, the simulated world, ``--source``.

Frames come from the real simulated camera with the deploy files (no Zenoh, no process).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from services.perception.config import DEPLOY
from services.perception.core import FrameOutcome, PerceptionCore
from services.perception.simworld import SimWorld, SimWorldCamera, UnknownObject, read_world
from services.perception.sources import SourceSpec, parse_source
from shared.contract.messages import ReferenceEntry, SceneUpdate
from shared.perception import (
    Frame,
    PerceptionError,
    PerceptionPipeline,
    PipelineConfig,
    parse_extrinsics,
    read_calibration,
    read_reference_map,
)

CONFIG = PipelineConfig(
    read_calibration(DEPLOY / "camera.yml"),
    read_reference_map(DEPLOY / "markers.yml"),
    parse_extrinsics(str(DEPLOY / "extrinsics.yml")),
)
START = read_world(DEPLOY / "world.yml").poses


class Rig:
    """A simulated world, its camera and a core, stepped frame by frame with fake stamps."""

    def __init__(self, start: dict[str, np.ndarray], noise: float = 1.0) -> None:
        self.world = SimWorld(CONFIG.references, start)
        self.camera = SimWorldCamera(self.world, CONFIG.camera, CONFIG.pose_base_camera, noise)
        self.camera.open()
        self.core = PerceptionCore(PerceptionPipeline(CONFIG))
        self.t = 1000.0

    def step(self, frames: int = 1) -> list[FrameOutcome]:
        out = []
        for _ in range(frames):
            self.t += 1.0 / 15.0
            frame = self.camera.read()
            out.append(self.core.handle_frame(Frame(frame.image, self.t, 0, "sim"), self.t))
        return out

    def move(self, ref: str, pose: np.ndarray) -> None:
        self.world.place(SceneUpdate((ReferenceEntry(ref, pose, 0.0),), 1.0, 0))


def scenes(outcomes: list[FrameOutcome]) -> list[SceneUpdate]:
    return [o.scene for o in outcomes if o.scene is not None]


def test_a_scene_is_published_on_change_only_and_on_request() -> None:
    rig = Rig(START)
    first = scenes(rig.step(10))
    assert len(first) == 1  # pixel noise stays inside the 1 mm / 0.5° deadband
    radii = {r.id: r.radius for r in first[0].references}
    assert radii == {"cup": 0.045, "tray": 0.06, "box": 0.07}
    for ref in first[0].references:
        assert np.linalg.norm(ref.pose[:3] - START[ref.id][:3]) < 1e-3
    rig.core.request_scene()  # an engine reported "ready"
    again = scenes(rig.step(2))
    assert [s.seq for s in again] == [2]
    moved = START["cup"].copy()
    moved[:2] += (0.05, 0.04)
    rig.move("cup", moved)
    after = scenes(rig.step(6))  # a jump waits for a second agreeing frame, then goes out once
    assert len(after) == 1 and after[0].seq == 3
    cup = next(r.pose for r in after[0].references if r.id == "cup")
    assert np.linalg.norm(cup[:3] - moved[:3]) < 1e-3
    assert rig.core.frames == 18 and not rig.core.errors


def test_a_reference_out_of_view_keeps_its_last_pose_and_one_never_seen_is_left_out() -> None:
    rig = Rig({"cup": START["cup"]})  # no tray in the world
    (scene,) = scenes(rig.step(3))
    assert [r.id for r in scene.references] == ["cup"]
    poses = rig.step()[0].poses
    assert poses is not None
    tray = next(o for o in poses.observations if o.id == "tray")
    assert not tray.seen and tray.pose is None and tray.stamp is None
    cup = next(o for o in poses.observations if o.id == "cup")
    last, seen_at = cup.pose, cup.stamp
    assert last is not None and seen_at == rig.t
    rig.move("cup", np.array([0.5, 2.0, 0.045, 0, 0, 0, 1.0]))  # out of view
    outcomes = rig.step(3)
    assert not scenes(outcomes)  # nothing moved, nothing to tell
    cups = [o for x in outcomes if x.poses for o in x.poses.observations if o.id == "cup"]
    assert cups and all(not o.seen and o.pose is not None for o in cups)
    assert all(np.array_equal(o.pose, last) for o in cups if o.pose is not None)
    assert all(o.stamp == seen_at for o in cups) and rig.t > seen_at  # the pose's own time
    rig.move("tray", START["tray"])
    (scene,) = scenes(rig.step(3))
    held = next(r.pose for r in scene.references if r.id == "cup")
    assert np.array_equal(held, last)


def test_a_bad_frame_is_counted_not_raised() -> None:
    rig = Rig(START)
    small = Frame(np.zeros((480, 640, 3), np.uint8), 1.0, 0, "small.png")
    outcome = rig.core.handle_frame(small, 1.0)
    assert outcome.poses is None and outcome.error is not None
    assert "small.png: image is 640x480, the calibration is for 1280x720" in outcome.error
    assert rig.core.errors == {"bad_frame": 1} and rig.core.frames == 0
    assert "refused: bad_frame 1" in rig.core.summary()


def test_the_world_refuses_unknown_objects_and_moves_nothing() -> None:
    world = SimWorld(CONFIG.references, START)
    cup = ReferenceEntry("cup", np.array([0.1, 0.1, 0.045, 0, 0, 0, 1.0]), 0.0)
    bad = SceneUpdate((cup, ReferenceEntry("mug", START["cup"], 0.0)), 1.0, 0)
    with pytest.raises(UnknownObject, match=r"unknown object .mug. .*cup, tray, box"):
        world.place(bad)
    snapshot = world.snapshot()
    assert snapshot.seq == 0
    assert np.array_equal(next(r.pose for r in snapshot.references if r.id == "cup"), START["cup"])
    with pytest.raises(UnknownObject):
        SimWorld(CONFIG.references, {"mug": START["cup"]})


def test_world_files_are_checked(tmp_path: Path) -> None:
    path = tmp_path / "world.yml"
    path.write_text("references: {cup: [0, 0, 0, 0, 0, 0, 2]}\n")
    with pytest.raises(PerceptionError, match=r"references\.cup"):
        read_world(path)
    path.write_text("references: {}\nnoise: -1\n")
    with pytest.raises(PerceptionError, match="noise: must be a number ≥ 0"):
        read_world(path)
    assert read_world(DEPLOY / "world.yml").noise == pytest.approx(1.0)


@pytest.mark.parametrize(
    ("text", "spec"),
    [
        ("synthetic", SourceSpec("synthetic")),
        ("camera:0", SourceSpec("camera", "0")),
        ("video:a:b.mp4", SourceSpec("video", "a:b.mp4")),
        ("images:shots/", SourceSpec("images", "shots/")),
        ("synthetic:scene.yml", SourceSpec("synthetic", "scene.yml")),
    ],
)
def test_source_specs(text: str, spec: SourceSpec) -> None:
    assert parse_source(text) == spec
    assert str(spec) == text


@pytest.mark.parametrize("text", ["webcam", "camera", "camera:front", "synthetic:", "video:"])
def test_bad_source_specs_say_what_to_write(text: str) -> None:
    with pytest.raises(ValueError, match="--source"):
        parse_source(text)
