"""The robot's resting tool pose is the engine's start, over real Zenoh.

Hub, demostore, engine (solve mode) and the robot service (sim backend) run as real processes.
The simulated hand brings the arm 5 cm away from the demonstrated start and leaves it there; a
scene without ``robot_start`` (the cup moved) is then adapted from the arm's tool pose. When the
arm is brought elsewhere again and rests, the same scene re-adapts from the new pose.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from engine_stack import TOPICS, Collector, publish_scene, running_stack, store_and_load
from scenes import example, moved_scene
from service_procs import START_TIMEOUT_S, start

from services.robot.guide import READY_POSE
from shared.cli.main import main as pbd
from shared.client import Cell
from shared.contract.messages import AdaptedTrajectory
from shared.contract.robot_api import RobotStatus
from shared.contract.session import request, wait_for_token
from shared.engine.pose import quat_angle

MOVED_CUP = (0.55, -0.08, 0.045)  # [m] 9 cm from the demonstrated cup
START_TOL_M = 1e-3  # [m] the first sample on the tool pose
START_TOL_RAD = math.radians(0.5)


def park(tmp: Path, endpoint: str, offset: tuple[float, float, float]) -> None:
    """Bring the arm by the simulated hand to the ready pose moved by ``offset`` [m]; returns
    once it rests there."""
    pose = READY_POSE.copy()
    pose[:3] += offset
    csv = tmp / "park.csv"
    row = ",".join(f"{v:.6f}" for v in pose)
    csv.write_text(f"t,x,y,z,qx,qy,qz,qw\n0.0,{row}\n0.5,{row}\n")
    assert pbd(["guide", str(csv), "--to-start", "--connect", endpoint]) == 0


def on_start(traj: AdaptedTrajectory, pose: np.ndarray) -> bool:
    """Whether the trajectory's first sample lies on ``pose`` (1 mm, 0.5°)."""
    first = traj.poses[0]
    near = float(np.linalg.norm(first[:3] - pose[:3])) <= START_TOL_M
    return near and float(quat_angle(first[3:], pose[3:])) <= START_TOL_RAD


def adapted_from(collector: Collector, seq: int, pose: np.ndarray) -> AdaptedTrajectory:
    """The first converged trajectory of scene ``seq`` that starts on ``pose``; fails after a
    deadline (the engine kept another start)."""

    def pick(c: Collector) -> AdaptedTrajectory | None:
        hits = [m for _, m in c.trajectories if m.converged and m.scene_seq == seq]
        return next((m for m in hits if on_start(m, pose)), None)

    return collector.wait(pick, 20.0, f"a converged trajectory of scene {seq} from {pose}")


def test_a_scene_without_robot_start_is_adapted_from_the_resting_arm(tmp_path: Path) -> None:
    demo = example()
    with running_stack(tmp_path, ["--mode", "solve"]) as stack:
        robot = start("services.robot", ["--connect", stack.endpoint], tmp_path / "robot.log")
        stack.services["robot"] = robot
        session = stack.session
        wait_for_token(session, TOPICS.alive("robot"), START_TIMEOUT_S)
        store_and_load(session, demo)
        collector = Collector(session)
        try:
            park(tmp_path, stack.endpoint, (0.03, 0.04, -0.02))
            status = request(session, TOPICS.robot_status(), None, RobotStatus, 5.0)
            assert status.motion == "finished", stack.logs()
            rest = Cell(session, TOPICS, 5.0, None).robot.state()
            assert not rest.moving
            assert np.linalg.norm(rest.tool_pose[:3] - demo.poses[0, :3]) > 0.04  # a real move

            publish_scene(session, moved_scene(demo, "cup", MOVED_CUP, 60.0, seq=1))
            first = adapted_from(collector, 1, rest.tool_pose)
            # Still the moved cup's trajectory, not only a moved start.
            assert first.demo_name == demo.name and first.poses.shape == demo.poses.shape

            # The arm is brought elsewhere and rests: the same scene re-adapts from there.
            park(tmp_path, stack.endpoint, (-0.02, -0.05, 0.01))
            again = Cell(session, TOPICS, 5.0, None).robot.state()
            assert np.linalg.norm(again.tool_pose[:3] - rest.tool_pose[:3]) > 0.04
            adapted_from(collector, 1, again.tool_pose)
        except BaseException:
            print(stack.logs())
            raise
        finally:
            collector.close()
    assert "rests at a new start" in stack.services["engine"].log_text()
