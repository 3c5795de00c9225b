"""CSV import: a trajectory table plus a references file."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from formats_docs import reference, scene_doc, write_json

from shared.formats import FormatError, read_csv_demonstration, read_references

HEADER = "t,x,y,z,qx,qy,qz,qw"


def _refs(tmp_path: Path) -> Path:
    return write_json(
        tmp_path / "refs.json", {"references": [reference("cup", 0.45), reference("tray", 0.6)]}
    )


def _csv(tmp_path: Path, text: str, name: str = "traj.csv") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_reads_a_trajectory_with_gripper_gaps(tmp_path: Path) -> None:
    text = (
        f"{HEADER},gripper\n"
        "0.0,0.4,0.0,0.3,1,0,0,0,0.0\n"
        "0.02,0.41,0.0,0.30000000000000004,1,0,0,0,\n"
        "0.04,0.42,0.0,0.3,1,0,0,0,1.0\n"
        "\n"
    )
    demo = read_csv_demonstration(_csv(tmp_path, text), _refs(tmp_path))
    assert demo.name == "traj"
    assert demo.n == 3
    assert np.array_equal(demo.times, [0.0, 0.02, 0.04])
    assert demo.poses[1, 2] == 0.30000000000000004
    assert np.array_equal(demo.poses[:, 3:], [[1.0, 0.0, 0.0, 0.0]] * 3)
    assert demo.gripper is not None
    assert demo.gripper[0] == 0.0
    assert math.isnan(demo.gripper[1])
    assert demo.gripper[2] == 1.0
    assert [r.id for r in demo.references] == ["cup", "tray"]


def test_columns_in_any_order_without_gripper_and_with_bom(tmp_path: Path) -> None:
    text = "\ufeffqw, qx,qy,qz,x,y,z,t\n0,1,0,0,0.4,0.1,0.3,0.5\n0,1,0,0,0.5,0.1,0.3,0.6\n"
    demo = read_csv_demonstration(_csv(tmp_path, text), _refs(tmp_path), name="moved")
    assert demo.name == "moved"
    assert demo.gripper is None
    assert np.array_equal(demo.poses[0], [0.4, 0.1, 0.3, 1.0, 0.0, 0.0, 0.0])
    assert np.array_equal(demo.times, [0.5, 0.6])


GOOD_ROW = "0.0,0.4,0.0,0.3,1,0,0,0"
CASES = [
    ("empty", "", "line 1: empty file"),
    ("unknown column", f"{HEADER},force\n", "line 1: unknown column 'force'"),
    ("missing column", "t,x,y,z,qx,qy,qz\n", "line 1: missing column 'qw'"),
    ("repeated column", f"{HEADER},t\n", "line 1: column 't' appears twice"),
    ("short row", f"{HEADER}\n{GOOD_ROW}\n0.1,0.4\n", "line 3: 2 values for 8 columns"),
    ("not a number", f"{HEADER}\n{GOOD_ROW}\n0.1,0.4,0,0.3,abc,0,0,0\n", "line 3, qx: 'abc' is"),
    ("nan cell", f"{HEADER}\n{GOOD_ROW}\n0.1,nan,0,0.3,1,0,0,0\n", "line 3, x: 'nan' is not a"),
    ("empty cell", f"{HEADER}\n{GOOD_ROW}\n,0.4,0,0.3,1,0,0,0\n", "line 3, t: empty"),
    ("one row", f"{HEADER}\n{GOOD_ROW}\n", "rows: needs at least 2 samples, has 1"),
    (
        "bad quaternion",
        f"{HEADER}\n{GOOD_ROW}\n0.1,0.4,0,0.3,1.5,0,0,0\n",
        "line 3, qx..qw: quaternion length 1.5 is not 1",
    ),
    ("time goes back", f"{HEADER}\n0.5,0.4,0,0.3,1,0,0,0\n{GOOD_ROW}\n", "line 3, t: 0.0 s is"),
    (
        "bad gripper",
        f"{HEADER},gripper\n{GOOD_ROW},0\n{GOOD_ROW},shut\n",
        "line 3, gripper: 'shut' is not a number",
    ),
]


@pytest.mark.parametrize(("label", "text", "expected"), CASES, ids=[c[0] for c in CASES])
def test_bad_csv(tmp_path: Path, label: str, text: str, expected: str) -> None:
    path = _csv(tmp_path, text)
    with pytest.raises(FormatError) as info:
        read_csv_demonstration(path, _refs(tmp_path))
    assert str(info.value).startswith(f"{path}: {expected}"), str(info.value)


def test_references_file_errors(tmp_path: Path) -> None:
    csv_path = _csv(tmp_path, f"{HEADER}\n{GOOD_ROW}\n{GOOD_ROW}\n")
    scene = write_json(tmp_path / "scene.json", scene_doc())
    with pytest.raises(FormatError) as info:
        read_csv_demonstration(csv_path, scene)
    assert str(info.value).startswith(f"{scene}: format: a references file has no format tag")

    bad = write_json(tmp_path / "refs.json", {"references": [{"id": "cup", "pose": [0.0] * 7}]})
    with pytest.raises(FormatError) as info:
        read_references(bad)
    assert str(info.value).startswith(f"{bad}: references[0].pose: quaternion length 0 is not 1")

    with pytest.raises(FormatError, match="file: no such file"):
        read_csv_demonstration(tmp_path / "missing.csv", _refs(tmp_path))


def test_references_file_round_trip(tmp_path: Path) -> None:
    refs = read_references(_refs(tmp_path))
    assert [r.id for r in refs] == ["cup", "tray"]
    assert refs[0].radius == 0.05
    doc = json.loads((tmp_path / "refs.json").read_text(encoding="utf-8"))
    assert refs[0].pose.tolist() == doc["references"][0]["pose"]
