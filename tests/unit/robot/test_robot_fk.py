"""Forward kinematics of the bundled arm against hand computation and an independent FK."""

from __future__ import annotations

import math

import numpy as np
import pytest
from robot_testkit import etree_fk, random_joints

from shared.robot import bundled_urdf, load_arm

# Base to shoulder, shoulder to elbow, elbow to wrist, wrist to flange, flange to tcp [m].
D_BS, D_SE, D_EW, D_WF, D_FT = 0.31, 0.40, 0.39, 0.078, 0.10


def test_zero_configuration_points_straight_up() -> None:
    pose = load_arm().fk(np.zeros(7))
    np.testing.assert_allclose(pose, [0, 0, D_BS + D_SE + D_EW + D_WF + D_FT, 0, 0, 0, 1])


def test_shoulder_at_90_degrees_lays_the_arm_along_x() -> None:
    q = np.zeros(7)
    q[1] = math.pi / 2  # +y axis: z turns into +x
    pose = load_arm().fk(q)
    np.testing.assert_allclose(pose[:3], [D_SE + D_EW + D_WF + D_FT, 0, D_BS], atol=1e-12)
    s = math.sin(math.pi / 4)
    np.testing.assert_allclose(pose[3:], [0, s, 0, s], atol=1e-12)


def test_elbow_axis_is_negative_y_and_base_turns_it() -> None:
    q = np.zeros(7)
    q[3] = math.pi / 2  # -y axis: z turns into -x above the elbow
    q[0] = math.pi / 2  # then the base turns -x into -y
    pose = load_arm().fk(q)
    np.testing.assert_allclose(pose[:3], [0, -(D_EW + D_WF + D_FT), D_BS + D_SE], atol=1e-12)


def test_wrist_rotation_turns_the_tool_about_its_axis_only() -> None:
    q = np.zeros(7)
    q[6] = 0.7
    pose = load_arm().fk(q)
    np.testing.assert_allclose(pose[:3], [0, 0, 1.278], atol=1e-12)
    np.testing.assert_allclose(pose[3:], [0, 0, math.sin(0.35), math.cos(0.35)], atol=1e-12)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_configurations_match_an_fk_written_without_pinocchio(seed: int) -> None:
    arm = load_arm()
    for q in random_joints(arm, 10, seed):
        ours = arm.fk(q)
        theirs = etree_fk(bundled_urdf(), "tcp", q)
        np.testing.assert_allclose(ours[:3], theirs[:3], atol=1e-12)
        # q and -q are the same rotation.
        assert abs(abs(float(ours[3:] @ theirs[3:])) - 1.0) < 1e-12


def test_fk_many_matches_fk() -> None:
    arm = load_arm()
    qs = random_joints(arm, 5, 7)
    poses = arm.fk_many(qs)
    assert poses.shape == (5, 7)
    np.testing.assert_allclose(poses[3], arm.fk(qs[3]))
