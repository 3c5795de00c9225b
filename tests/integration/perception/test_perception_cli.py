"""``pbd perceive`` and ``pbd calibrate`` through ``shared.cli.main.main``."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml
from perception_fixtures import (
    CAMERA,
    markers,
    overhead_camera,
    table_pose,
    write_camera,
    write_image,
    write_map,
)
from scipy.spatial.transform import Rotation

from shared.cli.main import main
from shared.formats import read_scene
from shared.perception.camera import CameraModel, read_calibration
from shared.perception.charuco import CharucoSpec
from shared.perception.frames import look_at
from shared.perception.render import charuco_plane, chessboard_plane, render, render_depth

TRUTHS = {1: table_pose(0.42, -0.06, 0.3), 2: table_pose(0.50, 0.07, -0.8)}
CAMERA_POSE = overhead_camera(0.6, tilt_deg=20.0)
EXTRINSICS = ",".join(repr(float(v)) for v in CAMERA_POSE)


@pytest.fixture
def files(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """cam.yml, map.yml (markers 1 and 3) and shot.png (markers 1 and 2) in the working dir."""
    monkeypatch.chdir(tmp_path)
    write_camera(tmp_path / "cam.yml")
    write_map(tmp_path / "map.yml", [1, 3])
    rng = np.random.default_rng(5)
    image = render(CAMERA, CAMERA_POSE, markers(TRUTHS), blur_px=0.7, noise=2.0, rng=rng)
    write_image(tmp_path / "shot.png", image)
    return tmp_path


def _perceive(*extra: str) -> list[str]:
    return ["perceive", *extra, "--camera", "cam.yml", "--markers", "map.yml"]


def _fails(argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    status = main(argv)
    out, err = capsys.readouterr()
    assert status == 2, err
    assert out == "" and err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith("pbd: error: ")
    return err.removeprefix("pbd: error: ").rstrip("\n")


def test_perceive_prints_reference_poses_in_the_base_frame(
    files: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    status = main([*_perceive("shot.png"), "--extrinsics", EXTRINSICS])
    out, err = capsys.readouterr()
    assert status == 0, err
    doc = json.loads(out)
    assert doc["format"] == "pbd.perception/1" and doc["source"] == "shot.png"
    seen, missing = doc["references"]
    assert seen["id"] == "obj1" and seen["status"] == "seen" and seen["marker"] == 1
    assert np.linalg.norm(np.array(seen["pose"][:3]) - TRUTHS[1][:3]) < 0.003
    assert missing == {
        "id": "obj3", "status": "not_seen", "pose": None, "radius": 0.04, "stamp": None,
        "marker": None, "error_px": None, "ambiguous": None,
    }  # fmt: skip
    assert doc["ignored_markers"] == [2]
    assert err == "pbd: warning: shot.png: reference 'obj3' not seen\n"


def test_perceive_scene_feeds_pbd_adapt(files: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert (
        main([*_perceive("shot.png"), "--extrinsics", EXTRINSICS, "--scene", "-o", "s.json"]) == 0
    )
    scene = read_scene(files / "s.json")
    assert list(scene.references) == ["obj1"]
    assert np.linalg.norm(scene.references["obj1"].pose[:3] - TRUTHS[1][:3]) < 0.003


def test_perceive_every_frame_of_a_video(files: Path, capsys: pytest.CaptureFixture[str]) -> None:
    image = cv2.imread("shot.png")
    assert image is not None
    writer = cv2.VideoWriter("clip.avi", cv2.VideoWriter.fourcc(*"MJPG"), 15.0, CAMERA.size)
    for _ in range(3):
        writer.write(image)
    writer.release()
    assert main([*_perceive("clip.avi"), "--every-frame", "--extrinsics", EXTRINSICS]) == 0
    records = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [r["frame"] for r in records] == [0, 1, 2]
    assert [r["stamp"] for r in records] == pytest.approx([0.0, 1 / 15, 2 / 15])
    assert all(r["references"][0]["status"] == "seen" for r in records)


def test_without_extrinsics_poses_are_in_the_camera_frame(
    files: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(_perceive("shot.png")) == 0
    pose = json.loads(capsys.readouterr().out)["references"][0]["pose"]
    assert 0.5 < pose[2] < 0.7  # straight ahead of the camera, ~0.6 m


def test_perceive_a_synthetic_scene_file(files: Path, capsys: pytest.CaptureFixture[str]) -> None:
    doc = {
        "camera": "cam.yml",
        "extrinsics": CAMERA_POSE.tolist(),
        "markers": [{"marker": 1, "size": 0.05, "pose": TRUTHS[1].tolist()}],
        "frames": 2,
        "noise": 2.0,
    }
    Path("sim.yml").write_text(yaml.safe_dump(doc), encoding="utf-8")
    assert main([*_perceive("sim.yml"), "--extrinsics", EXTRINSICS]) == 0
    doc_out = json.loads(capsys.readouterr().out)
    assert doc_out["frame"] == 1
    assert np.linalg.norm(np.array(doc_out["references"][0]["pose"][:3]) - TRUTHS[1][:3]) < 0.003


def test_perceive_with_depth_images(files: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # The map claims 5.5 cm markers (they are 5 cm): only the depth images get the distance right.
    write_map(Path("map.yml"), [1, 3], size=0.055)
    Path("rgb").mkdir()
    Path("depth").mkdir()
    Path("shot.png").rename("rgb/shot.png")
    np.save("depth/shot.npy", render_depth(CAMERA, CAMERA_POSE, markers(TRUTHS)))
    argv = [*_perceive("rgb"), "--depth", "depth", "--extrinsics", EXTRINSICS]
    assert main(argv) == 0
    pose = json.loads(capsys.readouterr().out)["references"][0]["pose"]
    assert np.linalg.norm(np.array(pose[:3]) - TRUTHS[1][:3]) < 0.003
    video_argv = [*_perceive("clip.avi"), "--depth", "depth"]
    assert (
        _fails(video_argv, capsys) == "--depth: only with images or an image folder, not clip.avi"
    )


def test_corrupt_image(files: Path, capsys: pytest.CaptureFixture[str]) -> None:
    Path("bad.png").write_bytes(Path("shot.png").read_bytes()[:40])
    message = _fails(_perceive("bad.png"), capsys)
    assert message == "bad.png: file: not an image OpenCV can decode (corrupt or truncated?)"


def test_missing_input(files: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert _fails(_perceive("nothing.png"), capsys) == "nothing.png: file: no such file or folder"
    assert _fails(_perceive("nothing.mp4"), capsys) == "nothing.mp4: file: no such file"


def test_malformed_marker_map(files: Path, capsys: pytest.CaptureFixture[str]) -> None:
    Path("map.yml").write_text("markers: [{marker: 1, size: 0.05\n", encoding="utf-8")
    assert _fails(_perceive("shot.png"), capsys).startswith("map.yml: line ")


def test_missing_calibration(files: Path, capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["perceive", "shot.png", "--camera", "none.yml", "--markers", "map.yml"]
    assert _fails(argv, capsys) == "none.yml: file: no such file"


def test_image_of_another_size(files: Path, capsys: pytest.CaptureFixture[str]) -> None:
    write_image(Path("small.png"), np.zeros((480, 640, 3), np.uint8))
    message = _fails(_perceive("small.png"), capsys)
    assert message.startswith("small.png: image is 640x480, the calibration is for 1280x720")


def _board_views(camera: CameraModel, count: int) -> list[np.ndarray]:
    rng = np.random.default_rng(11)
    images = []
    for _ in range(count):
        tilt = Rotation.from_euler("xyz", rng.uniform(-35, 35, 3), degrees=True).as_quat()
        board = chessboard_plane(8, 6, 0.03, np.concatenate(([0.0, 0.0, 0.0], tilt)))
        eye = [rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), rng.uniform(0.45, 0.6)]
        view = look_at(eye, [0.0, 0.0, 0.0], up=(0.0, 1.0, 0.0))
        images.append(render(camera, view, [board], blur_px=0.6, noise=2.0, rng=rng))
    return images


def test_calibrate_recovers_the_focal_length(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.chdir(tmp_path)
    camera = CameraModel.pinhole(640, 480, 520.0)
    names = [
        str(write_image(Path(f"v{i}.png"), im)) for i, im in enumerate(_board_views(camera, 8))
    ]
    write_image(Path("blank.png"), np.full((480, 640, 3), 128, np.uint8))

    status = main(["calibrate", *names, "blank.png", "--chessboard", "7x5", "--square", "0.03",
                   "-o", "cal.yml"])  # fmt: skip

    out, err = capsys.readouterr()
    assert status == 0, err
    summary = json.loads(out)
    assert summary["views"] == 8 and summary["rejected"] == ["blank.png"]
    assert summary["rms_px"] < 0.3
    assert "blank.png: no 7x5 chessboard found" in err
    found = read_calibration("cal.yml")
    assert found.size == (640, 480)
    np.testing.assert_allclose(np.diag(found.matrix)[:2], [520.0, 520.0], rtol=0.01)
    np.testing.assert_allclose(found.matrix[:2, 2], [319.5, 239.5], atol=3.0)


def test_calibrate_with_too_few_boards(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.chdir(tmp_path)
    write_image(Path("blank.png"), np.full((480, 640, 3), 128, np.uint8))
    argv = ["calibrate", "blank.png", "--chessboard", "7x5", "--square", "0.03", "-o", "c.yml"]
    assert "found in 0 of 1 images; at least 3" in _fails(argv, capsys)
    bad = ["calibrate", "blank.png", "--chessboard", "7by5", "--square", "0.03", "-o", "c.yml"]
    assert "COLSxROWS" in _fails(bad, capsys)


def test_calibrate_with_a_charuco_board(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.chdir(tmp_path)
    camera = CameraModel.pinhole(640, 480, 520.0)
    spec = CharucoSpec(7, 5, 0.03, 0.022, "DICT_5X5_100")
    rng = np.random.default_rng(4)
    names = []
    for i in range(6):
        tilt = Rotation.from_euler("xyz", rng.uniform(-35, 35, 3), degrees=True).as_quat()
        board = charuco_plane(spec, np.concatenate(([0.0, 0.0, 0.0], tilt)))
        eye = [rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), rng.uniform(0.4, 0.5)]
        image = render(camera, look_at(eye, [0, 0, 0], up=(0, 1, 0)), [board], 4, 0.6, 2.0, rng)
        names.append(str(write_image(Path(f"c{i}.png"), image)))
    write_image(Path("blank.png"), np.full((480, 640, 3), 128, np.uint8))
    argv = ["calibrate", *names, "blank.png", "--charuco", "7x5", "--square", "0.03"]
    status = main([*argv, "--marker", "0.022", "--dictionary", "DICT_5X5_100", "-o", "cal.yml"])
    out, err = capsys.readouterr()
    assert status == 0, err
    summary = json.loads(out)
    assert summary["views"] == 6 and summary["rejected"] == ["blank.png"]
    assert "blank.png: no 7x5 ChArUco board found" in err
    found = read_calibration("cal.yml")
    np.testing.assert_allclose(np.diag(found.matrix)[:2], [520.0, 520.0], rtol=0.01)


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--charuco", "7x5"], "--charuco needs --marker M"),
        (["--charuco", "7x5", "--marker", "0.04"], "--charuco: the marker edge (0.04 m) must be"),
        (["--charuco", "7x5", "--marker", "0.02", "--dictionary", "DICT_X"], "unknown ArUco"),
        (["--chessboard", "7x5", "--marker", "0.02"], "--marker, --dictionary and --legacy"),
        (["--chessboard", "7x5", "--charuco", "7x5"], "not allowed with argument --chessboard"),
        ([], "one of the arguments --chessboard --charuco is required"),
    ],
)
def test_calibrate_board_options_are_checked(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    extra: list[str],
    message: str,
) -> None:
    monkeypatch.chdir(tmp_path)
    write_image(Path("blank.png"), np.full((480, 640, 3), 128, np.uint8))
    argv = ["calibrate", "blank.png", "--square", "0.03", "-o", "c.yml", *extra]
    assert message in _fails(argv, capsys)
