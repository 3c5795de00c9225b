"""The single-pose maths against the vectorised kernels of shared.engine.pose, to rounding."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from shared.engine import pose_one
from shared.engine.pose import (
    pose_compose,
    pose_inverse,
    quat_angle,
    quat_conj,
    quat_exp,
    quat_log,
    quat_mul,
    quat_normalize,
)

ROTATIONS = Rotation.random(100, random_state=11).as_quat()
OTHERS = Rotation.random(100, random_state=12).as_quat()
RNG = np.random.default_rng(5)
POSES = np.hstack((RNG.normal(size=(100, 3)), ROTATIONS))
OTHER_POSES = np.hstack((RNG.normal(size=(100, 3)), OTHERS))
# Tiny rotations take the series branches of log and exp; half turns the w = 0 edge.
SMALL = np.array([[1e-10, -2e-10, 3e-11, 1.0], [0.0, 0.0, 0.0, 1.0], [0.0, 0.6, 0.8, 0.0]])


@pytest.mark.parametrize("i", range(0, 100, 7))
def test_compose_and_inverse_agree_with_the_array_kernels(i: int) -> None:
    a, b = POSES[i], OTHER_POSES[i]
    np.testing.assert_allclose(pose_one.compose(a, b), pose_compose(a, b), rtol=0, atol=1e-14)
    np.testing.assert_allclose(pose_one.inverse(a), pose_inverse(a), rtol=0, atol=1e-14)
    identity = pose_one.compose(a, pose_one.inverse(a))
    np.testing.assert_allclose(identity, [0, 0, 0, 0, 0, 0, 1], atol=1e-14)


def test_angle_agrees_including_tiny_and_half_turns() -> None:
    for a, b in zip(np.vstack((ROTATIONS, SMALL)), np.vstack((OTHERS, SMALL[::-1])), strict=True):
        assert pose_one.quat_angle(a, b) == pytest.approx(float(quat_angle(a, b)), abs=1e-14)
    assert pose_one.quat_angle(ROTATIONS[0], -ROTATIONS[0]) == pytest.approx(0.0, abs=1e-7)


def test_from_rotvec_is_the_exponential_of_the_rotation_vector() -> None:
    for q in np.vstack((ROTATIONS[:20], SMALL)):
        r = quat_log(q)
        t = RNG.normal(size=3)
        pose = pose_one.from_rotvec(r.reshape(3, 1), t.reshape(3, 1))  # OpenCV's shapes
        np.testing.assert_allclose(pose, np.concatenate((t, quat_exp(r))), rtol=0, atol=1e-15)


def test_z_axis_is_the_rotation_matrix_third_column() -> None:
    for q in ROTATIONS[:30]:
        expected = Rotation.from_quat(q).as_matrix()[:, 2]
        np.testing.assert_allclose(pose_one.z_axis(q), expected, atol=1e-14)


@pytest.mark.parametrize("alpha", [0.0, 0.3, 1.0])
def test_slerp_agrees_with_log_exp_on_the_shortest_arc(alpha: float) -> None:
    for a, b in zip(ROTATIONS, OTHERS, strict=True):
        step = quat_exp(alpha * quat_log(quat_mul(quat_conj(a), b)))
        expected = quat_normalize(quat_mul(a, step))
        expected = -expected if expected[3] < 0.0 else expected
        got = pose_one.slerp(a, b, alpha)
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-14)
        assert got[3] >= 0.0
    # At α = 1 it reaches b (up to its sign), at α = 0 it stays at a.
    assert pose_one.quat_angle(pose_one.slerp(ROTATIONS[0], OTHERS[0], 1.0), OTHERS[0]) < 1e-12
    assert pose_one.quat_angle(pose_one.slerp(ROTATIONS[0], OTHERS[0], 0.0), ROTATIONS[0]) < 1e-12
