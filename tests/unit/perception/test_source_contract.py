"""The FrameSource contract, run against every registered kind of source and the service's world.

Every kind of :data:`~shared.perception.source_kinds.SOURCE_KINDS` has a case here that makes a
location for it (a registered kind without one fails :func:`test_every_kind_has_a_case`); the
perception service's simulated world, the one source it builds itself, runs the same checks.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml
from perception_fixtures import (
    CAMERA,
    markers,
    overhead_camera,
    reference_map,
    table_pose,
    write_camera,
    write_image,
)

from services.perception.simworld import SimWorld, SimWorldCamera
from shared.perception.pipeline import PerceptionPipeline, PipelineConfig
from shared.perception.render import render
from shared.perception.source_kinds import SOURCE_KINDS, SourceOptions, guess_kind, open_source
from shared.perception.sources import Frame, FrameSource

FRAMES = 3
PERIOD_S = 0.1  # [s] every file kind is written or configured at 10 frames per second
TRUTH = table_pose(0.45, 0.0, 0.4)
CAMERA_POSE = overhead_camera(0.6, tilt_deg=20.0)


@dataclass(frozen=True)
class Case:
    """An unopened source, and whether its frames show marker 1 at :data:`TRUTH` (not so for a
    real device: its scene is unknown)."""

    source: FrameSource
    location: str | None
    live: bool
    shows_truth: bool = True


@cache
def _images() -> tuple[np.ndarray, ...]:
    """The frames the file kinds are written from: rendered once (~50 ms each), read-only."""
    rng = np.random.default_rng(3)
    scene = markers({1: TRUTH})
    images = tuple(
        render(CAMERA, CAMERA_POSE, scene, blur_px=0.6, noise=2.0, rng=rng) for _ in range(FRAMES)
    )
    for image in images:
        image.flags.writeable = False
    return images


def _registered(kind: str, location: str, shows_truth: bool = True) -> Case:
    source = open_source(location, kind, SourceOptions(period_s=PERIOD_S))
    return Case(source, location, SOURCE_KINDS[kind].live, shows_truth)


def _video(tmp: Path) -> Case:
    path = tmp / "clip.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter.fourcc(*"MJPG"), 1 / PERIOD_S, CAMERA.size)
    assert writer.isOpened()
    for image in _images():
        writer.write(image)
    writer.release()
    return _registered("video", str(path))


def _folder(tmp: Path) -> Case:
    path = tmp / "frames"
    path.mkdir()
    for i, image in enumerate(_images()):
        write_image(path / f"{i:04d}.png", image)
    return _registered("images", str(path))


def _scene_file(tmp: Path) -> Case:
    write_camera(tmp / "cam.yml")
    doc = {
        "camera": "cam.yml",
        "extrinsics": CAMERA_POSE.tolist(),
        "markers": [{"marker": 1, "size": 0.05, "pose": TRUTH.tolist()}],
        "frames": FRAMES,
        "fps": 1 / PERIOD_S,
        "noise": 2.0,
        "blur_px": 0.6,
    }
    (tmp / "sim.yaml").write_text(yaml.safe_dump(doc), encoding="utf-8")
    return _registered("synthetic", str(tmp / "sim.yaml"))


def _camera(_: Path) -> Case:
    devices = sorted(Path("/dev").glob("video[0-9]*"))
    if not devices:
        pytest.skip("no V4L2 device here (its refusal: test_perception_sources.py)")
    return _registered("camera", devices[0].name.removeprefix("video"), shows_truth=False)


def _world(_: Path) -> Case:
    world = SimWorld(reference_map([1]), {"obj1": TRUTH})
    return Case(SimWorldCamera(world, CAMERA, CAMERA_POSE, noise=2.0), None, live=True)


CASES: dict[str, Callable[[Path], Case]] = {
    "camera": _camera,
    "video": _video,
    "images": _folder,
    "synthetic": _scene_file,
}
#: Sources outside the registry that keep the same contract.
OTHERS: dict[str, Callable[[Path], Case]] = {"service-world": _world}


def test_every_kind_has_a_case() -> None:
    assert sorted(CASES) == sorted(SOURCE_KINDS)


def _read(source: FrameSource, count: int) -> list[Frame]:
    frames: list[Frame] = []
    for _ in range(count):
        frame = source.read()
        assert frame is not None, f"{source.name}: ended after {len(frames)} frames"
        frames.append(frame)
    return frames


@pytest.mark.parametrize("name", [*CASES, *OTHERS])
def test_every_source_keeps_the_contract(name: str, tmp_path: Path) -> None:
    case = {**CASES, **OTHERS}[name](tmp_path)
    source = case.source
    if case.location is not None:
        assert guess_kind(case.location) == name  # what pbd perceive would open
    before = time.time()
    with source:
        frames = _read(source, FRAMES)
        if not case.live:
            assert source.read() is None  # a file ends …
            assert source.read() is None  # … and the end stays the end
    after = time.time()
    source.close()  # closing twice is harmless
    with source:
        again = _read(source, 1)

    assert [f.index for f in frames] == list(range(FRAMES))
    assert again[0].index == 0  # reopening starts over
    stamps = [f.stamp for f in frames]
    if case.live:
        assert before <= stamps[0] and stamps == sorted(stamps) and stamps[-1] <= after
    else:
        assert stamps == pytest.approx([0.0, 0.1, 0.2])
        assert again[0].stamp == 0.0
    pipeline = PerceptionPipeline(PipelineConfig(CAMERA, reference_map([1]), CAMERA_POSE))
    for frame in frames:
        assert frame.image.ndim == 3 and frame.image.shape[2] == 3
        assert frame.image.dtype == np.uint8
        if case.shows_truth:
            assert frame.image.shape[:2] == (CAMERA.height, CAMERA.width)
            (estimate,) = pipeline.process(frame).references
            assert estimate.seen and estimate.pose is not None
            assert np.linalg.norm(estimate.pose[:3] - TRUTH[:3]) < 0.003  # MJPG included
