"""The quaternion and pose kernels against scipy's Rotation, on random inputs."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from shared.engine.pose import (
    pose_compose,
    pose_inverse,
    quat_angle,
    quat_exp,
    quat_log,
    quat_mul,
    quat_rotate,
    relative_pose,
)

RNG = np.random.default_rng(7)
A = Rotation.random(200, random_state=1)
B = Rotation.random(200, random_state=2)


def test_mul_matches_scipy() -> None:
    np.testing.assert_allclose(
        np.abs(np.sum(quat_mul(A.as_quat(), B.as_quat()) * (A * B).as_quat(), axis=1)), 1.0
    )


def test_rotate_matches_scipy() -> None:
    v = RNG.normal(size=(200, 3))
    np.testing.assert_allclose(quat_rotate(A.as_quat(), v), A.apply(v), atol=1e-12)


def test_log_exp_match_scipy_rotvec() -> None:
    np.testing.assert_allclose(quat_log(A.as_quat()), A.as_rotvec(), atol=1e-12)
    back = quat_exp(A.as_rotvec())
    np.testing.assert_allclose(np.abs(np.sum(back * A.as_quat(), axis=1)), 1.0, atol=1e-12)


def test_log_takes_the_shortest_arc_for_either_sign() -> None:
    q = A.as_quat()
    np.testing.assert_allclose(quat_log(-q), quat_log(q), atol=1e-12)
    assert np.all(np.linalg.norm(quat_log(q), axis=1) <= np.pi + 1e-12)


@pytest.mark.filterwarnings("error")
def test_half_turns_have_a_rotation_vector_of_length_pi_without_warnings() -> None:
    half_turns = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.6, 0.8, 0.0]])
    np.testing.assert_allclose(quat_log(half_turns), np.pi * half_turns[:, :3], atol=1e-15)


@pytest.mark.parametrize("angle", [0.0, 1e-12, 1e-9, 1e-6, 0.3])
def test_small_angles_are_accurate(angle: float) -> None:
    r = np.array([angle, 0.0, 0.0])
    np.testing.assert_allclose(quat_log(quat_exp(r)), r, atol=1e-15, rtol=1e-9)
    q0 = np.array([0.0, 0.0, 0.0, 1.0])
    assert quat_angle(q0, quat_exp(r)) == pytest.approx(angle, rel=1e-9, abs=1e-15)


def test_pose_algebra() -> None:
    a = np.concatenate((RNG.normal(size=(200, 3)), A.as_quat()), axis=1)
    b = np.concatenate((RNG.normal(size=(200, 3)), B.as_quat()), axis=1)
    ab = pose_compose(a, b)
    np.testing.assert_allclose(ab[:, :3], a[:, :3] + A.apply(b[:, :3]), atol=1e-12)
    identity = pose_compose(pose_inverse(a), a)
    np.testing.assert_allclose(identity[:, :3], 0.0, atol=1e-12)
    np.testing.assert_allclose(np.abs(identity[:, 6]), 1.0, atol=1e-12)
    np.testing.assert_allclose(pose_compose(a, relative_pose(a, b))[:, :3], b[:, :3], atol=1e-12)
