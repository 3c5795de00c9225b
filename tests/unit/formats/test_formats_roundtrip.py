"""Writing and reading back gives bit-identical numbers, gripper values, extras and stats."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from formats_docs import demo_doc, scene_doc, write_json

from shared.engine.model import (
    AdaptationResult,
    AdaptationStats,
    Demonstration,
    Reference,
    Scene,
    check_pose,
)
from shared.formats import (
    DEMONSTRATION_FORMAT,
    demonstration_to_json,
    dumps_demonstration,
    dumps_result,
    dumps_scene,
    loads_demonstration,
    loads_result,
    loads_scene,
    read_demonstration,
    read_result,
    read_scene,
    write_demonstration,
    write_result,
    write_scene,
)


def _awkward_demo(n: int = 40, seed: int = 7) -> Demonstration:
    """Floats with long decimal expansions, random quaternions, a gripper with gaps, extras."""
    rng = np.random.default_rng(seed)
    quats = rng.normal(size=(n, 4))
    quats /= np.linalg.norm(quats, axis=1, keepdims=True)
    positions = rng.uniform(-0.7, 0.7, size=(n, 3))
    positions[0] = [0.1 + 0.2, 1.0 / 3.0, 5e-324]  # 0.30000000000000004, a denormal
    gripper = rng.uniform(0.0, 1.0, size=n)
    gripper[::3] = np.nan  # samples without a gripper value
    extras: list[dict[str, Any]] = [{} for _ in range(n)]
    extras[1] = {"force": [0.1, 2.5e-7, -3.0], "label": "grasp ü", "count": 3, "ok": True}
    extras[2] = {"nested": {"a": [1, 1.0, None]}, "note": None}
    return Demonstration(
        name="awkward",
        times=np.cumsum(rng.uniform(0.0, 0.05, size=n)),
        poses=np.concatenate((positions, quats), axis=1),
        references=(
            Reference("cup", np.array([0.45, -0.1, 0.05, 0.0, 0.0, 0.6, 0.8]), 0.045),
            Reference("tray", np.array([1 / 7, 0.2, 0.01, 0.0, 0.0, 0.0, 1.0]), 0.06),
        ),
        gripper=gripper,
        extras=tuple(extras),
    )


def _assert_same_demo(a: Demonstration, b: Demonstration) -> None:
    assert a.name == b.name
    assert np.array_equal(a.times, b.times)
    assert np.array_equal(a.poses, b.poses)
    assert (a.gripper is None) == (b.gripper is None)
    if a.gripper is not None and b.gripper is not None:
        assert np.array_equal(a.gripper, b.gripper, equal_nan=True)
    assert [dict(e) for e in a.extras] == [dict(e) for e in b.extras]
    assert [r.id for r in a.references] == [r.id for r in b.references]
    for ra, rb in zip(a.references, b.references, strict=True):
        assert np.array_equal(ra.pose, rb.pose)
        assert ra.radius == rb.radius


def test_demonstration_round_trips_bit_for_bit(tmp_path: Path) -> None:
    demo = _awkward_demo()
    path = tmp_path / "demo.json"
    write_demonstration(demo, path)
    first = read_demonstration(path)
    # Positions, times, gripper, radii and extras are exactly what was written.
    assert np.array_equal(first.times, demo.times)
    assert np.array_equal(first.poses[:, :3], demo.poses[:, :3])
    assert first.poses[0, 0] == 0.1 + 0.2
    assert first.poses[0, 2] == 5e-324
    assert demo.gripper is not None
    assert first.gripper is not None
    assert np.array_equal(first.gripper, demo.gripper, equal_nan=True)
    # Unit quaternions too, bit for bit, and so every further write and read.
    assert np.array_equal(first.poses[:, 3:], demo.poses[:, 3:])
    write_demonstration(first, path)
    second = read_demonstration(path)
    _assert_same_demo(first, second)
    assert dumps_demonstration(second) == path.read_text(encoding="utf-8")


def test_text_round_trip_is_identical() -> None:
    text = dumps_demonstration(_awkward_demo(seed=11))
    assert dumps_demonstration(loads_demonstration(text)) == text


def test_gripper_gaps_are_left_out_and_read_as_nan() -> None:
    doc = demonstration_to_json(_awkward_demo())
    assert "gripper" not in doc["samples"][0]
    assert "gripper" in doc["samples"][1]
    demo = loads_demonstration(json.dumps(doc))
    assert demo.gripper is not None
    assert math.isnan(demo.gripper[0])
    assert not math.isnan(demo.gripper[1])


def test_no_gripper_at_all_reads_as_none_and_writes_no_field() -> None:
    doc = demo_doc()
    for sample in doc["samples"]:
        del sample["gripper"]
    demo = loads_demonstration(json.dumps(doc))
    assert demo.gripper is None
    assert all("gripper" not in s for s in demonstration_to_json(demo)["samples"])


def test_extra_fields_keep_their_values_types_and_order() -> None:
    doc = demo_doc()
    doc["samples"][1]["wrench"] = [1, 2.0, -0.0]
    doc["samples"][1]["phase"] = "grasp"
    doc["samples"][2]["meta"] = {"b": None, "a": [True, "x"]}
    text = json.dumps(doc)
    demo = loads_demonstration(text)
    assert dict(demo.extras[1]) == {"wrench": [1, 2.0, -0.0], "phase": "grasp"}
    assert list(demo.extras[1]) == ["wrench", "phase"]
    again = demonstration_to_json(demo)["samples"]
    assert again[1]["wrench"] == [1, 2.0, -0.0]
    assert type(again[1]["wrench"][0]) is int  # an integer stays an integer
    assert math.copysign(1.0, again[1]["wrench"][2]) == -1.0  # and -0.0 stays negative
    assert again[2]["meta"] == {"b": None, "a": [True, "x"]}
    assert again[0] == {"t": 0.0, "pose": [0.4, 0.0, 0.3, 1.0, 0.0, 0.0, 0.0], "gripper": 0.0}


def test_scene_round_trips_with_and_without_optional_parts(tmp_path: Path) -> None:
    path = write_json(tmp_path / "scene.json", scene_doc())
    scene = read_scene(path)
    assert list(scene.references) == ["cup", "tray"]
    assert scene.robot_start is not None
    assert [o.id for o in scene.obstacles] == ["vase"]
    write_scene(scene, path)
    again = read_scene(path)
    assert again.robot_start is not None
    assert np.array_equal(again.robot_start, scene.robot_start)
    assert np.array_equal(again.obstacles[0].pose, scene.obstacles[0].pose)
    assert np.array_equal(again.references["cup"].pose, scene.references["cup"].pose)
    assert path.read_text(encoding="utf-8") == dumps_scene(again)

    bare = loads_scene(json.dumps({"format": "pbd.scene/1", "references": []}))
    assert bare.robot_start is None
    assert json.loads(dumps_scene(bare)) == {"format": "pbd.scene/1", "references": []}


def _result(min_clearance: float | None) -> AdaptationResult:
    stats = AdaptationStats(
        iterations=1234,
        converged=False,
        energy=1.0 / 3.0 * 1e-13,
        residual=2.0e-8 + 1e-24,
        seconds=0.1 + 0.7,
        min_clearance=min_clearance,
    )
    return AdaptationResult(_awkward_demo(n=6), stats)


@pytest.mark.parametrize("min_clearance", [None, -0.012345678901234567, 0.3])
def test_result_stats_round_trip(tmp_path: Path, min_clearance: float | None) -> None:
    result = _result(min_clearance)
    path = tmp_path / "result.json"
    write_result(result, path)
    doc = json.loads(path.read_text(encoding="utf-8"))
    assert doc["format"] == DEMONSTRATION_FORMAT
    assert doc["stats"]["min_clearance"] == min_clearance
    again = read_result(path)
    assert again.stats == result.stats
    assert again.demonstration.n == 6
    # A result is a demonstration document: it can be adapted again.
    assert read_demonstration(path).n == 6


def test_non_finite_stats_are_written_as_null() -> None:
    result = AdaptationResult(
        _awkward_demo(n=3), AdaptationStats(10, False, math.inf, math.nan, 1.0, None)
    )
    text = dumps_result(result)
    assert json.loads(text)["stats"]["energy"] is None
    again = loads_result(text)
    assert math.isnan(again.stats.energy)
    assert math.isnan(again.stats.residual)


def test_unit_quaternions_pass_the_pose_check_bit_for_bit() -> None:
    rng = np.random.default_rng(0)
    poses = rng.normal(size=(20000, 7))
    poses[:, 3:] /= np.linalg.norm(poses[:, 3:], axis=1, keepdims=True)
    assert np.array_equal(check_pose(poses, "x"), poses)
    rounded = poses.round(4)  # a file that rounded its digits is renormalised
    checked = check_pose(rounded, "x")
    np.testing.assert_allclose(np.linalg.norm(checked[:, 3:], axis=1), 1.0, atol=1e-15)


def test_writer_output_is_strict_json_one_sample_per_line() -> None:
    text = dumps_demonstration(_awkward_demo(n=10))
    assert "NaN" not in text
    assert "Infinity" not in text
    assert text.endswith("}\n")
    lines = text.splitlines()
    assert sum(line.lstrip().startswith('{"t": ') for line in lines) == 10
    json.loads(text)


def test_scene_built_in_memory_round_trips() -> None:
    scene = Scene.of(
        [Reference("cup", np.array([0.5, 0.1, 0.05, 0.0, 0.0, 0.3, 0.9539392014169457]), 0.05)],
        robot_start=np.array([0.3, 0.0, 0.4, 1.0, 0.0, 0.0, 0.0]),
        obstacles=[Reference("box", np.array([0.2, 0.2, 0.1, 0.0, 0.0, 0.0, 1.0]), 0.1)],
    )
    once = loads_scene(dumps_scene(scene))
    twice = loads_scene(dumps_scene(once))
    assert np.array_equal(once.references["cup"].pose, twice.references["cup"].pose)
    assert once.obstacles[0].radius == 0.1
