"""Scene obstacles in the way of the arm (not of the tool), over real Zenoh.

Hub, demostore, engine (solve mode) and the robot service (sim backend) run as real processes.
The engine adapts the example to a scene with an obstacle in the way of the arm's elbow, far from
the tool's path, so the trajectory itself hardly changes; the robot receives the obstacle with the
trajectory, swings the elbow clear of it and executes. An obstacle touching the arm's base,
which no joint can move away from, makes the robot refuse, naming it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from engine_stack import TOPICS, Collector, publish_scene, running_stack, store_and_load
from scenes import example, moved_scene
from service_procs import START_TIMEOUT_S, start

from shared.cli.main import main as pbd
from shared.client import Cell
from shared.contract.messages import ReferenceEntry, SceneUpdate
from shared.contract.session import wait_for_token
from shared.robot import ToolTrajectory, load_arm, solve_trajectory
from shared.robot.collision import ArmCollision
from shared.robot.trajectory import Sphere

MOVED_CUP = (0.55, -0.08, 0.045)  # [m]
RADIUS = 0.03  # [m] the obstacle's bounding sphere


def test_the_arm_swings_clear_of_an_obstacle_or_refuses_one_it_cannot_clear(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    demo = example()
    arm = load_arm()
    with running_stack(tmp_path, ["--mode", "solve"]) as stack:
        robot = start("services.robot", ["--connect", stack.endpoint], tmp_path / "robot.log")
        stack.services["robot"] = robot
        session, hub = stack.session, ["--connect", stack.endpoint]
        wait_for_token(session, TOPICS.alive("robot"), START_TIMEOUT_S)
        store_and_load(session, demo)
        collector = Collector(session)
        try:
            scene = moved_scene(demo, "cup", MOVED_CUP, 30.0, seq=1)
            publish_scene(session, scene)
            free = collector.converged(1)
            # Where the robot's IK puts the elbow late in the motion, and a ball just outside it
            # there: clear of the arm at the start, in the elbow's way later (checked below).
            q_now = Cell(session, TOPICS, 5.0, None).robot.state().joint_positions
            plan = solve_trajectory(arm, ToolTrajectory.of(free), q_now)
            model = arm._model
            data = model.createData()
            pin.framesForwardKinematics(model, data, plan.joints.q[free.poses.shape[0] * 5 // 6])
            elbow = np.array(data.oMf[model.getFrameId("lwr_link_4")].translation)
            outward = np.array([elbow[0], elbow[1], 0.0]) / np.hypot(elbow[0], elbow[1])
            centre = elbow + 0.06 * outward
            ball = ArmCollision(arm, [Sphere("box", centre, RADIUS)]).clearances(plan.joints.q)
            assert ball.distance[0] > 0.03 and np.count_nonzero(ball.distance < 0.01) > 50
            gap = np.min(np.linalg.norm(free.poses[:, :3] - centre, axis=1))
            assert gap > 2.0 * RADIUS  # out of the tool's way: only the arm meets it

            box = ReferenceEntry("box", np.concatenate((centre, [0.0, 0.0, 0.0, 1.0])), RADIUS)
            publish_scene(
                session, SceneUpdate(scene.references, scene.source_time, 2, obstacles=(box,))
            )
            dodged = collector.converged(2)
            assert [o.id for o in dodged.obstacles] == ["box"]
            assert pbd(["robot", "execute", *hub]) == 0, stack.logs()
            end = Cell(session, TOPICS, 5.0, None).robot.state()
            assert np.linalg.norm(end.tool_pose[:3] - dodged.poses[-1, :3]) <= 1e-4

            post = ReferenceEntry("post", np.array([0.13, 0.0, 0.05, 0.0, 0.0, 0.0, 1.0]), 0.05)
            publish_scene(
                session, SceneUpdate(scene.references, scene.source_time, 3, obstacles=(post,))
            )
            collector.converged(3)
            capsys.readouterr()
            assert pbd(["robot", "execute", *hub]) == 1
            err = capsys.readouterr().err
            assert "robot refused" in err and "comes within 10 mm of an obstacle" in err
            assert "lwr_base_0 and 'post'" in err
        except BaseException:
            print(stack.logs())
            raise
        finally:
            collector.close()
