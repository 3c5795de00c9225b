"""The bundled arm models (shared/robot/arms.py) and what each does with an obstacle."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from robot_testkit import connected_driver, etree_fk, pose_errors, random_joints

from services.robot.guide import READY_POSE, ready_joints
from shared.robot import ArmModel, InfeasibleTrajectory, RobotModelError, ToolTrajectory
from shared.robot.arms import ARMS, arm_choice, resolve_arm
from shared.robot.feasibility import COLLISION_MARGIN, NO_REDUNDANCY
from shared.robot.trajectory import Sphere


@pytest.mark.parametrize("name", sorted(ARMS))
def test_every_bundled_arm_rests_at_the_ready_pose_and_its_fk_matches_the_urdf(name: str) -> None:
    arm = resolve_arm(name)
    q = ready_joints(arm)
    pos, ang = pose_errors(arm.fk(q), READY_POSE)
    assert pos <= 1e-4 and ang <= math.radians(0.1) and arm.within_limits(q)
    for qi in random_joints(arm, 20, seed=3):  # Pinocchio against a hand-composed chain
        pos, ang = pose_errors(arm.fk(qi), etree_fk(ARMS[name].urdf, "tcp", qi))
        assert pos <= 1e-9 and ang <= 1e-9


def test_the_franka_arms_share_their_kinematics_and_differ_in_their_limits() -> None:
    fr3, panda = resolve_arm("fr3"), resolve_arm("panda")
    q = ready_joints(fr3)
    np.testing.assert_allclose(fr3.fk(q), panda.fk(q), atol=1e-12)
    assert fr3.limits.upper[5] == pytest.approx(4.5169) and panda.limits.upper[5] == 3.7525
    # The FR3's joint space limits as libfranka enforces them (Franka's interface
    # specifications), not franka_description's wider mechanical ones: a plan out to those
    # left the arm standing still under a motion that never ended.
    np.testing.assert_allclose(
        fr3.limits.upper, [2.7437, 1.7837, 2.9007, -0.1518, 2.8065, 4.5169, 3.0159]
    )
    np.testing.assert_allclose(
        fr3.limits.lower, [-2.7437, -1.7837, -2.9007, -3.0421, -2.8065, 0.5445, -3.0159]
    )
    assert fr3.n_joints == 7 and resolve_arm("ur5e").n_joints == 6


def test_ur5e_at_zero_is_where_urs_dh_parameters_put_it() -> None:
    ur = resolve_arm("ur5e", tool_frame="tool0")
    tool0 = ur.fk(np.zeros(6))
    # x = a2 + a3, y = -(d4 + d6), z = d1 - d5 (UR's DH table of the UR5e).
    np.testing.assert_allclose(tool0[:3], [-0.8172, -0.2329, 0.0628], atol=1e-9)


def test_arm_choice_names_what_is_valid(tmp_path: pytest.TempPathFactory) -> None:
    assert arm_choice("fr3") == "fr3"
    with pytest.raises(
        RobotModelError, match=r"'kuka': not a bundled arm .*fr3, lwr7, panda, ur5e"
    ):
        arm_choice("kuka")
    with pytest.raises(RobotModelError, match="no such file"):
        arm_choice("missing.urdf")


def _elbow_motion(arm: ArmModel, lean: list[float]) -> tuple[np.ndarray, np.ndarray, Sphere]:
    """A slow 1.2 rad sweep of the base joint from the ready joints plus ``lean`` [rad], and a
    3 cm ball where the elbow is half-way (neither end touches it)."""
    n = 301
    t = np.linspace(0.0, 6.0, n)
    q0 = ready_joints(arm) + np.array(lean)
    q = q0 + np.outer(np.sin(math.pi * t / 6.0), np.r_[1.2, np.zeros(arm.n_joints - 1)])
    model = arm._model
    data = model.createData()
    pin.forwardKinematics(model, data, q[n // 2])
    elbow = 4 if arm.n_joints == 7 else 3  # the elbow joint: FR3 joint 4, UR5e joint 3
    return t, q, Sphere("post", np.array(data.oMi[elbow].translation), 0.03)


def test_a_redundant_arm_swings_clear_and_a_6_dof_arm_refuses_with_the_reason() -> None:
    # The FR3 (7 joints) swings its elbow around the ball with the tool on its path.
    fr3 = resolve_arm("fr3")
    t, q, ball = _elbow_motion(fr3, [0.0, 0.6, 0.0, 0.9, 0.0, 0.0, 0.0])  # leaning forward
    driver, _ = connected_driver("sim", fr3, q[0])
    report = driver.execute(ToolTrajectory(t, fr3.fk_many(q), obstacles=(ball,)))
    assert report.feasible and report.clearances is not None and report.redundancy == 1
    assert float(np.min(report.clearances.distance)) >= COLLISION_MARGIN
    assert float(np.max(report.position_errors)) <= 1e-4
    # The UR5e (6 joints) cannot: the same kind of motion is refused, saying why, and the arm
    # stays where it was.
    ur = resolve_arm("ur5e")
    t, q, ball = _elbow_motion(ur, [0.0, 0.7, -0.9, 0.0, 0.0, 0.0])  # the elbow out front
    driver, _ = connected_driver("sim", ur, q[0])
    with pytest.raises(InfeasibleTrajectory) as refused:
        driver.execute(ToolTrajectory(t, ur.fk_many(q), obstacles=(ball,)))
    message = str(refused.value)
    assert "within 10 mm of an obstacle" in message and NO_REDUNDANCY in message
    assert refused.value.report.redundancy == 0
    assert driver.state().motion.value == "idle"
