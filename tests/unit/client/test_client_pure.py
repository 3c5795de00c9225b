"""The client's pure parts: rotations (against SciPy), the unknown-name hint, the counters'
meanings, and a trajectory as CSV and as a demonstration."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from shared.client import Trajectory, UnknownName, quat_from_rpy, rpy_from_quat
from shared.client.counters import ENGINE, ROBOT, explain
from shared.client.errors import did_you_mean
from shared.client.paths import read_path
from shared.contract.messages import AdaptedTrajectory, ReferenceEntry


@pytest.mark.parametrize("seed", range(5))
def test_rpy_and_quaternions_agree_with_scipy(seed: int) -> None:
    rng = np.random.default_rng(seed)
    rpy = rng.uniform([-math.pi, -1.5, -math.pi], [math.pi, 1.5, math.pi])
    expected = Rotation.from_euler("xyz", rpy).as_quat()
    got = quat_from_rpy(*rpy)
    assert min(np.abs(got - expected).max(), np.abs(got + expected).max()) < 1e-12
    assert np.allclose(rpy_from_quat(got), rpy, atol=1e-9)


def test_an_unknown_name_suggests_the_close_ones() -> None:
    error = UnknownName("reference", "cpu", ["cup", "tray", "box"])
    assert str(error) == "reference 'cpu': not known; did you mean 'cup'? (known: cup, tray, box)"
    assert error.suggestions == ("cup",) and error.code == "not_found"
    assert did_you_mean("zzz", ["cup"]) == "not known; (known: cup)"
    assert did_you_mean("cup", []) == "not known (none is)"


def test_each_counter_says_what_it_counts_and_an_unknown_one_is_shown_as_it_is() -> None:
    line = explain("no_demonstration", 1, ENGINE)
    assert line.startswith("1 scene(s) before any demonstration was loaded (no_demonstration: ")
    assert "start-up" in line
    assert explain("lineage", 2, ROBOT).startswith("2 trajectory message(s) not of the running")
    assert explain("future_kind", 3, ENGINE) == "3 future_kind"


def _trajectory(gripper: bool) -> Trajectory:
    n = 5
    poses = np.tile([0.4, 0.1, 0.2, 0.0, 1.0, 0.0, 0.0], (n, 1))
    poses[:, 0] += np.linspace(0.0, 0.1, n) / 3.0  # thirds: not exact in decimal
    msg = AdaptedTrajectory(
        demo_name="pick",
        times=np.linspace(0.0, 1.0, n),
        poses=poses,
        iteration=3,
        energy=0.0,
        residual=1e-7,
        converged=True,
        scene_seq=2,
        source_time=1.0,
        publish_time=1.5,
        gripper=np.array([0.04, np.nan, 0.02, 0.0, 0.0]) if gripper else None,
    )
    return Trajectory(msg, arrived=1.25)


@pytest.mark.parametrize("gripper", [True, False])
def test_a_trajectory_as_csv_reads_back_exactly_as_a_guide_path(
    gripper: bool, tmp_path: Path
) -> None:
    traj = _trajectory(gripper)
    path = tmp_path / "adapted.csv"
    path.write_text(traj.to_csv())
    back = read_path(str(path))
    assert np.array_equal(back.times, traj.times) and np.array_equal(back.poses, traj.poses)
    if gripper:
        assert back.gripper is not None and traj.gripper is not None
        assert np.array_equal(back.gripper, traj.gripper, equal_nan=True)
    else:
        assert back.gripper is None
    assert traj.latency_s == pytest.approx(0.25)


def test_a_trajectory_as_a_demonstration_keeps_its_arrays_and_takes_the_references() -> None:
    traj = _trajectory(True)
    cup = ReferenceEntry("cup", np.array([0.5, 0.0, 0.05, 0, 0, 0, 1.0]), 0.04)
    demo = traj.as_demonstration((cup,))
    assert demo.name == "pick" and demo.version == 0 and demo.references[0].id == "cup"
    assert np.array_equal(demo.poses, traj.poses) and len(traj.digest) == 64
