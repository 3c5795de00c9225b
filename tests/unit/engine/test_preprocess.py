"""The zero-distance filter (IV-A) keeps rotations in place and gripper actions."""

from __future__ import annotations

import numpy as np

from shared.engine.model import Demonstration, Reference
from shared.engine.preprocess import duplicate_free_indices, remove_duplicates

UP = [0.0, 0.0, 0.0, 1.0]
TURNED = [0.0, 0.0, np.sin(0.05), np.cos(0.05)]


def _demo(rows: list[list[float]], gripper: list[float] | None = None) -> Demonstration:
    poses = np.array(rows)
    return Demonstration(
        name="d",
        times=np.arange(len(rows), dtype=float),
        poses=poses,
        references=(Reference("r", np.array([0, 0, 0, *UP]), 0.05),),
        gripper=None if gripper is None else np.array(gripper),
    )


def test_exact_duplicates_are_removed() -> None:
    demo = _demo([[0, 0, 0, *UP], [0, 0, 0, *UP], [0.01, 0, 0, *UP], [0.01, 0, 0, *UP]])
    assert duplicate_free_indices(demo, 1e-9).tolist() == [0, 2]


def test_a_sample_that_only_rotates_is_kept() -> None:
    demo = _demo([[0, 0, 0, *UP], [0, 0, 0, *TURNED], [0.01, 0, 0, *TURNED]])
    assert duplicate_free_indices(demo, 1e-9).tolist() == [0, 1, 2]


def test_a_gripper_change_at_rest_is_kept() -> None:
    rows = [[0, 0, 0, *UP]] * 3 + [[0.01, 0, 0, *UP]]
    demo = _demo(rows, gripper=[0.0, 0.0, 1.0, 1.0])
    kept = remove_duplicates(demo, 1e-9)
    assert kept.n == 3
    assert kept.gripper is not None
    assert kept.gripper.tolist() == [0.0, 1.0, 1.0]
    assert kept.times.tolist() == [0.0, 2.0, 3.0]


def test_slow_motion_is_measured_from_the_last_kept_sample() -> None:
    # 0.4 mm steps with a 1 mm filter: every third sample is kept, not none of them.
    rows = [[0.0004 * i, 0, 0, *UP] for i in range(30)]
    kept = duplicate_free_indices(_demo(rows), 1e-3).tolist()
    assert kept[:4] == [0, 3, 6, 9]
    assert len(kept) == 10
