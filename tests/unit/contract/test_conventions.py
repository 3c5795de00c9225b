"""One pose rule and one error hierarchy: every package agrees at the border, every error is a
PbdError, and no package's error derives from another package's."""

from __future__ import annotations

import ast
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from services.demostore.store import StoreError
from services.perception.simworld import UnknownObject
from services.robot.recorder import TeachError
from shared import conventions
from shared.contract import DecodeError, InvalidMessage
from shared.contract.fields import poses
from shared.conventions import QUAT_NORM_TOLERANCE, PoseError, check_pose
from shared.engine.errors import EngineError, InvalidScene
from shared.engine.model import Reference
from shared.errors import PbdError
from shared.evaluation.rail import RailFormatError
from shared.formats import FormatError
from shared.formats.values import Node
from shared.perception.errors import PerceptionError
from shared.perception.extrinsics import pose_value
from shared.robot.errors import InvalidTrajectory, RobotError

ROOT = Path(__file__).resolve().parents[3]


def with_length(length: float) -> list[float]:
    """A pose whose quaternion has ``length``."""
    return [0.1, 0.2, 0.3, 0.0, 0.0, 0.0, length]


def accepts(check: Any, pose: list[float]) -> bool:
    try:
        check(pose)
    except PbdError:
        return False
    return True


#: The four places that read a pose, each through the conventions.
READERS = {
    "engine model": lambda p: Reference("cup", np.array(p), 0.05),
    "message field": lambda p: poses(np.array(p), "pose", rows=False),
    "file format": lambda p: Node(p, "scene.json", "pose").pose(),
    "extrinsics": lambda p: pose_value(p, "extrinsics.yml", "pose"),
}


@pytest.mark.parametrize("name", READERS)
def test_every_reader_agrees_at_the_tolerance(name: str) -> None:
    read = READERS[name]
    assert accepts(read, with_length(1.0 + 0.9 * QUAT_NORM_TOLERANCE))
    assert accepts(read, with_length(1.0 - 0.9 * QUAT_NORM_TOLERANCE))
    assert not accepts(read, with_length(1.0 + 1.1 * QUAT_NORM_TOLERANCE))
    assert not accepts(read, with_length(0.5))


def test_renormalisation_keeps_unit_quaternions_bit_for_bit() -> None:
    exact = np.array([[0.0, 0.0, 0.0, 0.0, 0.0, 0.6, 0.8]])
    assert np.array_equal(check_pose(exact, "x"), exact)
    rounded = check_pose(np.array(with_length(1.0005)), "x")
    assert np.linalg.norm(rounded[3:]) == pytest.approx(1.0, abs=1e-15)


def test_the_error_type_is_the_callers_and_the_message_is_unchanged() -> None:
    with pytest.raises(PoseError, match=r"^IK target: quaternion length 2 is not 1 \(at index 0\)"):
        check_pose(with_length(2.0), "IK target")
    with pytest.raises(InvalidScene, match="reference 'cup': quaternion length 2 is not 1"):
        Reference("cup", np.array(with_length(2.0)), 0.05)


def test_extrinsics_raise_perception_errors_not_engine_errors() -> None:
    with pytest.raises(PerceptionError) as info:
        pose_value(with_length(2.0), "extrinsics.yml", "pose")
    assert str(info.value).startswith("extrinsics.yml: pose: quaternion length 2 is not 1")
    assert not isinstance(info.value, EngineError | FormatError)
    assert isinstance(info.value.__cause__, PoseError)


@pytest.mark.parametrize(
    "error",
    [EngineError, FormatError, PerceptionError, InvalidMessage, DecodeError, RobotError, StoreError,
     PoseError, InvalidTrajectory, RailFormatError, TeachError, UnknownObject],
)  # fmt: skip
def test_every_package_roots_its_errors_in_pbd_error(error: type[Exception]) -> None:
    assert issubclass(error, PbdError)


def test_no_package_error_derives_from_another_packages() -> None:
    roots = [EngineError, FormatError, PerceptionError, InvalidMessage, RobotError, StoreError]
    for error in roots:
        others = [r for r in roots if r is not error and r is not InvalidMessage]
        assert not any(issubclass(error, other) for other in others), error
    assert not issubclass(PerceptionError, FormatError)


def test_the_conventions_import_only_numpy_and_the_base_error() -> None:
    tree = ast.parse(Path(conventions.__file__).read_text(encoding="utf-8"))
    imported = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            imported |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            imported.add(node.module)
    allowed = {"__future__", "math", "typing", "numpy", "numpy.typing", "shared.errors"}
    assert imported <= allowed


@pytest.mark.parametrize("seed", range(4))
def test_a_single_pose_is_checked_as_a_batch_is_to_the_bit(seed: int) -> None:
    # One pose takes a path in Python floats; a batch of one the array path: the same numbers,
    # renormalised or kept exactly alike, and the same errors.
    rng = np.random.default_rng(seed)
    for scale in (1.0, 1.0 + 1e-13, 1.0 - 3e-13, 1.0 + 5e-7, 1.0 - 9e-4, 1.0 + 2e-3, np.nan):
        for _ in range(25):
            q = rng.normal(size=4)
            pose = np.concatenate((rng.normal(size=3), scale * q / np.linalg.norm(q)))
            try:
                batch: Any = check_pose(pose[None, :], "p")[0]
            except PoseError as exc:
                batch = str(exc)
            try:
                single: Any = check_pose(pose, "p")
            except PoseError as exc:
                single = str(exc)
            if isinstance(batch, str):
                assert single == batch and not abs(scale - 1.0) <= QUAT_NORM_TOLERANCE
            else:
                assert single.tobytes() == batch.tobytes(), (scale, pose)
    # The caller's array is never changed, and the result is a new array.
    pose = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0 + 1e-6])
    kept = pose.copy()
    assert check_pose(pose, "p") is not pose
    np.testing.assert_array_equal(pose, kept)


@pytest.mark.parametrize("seed", range(3))
def test_the_contract_checks_a_single_pose_as_a_row_of_poses_to_the_bit(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    for scale in (1.0, 1.0 + 1e-13, 1.0 + 5e-7, 1.0 - 9e-4, 1.0 + 2e-3):
        for _ in range(25):
            q = rng.normal(size=4)
            pose = np.concatenate((rng.normal(size=3), scale * q / np.linalg.norm(q)))
            if not abs(scale - 1.0) <= QUAT_NORM_TOLERANCE:
                with pytest.raises(InvalidMessage, match="quaternion length"):
                    poses(pose.tolist(), "p", rows=False)
                continue
            single = poses(pose.tolist(), "p", rows=False)
            row = poses([pose.tolist()], "p", rows=True)[0]
            assert single.tobytes() == row.tobytes() and not single.flags.writeable
