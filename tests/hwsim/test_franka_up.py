"""End to end on the FR3 served by franky-sim: ``make up BACKEND=franka``, a scene move,
``pbd robot execute``, the hand at the demonstration's gripper events, and teaching recorded
from the arm's state stream meanwhile.

franky-sim serves one client and cannot be pushed from outside its process, so the motion that
is taught is the arm's own execution: ``pbd teach`` records whatever moves the arm, a person's
hand on a real FR3 (in Desk's guiding mode) or, here, the executed trajectory.

The launcher starts the whole stack as ``make up BACKEND=franka ROBOT_IP=<sim> REALTIME=0``
does (the robot's arm model defaults to the FR3 with this backend).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
from engine_stack import TOPICS, Collector
from franky_sim_proc import FrankySim, franky_sim
from launched_stack import launched
from service_procs import START_TIMEOUT_S, client_session

from shared.cli.main import main as pbd
from shared.client import Cell
from shared.contract.demostore_api import DemoRef
from shared.contract.messages import DemonstrationMsg, SceneUpdate
from shared.contract.robot_api import RobotStatus
from shared.contract.session import request
from shared.robot import ToolTrajectory
from shared.robot.franka.waypoints import gripper_events
from shared.robot.trajectory import JointTrajectory

EXECUTE_TIMEOUT_S = 600.0  # [s] a 6 s motion on a simulation that may run at 0.1x real time
HAND_LINE = re.compile(r"franka: hand to (\d+\.\d+) m at sample (\d+)")


def test_make_up_with_the_franka_backend_executes_a_moved_scene_with_the_hand(
    tmp_path: Path,
) -> None:
    # A simulator of its own: the arm at franky-sim's start, as after switching a real arm on
    # (the contract tests leave the session's simulator wherever their last motion ended, and
    # the IK of the example from there may take another branch).
    with franky_sim() as sim:
        _execute_a_moved_scene(sim, tmp_path)


def _execute_a_moved_scene(sim: FrankySim, tmp_path: Path) -> None:
    extra = ("--robot-backend", "franka", "--robot-ip", sim.address, "--no-realtime", "--no-spares")
    with launched(tmp_path, *extra) as up, client_session(up.endpoint) as session:
        hub = ["--connect", up.endpoint]
        collector = Collector(session)
        argv = ["scene", "move", "cup", "--xyz", "0.53", "-0.12", "0.045"]
        assert pbd([*argv, *hub]) == 0
        scene = request(session, TOPICS.engine_scene(), None, SceneUpdate, 10.0)
        _arrived, adapted = collector.converged_since(scene.seq, START_TIMEOUT_S)
        collector.close()
        assert pbd(["teach", "start", "taught", *hub]) == 0
        execute = ["robot", "execute", "--timeout", str(EXECUTE_TIMEOUT_S), *hub]
        assert pbd(execute) == 0, up.output()[-4000:] + "\nfranky-sim:\n" + sim.output()[-2000:]
        assert pbd(["teach", "stop", *hub]) == 0
        taught = request(session, TOPICS.demostore("get"), DemoRef("taught"), DemonstrationMsg)
        status = request(session, TOPICS.robot_status(), None, RobotStatus, 10.0)
        assert status.backend == "franka" and status.motion == "finished"
        assert status.end_pose is not None
        end = Cell(session, TOPICS, 10.0, None).robot.state()
        ran = status.end_pose
        assert float(np.linalg.norm(end.tool_pose[:3] - ran[:3])) <= 0.005
        # The hand moved at the samples where the executed trajectory's gripper changes (the
        # robot executes the trajectory it approved: the converged one, or its descendant).
        traj = ToolTrajectory.of(adapted)
        expected = gripper_events(
            JointTrajectory(traj.times, np.zeros((traj.n, 7)), traj.gripper), 0, None
        )
        given = [(int(s), float(w)) for w, s in HAND_LINE.findall(up.output())]
        assert [s for s, _ in given][-len(expected) :] == [s for s, _ in expected], given
        closes = [w for _, w in expected if w < 0.01]
        assert closes, expected  # the example closes the hand on the cup and opens it again
        # What was taught is the arm's own stream: it ends where the arm stands, and its hand
        # closed on the way as the arm's did (from franky-sim's initial 4 cm opening).
        assert float(np.linalg.norm(taught.poses[-1, :3] - end.tool_pose[:3])) <= 0.002
        assert taught.poses.shape[0] > 50 and taught.gripper is not None
        assert float(np.min(taught.gripper)) < 0.005 and float(np.max(taught.gripper)) > 0.03
