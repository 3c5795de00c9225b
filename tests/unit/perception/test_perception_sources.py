"""Frame sources: what each kind does beyond the contract (test_source_contract.py), and the errors
of bad input."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml
from perception_fixtures import write_image

from shared.perception.errors import FrameError, PerceptionError, SourceUnavailable
from shared.perception.source_kinds import guess_kind, open_source
from shared.perception.sources import ImageFolder, V4L2Camera, VideoFile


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


def test_a_corrupt_image_is_raised_once_and_the_folder_reads_on(tmp_path: Path) -> None:
    # A service reads at frame rate: a folder that raised for the same file on every read would
    # never get past it.
    write_image(tmp_path / "a.png", np.zeros((4, 5, 3), np.uint8))
    (tmp_path / "b.png").write_bytes(b"not an image")
    write_image(tmp_path / "c.png", np.zeros((4, 5, 3), np.uint8))
    with ImageFolder(tmp_path) as source:
        first = source.read()
        with pytest.raises(FrameError, match=r"b\.png"):
            source.read()
        last = source.read()
        assert source.read() is None
    assert first is not None and last is not None
    assert (first.index, last.index) == (0, 2)
    assert Path(last.source).name == "c.png"


def test_a_location_the_kind_cannot_take_is_refused() -> None:
    with pytest.raises(SourceUnavailable, match="front: not a location of kind camera: camera:N"):
        open_source("front", "camera")


def test_the_service_world_file_is_named_for_what_it_is() -> None:
    world = Path(__file__).resolve().parents[3] / "deploy" / "perception" / "world.yml"
    with pytest.raises(PerceptionError, match="a world file of the perception service") as info:
        open_source(str(world))
    assert "shared/examples/camera/table.png" in str(info.value)
