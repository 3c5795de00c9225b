"""Configuration files: calibration YAML, marker map, extrinsics — and what bad ones say."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from perception_fixtures import CAMERA, write_camera

from shared.perception.camera import CameraModel, read_calibration, write_calibration
from shared.perception.errors import PerceptionError
from shared.perception.extrinsics import parse_extrinsics
from shared.perception.markermap import UP, read_reference_map


def test_calibration_round_trips(tmp_path: Path) -> None:
    camera = CameraModel(
        np.array([[910.5, 0.0, 641.2], [0.0, 912.0, 359.1], [0.0, 0.0, 1.0]]),
        np.array([0.1, -0.25, 0.001, -0.002, 0.05]),
        1280,
        720,
    )
    write_calibration(tmp_path / "cam.yml", camera, rms_px=0.31)
    back = read_calibration(tmp_path / "cam.yml")
    np.testing.assert_array_equal(back.matrix, camera.matrix)
    np.testing.assert_array_equal(back.distortion, camera.distortion)
    assert back.size == (1280, 720)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("%YAML:1.0\ncamera_matrix: [1, 2\n  oops: {\n", "line 3: Missing , between the elements"),
        ("%YAML:1.0\nimage_width: 1280\n", "camera_matrix: missing"),
        ("%YAML:1.0\ncamera_matrix: 5\n", "camera_matrix: is not an OpenCV matrix"),
        ("", "file: not a readable OpenCV YAML/XML file"),
    ],
)
def test_bad_calibration_files_say_what_is_wrong(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "cam.yml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(PerceptionError) as info:
        read_calibration(path)
    assert str(info.value).startswith(f"{path}: {message}")


def test_missing_size_in_calibration(tmp_path: Path) -> None:
    path = write_camera(tmp_path / "cam.yml")
    text = path.read_text(encoding="utf-8").replace("image_height: 720\n", "")
    path.write_text(text, encoding="utf-8")
    with pytest.raises(PerceptionError, match="image_height: missing"):
        read_calibration(path)


def _map(tmp_path: Path, doc: Any) -> Path:
    path = tmp_path / "map.yml"
    path.write_text(yaml.safe_dump(doc), encoding="utf-8")
    return path


def test_marker_map_reads_all_fields(tmp_path: Path) -> None:
    doc = {
        "markers": [
            {"marker": 3, "reference": "cup", "size": 0.05, "radius": 0.04},
            {"marker": 4, "reference": "box", "size": 0.04, "radius": 0.1,
             "offset": [0, 0, -0.05, 0, 0, 0, 1], "normal": "camera"},
            {"marker": 5, "reference": "box", "size": 0.04, "radius": 0.1, "normal": [1, 0, 0]},
        ]
    }  # fmt: skip
    ref_map = read_reference_map(_map(tmp_path, doc))
    assert ref_map.dictionary == "DICT_4X4_50"
    assert ref_map.reference_ids == ["cup", "box"]
    assert ref_map.markers[3].normal == UP
    assert ref_map.markers[4].normal is None
    assert ref_map.markers[5].normal == (1.0, 0.0, 0.0)
    np.testing.assert_allclose(ref_map.markers[4].offset, [0, 0, -0.05, 0, 0, 0, 1])
    assert ref_map.spec(7) is None


GOOD = {"marker": 3, "reference": "cup", "size": 0.05, "radius": 0.04}


@pytest.mark.parametrize(
    ("doc", "message"),
    [
        ({"markers": [{**GOOD, "size": 0}]}, "markers[0].size: must be > 0 m"),
        ({"markers": [{**GOOD, "size": "big"}]}, "markers[0].size: must be a number"),
        ({"markers": [GOOD, GOOD]}, "markers[1].marker: id 3 is listed twice"),
        ({"markers": [{**GOOD, "colour": 1}]}, "markers[0].colour: unknown key"),
        ({"markers": [{**GOOD, "marker": 50}]}, "markers[0].marker: DICT_4X4_50 has ids 0 to 49"),
        (
            {"markers": [{**GOOD, "offset": [0, 0, 0, 0, 0, 0, 2]}]},
            "markers[0].offset: quaternion length 2",
        ),
        ({"markers": [GOOD, {**GOOD, "marker": 4, "radius": 1}]}, "markers[1].radius"),
        ({"dictionary": "DICT_9X9", "markers": []}, "dictionary: unknown ArUco dictionary"),
        ({"marker": []}, "markers: missing"),
    ],
)
def test_bad_marker_maps_name_the_field(tmp_path: Path, doc: Any, message: str) -> None:
    path = _map(tmp_path, doc)
    with pytest.raises(PerceptionError) as info:
        read_reference_map(path)
    assert str(info.value).startswith(f"{path}: {message}")


def test_malformed_yaml_map_names_the_line(tmp_path: Path) -> None:
    path = tmp_path / "map.yml"
    path.write_text("markers:\n  - marker: 3\n    size: [0.05\n", encoding="utf-8")
    with pytest.raises(PerceptionError, match=r"map.yml: line \d+: not valid YAML"):
        read_reference_map(path)


def test_extrinsics_from_text_and_files(tmp_path: Path) -> None:
    expected = [0.1, 0.2, 0.9, 1.0, 0.0, 0.0, 0.0]
    np.testing.assert_allclose(parse_extrinsics("0.1, 0.2, 0.9, 1, 0, 0, 0"), expected)
    np.testing.assert_allclose(parse_extrinsics("0.1 0.2 0.9 1 0 0 0"), expected)
    (tmp_path / "cam.yml").write_text(yaml.safe_dump({"pose": expected}), encoding="utf-8")
    np.testing.assert_allclose(parse_extrinsics(str(tmp_path / "cam.yml")), expected)
    (tmp_path / "cam.json").write_text(str(expected), encoding="utf-8")
    np.testing.assert_allclose(parse_extrinsics(str(tmp_path / "cam.json")), expected)
    np.testing.assert_allclose(parse_extrinsics(None), [0, 0, 0, 0, 0, 0, 1])


@pytest.mark.parametrize(
    ("argument", "message"),
    [
        ("0.1,0.2,0.9", "--extrinsics: a pose is 7 numbers"),
        ("0,0,0,0,0,0,3", "--extrinsics: quaternion length 3"),
        ("nowhere.yml", "nowhere.yml: file: no such file"),
    ],
)
def test_bad_extrinsics(argument: str, message: str) -> None:
    with pytest.raises(PerceptionError) as info:
        parse_extrinsics(argument)
    assert str(info.value).startswith(message)


def test_camera_model_refuses_nonsense() -> None:
    with pytest.raises(ValueError, match="focal"):
        CameraModel(np.diag([0.0, 900.0, 1.0]), np.zeros(5), 1280, 720)
    assert CAMERA.matrix[0, 2] == pytest.approx(639.5)
