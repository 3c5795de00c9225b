"""The RAIL ``.mat`` loader, on small files written here in the benchmark's layout."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import scipy.io
from numpy.typing import NDArray

from shared.evaluation.rail import (
    DEFAULT_OBJECT_RADIUS,
    RailFormatError,
    continuous_quaternions,
    group_by_object,
    load_task,
    load_user_file,
    object_groups,
)

Array = NDArray[np.float64]

OBJECT_A = np.array([0.70, -0.03, 0.02, 0.0, 0.0, -0.6730, 0.7396])
OBJECT_B = np.array([0.62, 0.45, 0.02, 0.0, 0.0, -0.6750, 0.7378])


def recording(n: int, obj: Array, obj_rows: int | None = None) -> dict[str, Array]:
    """One demonstration's fields: a reach from above towards ``obj``, tool pointing down."""
    t = np.linspace(0.0, 0.01 * (n - 1), n)
    s = np.linspace(0.0, 1.0, n)[:, None]
    start = np.array([0.5, -0.27, 0.46])
    pos = start + s * (obj[:3] + np.array([0.0, 0.0, 0.02]) - start)
    angle = 0.3 * s[:, 0]
    # A top-down tool (x-axis half turn) yawing slowly: q = [cos(a/2), sin(a/2), 0, 0] (xyzw).
    q = np.stack((np.cos(angle / 2), np.sin(angle / 2), np.zeros(n), np.zeros(n)), axis=1)
    rows = n if obj_rows is None else obj_rows
    return {
        "time": t[:, None],  # MATLAB column vector, as in the benchmark files
        "pos": np.concatenate((pos, q), axis=1),
        "obj": np.tile(obj, (rows, 1)),
    }


def _without(demo: dict[str, Array], name: str) -> dict[str, Array]:
    return {k: v for k, v in demo.items() if k != name}


def write_mat(path: Path, demos: list[dict[str, Any]], variable: str = "datasetRaw") -> Path:
    """Write ``demos`` as a MATLAB struct array (one element per demonstration), like RAIL."""
    fields = sorted({name for demo in demos for name in demo}, key=["time", "pos", "obj"].index)
    struct = np.zeros((len(demos), 1), dtype=[(name, object) for name in fields])
    for k, demo in enumerate(demos):
        for name, value in demo.items():
            struct[k, 0][name] = value
    path.parent.mkdir(parents=True, exist_ok=True)
    scipy.io.savemat(path, {variable: struct})
    return path


def test_loads_demonstrations_with_the_object_reference(tmp_path: Path) -> None:
    demos = [recording(40, OBJECT_A), recording(55, OBJECT_B), recording(47, OBJECT_A)]
    path = write_mat(tmp_path / "REACHING" / "3.mat", demos)
    loaded = load_user_file(path)

    assert [d.name for d in loaded] == ["REACHING/u3/d1", "REACHING/u3/d2", "REACHING/u3/d3"]
    assert [d.user for d in loaded] == [3, 3, 3]
    assert [d.index for d in loaded] == [1, 2, 3]
    assert [d.group for d in loaded] == [0, 1, 0]
    for demo, raw in zip(loaded, demos, strict=True):
        dem = demo.demonstration
        assert dem.n == raw["pos"].shape[0]
        np.testing.assert_allclose(dem.times, raw["time"][:, 0])
        np.testing.assert_allclose(dem.poses, raw["pos"], atol=1e-15)
        assert [r.id for r in dem.references] == ["object"]
        obj = dem.reference("object")
        assert obj.radius == DEFAULT_OBJECT_RADIUS
        np.testing.assert_allclose(obj.pose[:3], raw["obj"][0, :3])
        np.testing.assert_allclose(np.linalg.norm(obj.pose[3:]), 1.0, atol=1e-15)
        assert demo.sign_flips == 0
        assert demo.repeats == 0
        assert demo.source == path


def test_object_radius_and_names_can_be_overridden(tmp_path: Path) -> None:
    path = write_mat(tmp_path / "x.mat", [recording(10, OBJECT_A)])
    (demo,) = load_user_file(path, task="PUSHING", user=7, object_radius=0.08)
    assert demo.name == "PUSHING/u7/d1"
    assert demo.demonstration.reference("object").radius == 0.08


def test_object_stream_may_have_its_own_length(tmp_path: Path) -> None:
    # In the public files ``obj`` has N ± 1 or N/10 rows; the object is constant, so that is fine.
    path = write_mat(
        tmp_path / "T" / "1.mat", [recording(30, OBJECT_A, 29), recording(30, OBJECT_B, 3)]
    )
    loaded = load_user_file(path)
    assert [d.demonstration.n for d in loaded] == [30, 30]
    assert [d.group for d in loaded] == [0, 1]


def test_quaternions_are_normalised_and_made_sign_continuous(tmp_path: Path) -> None:
    demo = recording(20, OBJECT_A)
    pos = demo["pos"].copy()
    pos[:, 3:] *= 1.004  # rounding in the file: not unit, but close
    pos[8:13, 3:] *= -1.0  # the stream flips to −q and back
    demo["pos"] = pos
    (loaded,) = load_user_file(write_mat(tmp_path / "T" / "1.mat", [demo]))
    q = loaded.demonstration.poses[:, 3:]
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-15)
    assert np.all(np.sum(q[1:] * q[:-1], axis=1) > 0.0)
    assert loaded.sign_flips == 2
    # The same rotations as in the file (up to the sign, which carries no information).
    expected = recording(20, OBJECT_A)["pos"][:, 3:]
    np.testing.assert_allclose(q, expected, atol=1e-12)


def test_continuous_quaternions_keeps_the_first_sign() -> None:
    q = np.array([[0.0, 0.0, 0.0, -1.0], [0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.1, -0.995]])
    fixed, flips = continuous_quaternions(q)
    np.testing.assert_array_equal(fixed[:, 3], [-1.0, -1.0, -0.995])
    assert flips == 2  # two sign jumps in the input, though only the middle sample changed


def test_repeated_samples_are_counted_and_optionally_dropped(tmp_path: Path) -> None:
    demo = recording(12, OBJECT_A)
    keep = [0, 0, 1, 2, 2, 2, 3, 4, 5, 6, 7, 7]  # the pose stream is slower than the clock
    demo["pos"] = demo["pos"][keep]
    path = write_mat(tmp_path / "T" / "1.mat", [demo])
    (raw,) = load_user_file(path)
    (dropped,) = load_user_file(path, drop_repeats=True)
    assert raw.repeats == dropped.repeats == 4
    assert raw.demonstration.n == 12
    assert dropped.demonstration.n == 8
    np.testing.assert_allclose(
        dropped.demonstration.times, demo["time"][[0, 2, 3, 6, 7, 8, 9, 10], 0]
    )


def test_load_task_reads_users_in_numerical_order_and_groups_across_them(tmp_path: Path) -> None:
    near_a = OBJECT_A + np.array([0.004, -0.003, 0.0, 0, 0, 0, 0])  # re-placed, same position
    write_mat(tmp_path / "T" / "10.mat", [recording(15, OBJECT_B), recording(15, near_a)])
    write_mat(tmp_path / "T" / "2.mat", [recording(15, OBJECT_A), recording(15, OBJECT_B)])
    loaded = load_task(tmp_path, "T")
    assert [d.name for d in loaded] == ["T/u2/d1", "T/u2/d2", "T/u10/d1", "T/u10/d2"]
    assert [d.group for d in loaded] == [0, 1, 1, 0]
    groups = object_groups(loaded)
    assert sorted(groups) == [0, 1]
    assert [d.name for d in groups[1]] == ["T/u2/d2", "T/u10/d1"]


def test_load_task_without_files_says_where_it_looked(tmp_path: Path) -> None:
    (tmp_path / "EMPTY").mkdir()
    with pytest.raises(FileNotFoundError, match="EMPTY"):
        load_task(tmp_path, "EMPTY")


def test_group_by_object_uses_the_threshold() -> None:
    pts = [[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [0.01, 0.0, 0.0], [0.5, 0.015, 0.0], [0.0, 0.03, 0.0]]
    assert group_by_object(pts) == [0, 1, 0, 1, 2]
    assert group_by_object(pts, threshold=0.05) == [0, 1, 0, 1, 0]


def _with(demo: dict[str, Array], name: str, value: Array) -> dict[str, Array]:
    return {**demo, name: value}


GOOD = recording(20, OBJECT_A)
BAD_QUAT = GOOD["pos"].copy()
BAD_QUAT[5, 3:] *= 0.5
NAN_POS = GOOD["pos"].copy()
NAN_POS[3, 0] = np.nan
BACKWARDS = GOOD["time"].copy()
BACKWARDS[7] = 0.0
MOVING_OBJECT = GOOD["obj"].copy()
MOVING_OBJECT[10:, 0] += 0.05


@pytest.mark.parametrize(
    ("demo", "where", "what"),
    [
        (_with(GOOD, "obj", np.zeros((0, 0))), r"datasetRaw\[1\]\.obj", "shape"),
        (_with(GOOD, "pos", GOOD["pos"][:, :6]), r"datasetRaw\[1\]\.pos", "shape"),
        (_with(GOOD, "pos", GOOD["pos"][:-2]), r"datasetRaw\[1\]\.pos", "shape"),
        (_with(GOOD, "pos", BAD_QUAT), r"datasetRaw\[1\]\.pos", "length 0.5"),
        (_with(GOOD, "pos", NAN_POS), r"datasetRaw\[1\]\.pos", "NaN"),
        (_with(GOOD, "time", BACKWARDS), r"datasetRaw\[1\]\.time", "back in time"),
        (_with(GOOD, "time", GOOD["time"][:1]), r"datasetRaw\[1\]\.time", "at least 2"),
        (_with(GOOD, "obj", MOVING_OBJECT), r"datasetRaw\[1\]\.obj", "constant"),
        (_with(GOOD, "obj", np.zeros((20, 7))), r"datasetRaw\[1\]\.obj", "length 0"),
    ],
)
def test_malformed_demonstration_names_file_and_field(
    tmp_path: Path, demo: dict[str, Array], where: str, what: str
) -> None:
    path = write_mat(tmp_path / "T" / "4.mat", [GOOD, demo])  # the second one is broken
    with pytest.raises(RailFormatError, match=rf"4\.mat: {where}: .*{what}"):
        load_user_file(path)


def test_missing_field_is_a_format_error(tmp_path: Path) -> None:
    # A MATLAB struct array has one set of fields for all its elements.
    path = write_mat(tmp_path / "T" / "1.mat", [_without(GOOD, "obj")])
    with pytest.raises(RailFormatError, match=r"1\.mat: datasetRaw\[0\]\.obj: field missing"):
        load_user_file(path)


def test_missing_variable_is_a_format_error(tmp_path: Path) -> None:
    path = write_mat(tmp_path / "T" / "1.mat", [GOOD], variable="dataset")
    with pytest.raises(RailFormatError, match=r"1\.mat: datasetRaw: variable missing.*dataset"):
        load_user_file(path)


def test_a_file_that_is_not_matlab_is_a_format_error(tmp_path: Path) -> None:
    path = tmp_path / "T" / "1.mat"
    path.parent.mkdir()
    path.write_bytes(b"this is not a MATLAB file at all, just some text" * 4)
    with pytest.raises(RailFormatError, match=r"1\.mat: file:"):
        load_user_file(path)


def test_a_file_named_other_than_a_user_number_needs_the_user(tmp_path: Path) -> None:
    path = write_mat(tmp_path / "T" / "alice.mat", [GOOD])
    with pytest.raises(RailFormatError, match="user number"):
        load_user_file(path)
    assert load_user_file(path, user=1)[0].name == "T/u1/d1"
