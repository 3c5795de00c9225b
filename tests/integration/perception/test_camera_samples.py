"""The sample camera inputs the README uses (shared/examples/camera/): ``pbd perceive`` finds the
objects of the simulated world where deploy/perception/world.yml puts them, ``pbd calibrate``
recovers the sample camera's focal length, and regenerating the samples gives the same files."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from shared.cli.main import main
from shared.examples import make_camera_examples
from shared.perception.camera import read_calibration

REPO = Path(__file__).resolve().parents[3]
SAMPLES = REPO / "shared" / "examples" / "camera"
DEPLOY = REPO / "deploy" / "perception"


def test_perceive_finds_the_world_objects_in_the_sample_image(
    capsys: pytest.CaptureFixture[str],
) -> None:
    argv = ["perceive", str(SAMPLES / "table.png"), "--camera", str(DEPLOY / "camera.yml"),
            "--markers", str(DEPLOY / "markers.yml"),
            "--extrinsics", str(DEPLOY / "extrinsics.yml")]  # fmt: skip
    assert main(argv) == 0
    found = {r["id"]: r["pose"] for r in json.loads(capsys.readouterr().out)["references"]}
    world = yaml.safe_load((DEPLOY / "world.yml").read_text())["references"]
    assert set(found) == set(world) == {"cup", "tray", "box"}
    for ref_id, pose in world.items():
        assert np.linalg.norm(np.subtract(found[ref_id][:3], pose[:3])) < 0.002, ref_id


def test_calibrate_recovers_the_sample_camera(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    views = sorted(str(p) for p in (SAMPLES / "chessboard").glob("*.png"))
    out = tmp_path / "calib.yml"
    argv = ["calibrate", *views, "--chessboard", "9x6", "--square", "0.025", "-o", str(out)]
    assert main(argv) == 0
    assert json.loads(capsys.readouterr().out)["views"] == len(views) == 8
    focal = read_calibration(out).matrix[0, 0]
    assert focal == pytest.approx(make_camera_examples.BOARD_CAMERA.matrix[0, 0], rel=0.01)


def test_the_samples_are_what_the_generator_writes(tmp_path: Path) -> None:
    for path in make_camera_examples.write_all(tmp_path):
        shipped = SAMPLES / path.relative_to(tmp_path)
        a = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
        b = cv2.imread(str(shipped), cv2.IMREAD_GRAYSCALE)
        assert a is not None and b is not None and np.array_equal(a, b), shipped
