"""Frame sources: one contract for every kind, a video round trip, and the errors of bad input."""

from __future__ import annotations

from collections.abc import Callable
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

from shared.perception.errors import FrameError, PerceptionError, SourceUnavailable
from shared.perception.pipeline import PerceptionPipeline, PipelineConfig
from shared.perception.render import render
from shared.perception.sources import (
    FrameSource,
    ImageFolder,
    V4L2Camera,
    VideoFile,
    guess_kind,
    open_source,
)
from shared.perception.synthetic import SyntheticCamera

FRAMES = 3
TRUTH = table_pose(0.45, 0.0, 0.4)
CAMERA_POSE = overhead_camera(0.6, tilt_deg=20.0)


def _images() -> list[np.ndarray]:
    rng = np.random.default_rng(3)
    scene = markers({1: TRUTH})
    return [
        render(CAMERA, CAMERA_POSE, scene, blur_px=0.6, noise=2.0, rng=rng) for _ in range(FRAMES)
    ]


def _video(path: Path, fps: float = 10.0) -> Path:
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter.fourcc(*"MJPG"), fps, CAMERA.size)
    assert writer.isOpened()
    for image in _images():
        writer.write(image)
    writer.release()
    return path


def _folder(path: Path) -> Path:
    path.mkdir()
    for i, image in enumerate(_images()):
        write_image(path / f"{i:04d}.png", image)
    return path


def _synthetic(_: Path) -> FrameSource:
    return SyntheticCamera(CAMERA, CAMERA_POSE, markers({1: TRUTH}), frames=FRAMES, fps=10.0)


def _synthetic_file(tmp_path: Path) -> FrameSource:
    write_camera(tmp_path / "cam.yml")
    doc = {
        "camera": "cam.yml",
        "extrinsics": CAMERA_POSE.tolist(),
        "markers": [{"marker": 1, "size": 0.05, "pose": TRUTH.tolist()}],
        "frames": FRAMES,
        "fps": 10,
        "noise": 2.0,
        "blur_px": 0.6,
    }
    (tmp_path / "sim.yaml").write_text(yaml.safe_dump(doc), encoding="utf-8")
    return open_source(str(tmp_path / "sim.yaml"))


MAKERS: dict[str, Callable[[Path], FrameSource]] = {
    "video": lambda tmp: VideoFile(_video(tmp / "clip.avi")),
    "images": lambda tmp: ImageFolder(_folder(tmp / "frames"), period_s=0.1),
    "synthetic": _synthetic,
    "synthetic-file": _synthetic_file,
}


@pytest.mark.parametrize("kind", MAKERS)
def test_every_source_keeps_the_contract(kind: str, tmp_path: Path) -> None:
    source = MAKERS[kind](tmp_path)
    pipeline = PerceptionPipeline(PipelineConfig(CAMERA, reference_map([1]), CAMERA_POSE))
    with source:
        frames = list(source)
        assert source.read() is None  # the end stays the end
    source.close()  # closing twice is harmless

    assert [f.index for f in frames] == list(range(FRAMES))
    assert [f.stamp for f in frames] == pytest.approx([0.0, 0.1, 0.2])
    for frame in frames:
        assert frame.image.shape == (CAMERA.height, CAMERA.width, 3)
        assert frame.image.dtype == np.uint8
        (estimate,) = pipeline.process(frame).references
        assert estimate.seen and estimate.pose is not None
        assert np.linalg.norm(estimate.pose[:3] - TRUTH[:3]) < 0.003  # MJPG included


def test_reopening_a_source_starts_over(tmp_path: Path) -> None:
    source = VideoFile(_video(tmp_path / "clip.avi"))
    with source:
        first = [f.index for f in source]
    with source:
        again = [f.index for f in source]
    assert first == again == list(range(FRAMES))


def test_image_folder_reads_in_name_order_with_depth(tmp_path: Path) -> None:
    folder, depth_dir = tmp_path / "rgb", tmp_path / "depth"
    folder.mkdir()
    depth_dir.mkdir()
    for name in ("b.png", "a.png", "c.png"):
        write_image(folder / name, np.zeros((4, 5, 3), np.uint8))
    np.save(depth_dir / "a.npy", np.full((4, 5), 0.6))
    cv2.imwrite(str(depth_dir / "b.png"), np.full((4, 5), 750, np.uint16))  # [mm]

    with ImageFolder(folder, depth_dir=depth_dir) as source:
        frames = list(source)

    assert [Path(f.source).name for f in frames] == ["a.png", "b.png", "c.png"]
    assert frames[0].depth is not None and frames[0].depth[0, 0] == pytest.approx(0.6)
    assert frames[1].depth is not None and frames[1].depth[0, 0] == pytest.approx(0.75)
    assert frames[2].depth is None


def test_corrupt_image_is_a_clear_error(tmp_path: Path) -> None:
    bad = tmp_path / "bad.png"
    bad.write_bytes(b"\x89PNG\r\n\x1a\n not really an image")
    with ImageFolder(bad) as source, pytest.raises(FrameError) as info:
        source.read()
    assert str(info.value) == f"{bad}: file: not an image OpenCV can decode (corrupt or truncated?)"


@pytest.mark.parametrize("kind", ["video", "images"])
def test_missing_file_is_a_clear_error(kind: str, tmp_path: Path) -> None:
    missing = str(tmp_path / "nothing.avi")
    with pytest.raises(SourceUnavailable, match="no such file"):
        open_source(missing, kind).open()


def test_a_file_that_is_not_a_video_is_refused(tmp_path: Path) -> None:
    junk = tmp_path / "junk.avi"
    junk.write_bytes(b"RIFF" + bytes(200))
    with pytest.raises(PerceptionError, match=str(junk)), VideoFile(junk) as source:
        source.read()


def test_camera_that_cannot_be_opened_says_so(capfd: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SourceUnavailable, match=r"camera 97: cannot open /dev/video97"):
        V4L2Camera(97).open()
    assert "WARN" not in capfd.readouterr().err  # OpenCV's own warnings are silenced


def test_kind_is_guessed_from_the_location(tmp_path: Path) -> None:
    assert guess_kind("0") == "camera"
    assert guess_kind(str(tmp_path)) == "images"
    assert guess_kind("shot.JPG") == "images"
    assert guess_kind("clip.mp4") == "video"
    assert guess_kind("sim.yml") == "synthetic"
    with pytest.raises(SourceUnavailable, match="unknown source kind"):
        open_source("x", "kinect")


def test_bad_synthetic_scene_names_the_field(tmp_path: Path) -> None:
    path = tmp_path / "sim.yml"
    doc = {"camera": {"width": 640, "height": 480, "focal_px": 500}, "extrinsics": [0, 0, 1],
           "markers": []}  # fmt: skip
    path.write_text(yaml.safe_dump(doc), encoding="utf-8")
    with pytest.raises(PerceptionError, match=r"sim.yml: extrinsics: a pose is 7 numbers"):
        open_source(str(path))
