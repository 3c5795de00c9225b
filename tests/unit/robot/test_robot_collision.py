"""Clearance of the whole arm from obstacles (shared/robot/collision.py) and what drivers do."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from robot_testkit import connected_driver, smooth_joints

from shared.robot import InfeasibleTrajectory, ToolTrajectory, load_arm
from shared.robot.collision import ArmCollision
from shared.robot.feasibility import COLLISION_MARGIN
from shared.robot.trajectory import Sphere

ARM = load_arm()
T, Q = smooth_joints(41, 1.0)
POSES = ARM.fk_many(Q)


def _frame_position(q: np.ndarray, frame: str) -> np.ndarray:
    model = ARM._model
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    return np.array(data.oMf[model.getFrameId(frame)].translation)


def test_the_distance_to_a_sphere_beside_the_base_is_the_gap_between_the_shapes() -> None:
    # The base is a cylinder of radius 0.1 m from z = 0 to 0.11 m; the links above it are
    # thinner and higher, so a sphere at (0.3, 0, 0.05) is closest to the base.
    sphere = Sphere("ball", np.array([0.3, 0.0, 0.05]), 0.05)
    found = ArmCollision(ARM, [sphere]).clearances(ARM.home())
    assert found.distance[0] == pytest.approx(0.3 - 0.1 - 0.05, abs=1e-6)
    assert found.body == ("lwr_base_0",) and found.obstacle == ("ball",)


def test_a_sphere_on_the_elbow_collides_and_the_straight_arm_clears_it() -> None:
    elbow = _frame_position(Q[20], "lwr_link_4")
    found = ArmCollision(ARM, [Sphere("box", elbow, 0.05)]).clearances(
        np.vstack((Q[20], ARM.home()))
    )
    assert found.distance[0] <= 0.0 and found.body[0].startswith("lwr_link_")
    # Straight up, the arm runs along the z axis, 0.27 m from the sphere's centre; at the
    # sphere's height it is link 3, a cylinder of radius 0.065 m.
    radial = float(np.hypot(elbow[0], elbow[1]))
    assert found.body[1] == "lwr_link_3_0"
    assert found.distance[1] == pytest.approx(radial - 0.065 - 0.05, abs=1e-6)


def test_the_elbow_swings_clear_of_an_obstacle_and_the_tool_keeps_its_path(backend: str) -> None:
    # A densely sampled motion (20 ms) whose elbow runs into a 3 cm sphere in its middle.
    times, q = smooth_joints(401, 8.0)
    poses = ARM.fk_many(q)
    ball = Sphere("box", _frame_position(q[200], "lwr_link_4"), 0.03)
    plain = ArmCollision(ARM, [ball]).clearances(q).distance
    assert np.count_nonzero(plain < COLLISION_MARGIN) > 100 and plain[0] > COLLISION_MARGIN
    driver, _ = connected_driver(backend, ARM, q[0])
    report = driver.execute(ToolTrajectory(times, poses, obstacles=(ball,)))
    assert report.feasible and report.collisions == ()
    assert report.clearances is not None
    assert np.min(report.clearances.distance) >= COLLISION_MARGIN
    assert np.max(report.position_errors) <= 1e-6  # the tool still follows every pose
    # It is the redundancy that did it: the joints left the obstacle-free solution, a little
    # at a time (at most one null-space step per sample).
    plan = driver.plan  # type: ignore[attr-defined]
    assert np.max(np.abs(plan.joints.q[200] - q[200])) > 0.2
    assert np.max(np.abs(np.diff(plan.joints.q, axis=0))) < 0.1


def test_a_safe_trajectory_is_not_swung(backend: str) -> None:
    # 14 mm from the plain solution at its closest: safe, so nothing is changed.
    driver, _ = connected_driver(backend, ARM, Q[0])
    plain = driver.execute(ToolTrajectory(T, POSES)).speeds
    near = np.array([0.0, -0.5, 0.4])  # off to the side of the motion
    probe = ArmCollision(ARM, [Sphere("b", near, 0.01)]).clearances(Q).distance
    radius = float(np.min(probe)) + 0.01 - 0.014  # grow it until it is 14 mm away
    assert radius > 0.0
    report = driver.execute(ToolTrajectory(T, POSES, obstacles=(Sphere("b", near, radius),)))
    assert report.clearances is not None
    assert np.min(report.clearances.distance) == pytest.approx(0.014, abs=1e-6)
    np.testing.assert_allclose(report.speeds, plain, atol=1e-9)


def test_an_obstacle_the_arm_cannot_swing_away_from_is_refused(backend: str) -> None:
    # Touching the base, which no joint moves: every sample collides.
    base = Sphere("post", np.array([0.13, 0.0, 0.05]), 0.05)
    driver, _ = connected_driver(backend, ARM, Q[0])
    with pytest.raises(
        InfeasibleTrajectory, match="the arm comes within 10 mm of an obstacle"
    ) as e:
        driver.execute(ToolTrajectory(T, POSES, obstacles=(base,)))
    assert "lwr_base_0 and 'post'" in str(e.value)
    assert e.value.report.collisions == tuple(range(T.size))
    # Far away, it is no matter: executed, with its clearance reported.
    far = Sphere("post", np.array([-0.8, -0.8, 0.1]), 0.05)
    report = driver.execute(ToolTrajectory(T, POSES, obstacles=(far,)))
    assert report.feasible and report.collisions == ()
    assert report.clearances is not None and np.all(report.clearances.distance > 0.3)


def test_tool_trajectories_take_the_obstacles_of_an_engine_message() -> None:
    class Entry:
        def __init__(self, name: str, x: float) -> None:
            self.id, self.pose, self.radius = name, np.array([x, 0, 0.2, 0, 0, 0, 1.0]), 0.04

    class Message:
        times, poses, gripper = T, POSES, None
        obstacles = (Entry("a", 0.5), Entry("b", 0.6))

    traj = ToolTrajectory.of(Message())
    assert [(s.name, s.center[0], s.radius) for s in traj.obstacles] == [
        ("a", 0.5, 0.04),
        ("b", 0.6, 0.04),
    ]
    assert ToolTrajectory.of(traj).obstacles == traj.obstacles  # spheres pass as they are


@pytest.fixture(params=["sim", "mock"])
def backend(request: pytest.FixtureRequest) -> str:
    name: str = request.param
    return name
