"""Teach → store → adapt → execute, end to end over Zenoh with no hardware.

Hub, demostore, engine (solve mode) and the robot service (sim backend) run as real processes.
The simulated hand (``pbd guide``) moves the arm along a path from near the cup to above the
tray while ``pbd teach`` records it with the engine's scene references; the recording is stored,
loaded into the engine, the cup is moved, and ``pbd robot execute`` runs the converged adapted
trajectory: the tool must end at its last pose.
"""

from __future__ import annotations

import math
import signal
import time
from pathlib import Path

import numpy as np
import pytest
from engine_stack import TOPICS, Collector, publish_scene, running_stack, store_and_load
from scenes import example
from service_procs import START_TIMEOUT_S, free_port, start

from shared.cli.main import main as pbd
from shared.client import Cell
from shared.contract.demostore_api import DemoRef
from shared.contract.messages import DemonstrationMsg, ReferenceEntry, SceneUpdate
from shared.contract.session import request, wait_for_token
from shared.engine.pose import quat_angle

DOWN = (0.0, 1.0, 0.0, 0.0)  # tool pointing down (180° about y), as the robot rests
WAYPOINTS = ((0.45, 0.0, 0.30), (0.5, -0.15, 0.09), (0.42, 0.2, 0.14))  # [m]
SEGMENT_S = (1.0, 1.2)  # [s]


def write_path(path: Path, rate_hz: float = 50.0) -> np.ndarray:
    """A min-jerk path through :data:`WAYPOINTS` as CSV (gripper open, closed after the cup);
    returns its poses."""
    rows = ["t,x,y,z,qx,qy,qz,qw,gripper"]
    poses = []
    t0 = 0.0
    for k, duration in enumerate(SEGMENT_S):
        n = int(duration * rate_hz)
        a, b = np.array(WAYPOINTS[k]), np.array(WAYPOINTS[k + 1])
        last = k == len(SEGMENT_S) - 1
        for i in range(n + 1 if last else n):
            u = i / n
            p = a + (b - a) * (10 * u**3 - 15 * u**4 + 6 * u**5)
            gripper = "0.04" if k == 0 else ""  # empty: keep the opening (closed below)
            if k == 1 and i == 0:
                gripper = "0.0"
            rows.append(
                ",".join(
                    [f"{t0 + duration * u:.4f}", *(f"{v:.6f}" for v in p), *map(str, DOWN), gripper]
                )
            )
            poses.append([*p, *DOWN])
        t0 += duration
    path.write_text("\n".join(rows) + "\n")
    return np.array(poses)


def test_teach_store_adapt_execute(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path_csv = tmp_path / "sweep.csv"
    path = write_path(path_csv)
    with running_stack(tmp_path, ["--mode", "solve"]) as stack:
        robot = start("services.robot", ["--connect", stack.endpoint], tmp_path / "robot.log")
        stack.services["robot"] = robot
        session, hub = stack.session, ["--connect", stack.endpoint]
        wait_for_token(session, TOPICS.alive("robot"), START_TIMEOUT_S)
        store_and_load(session, example())  # the engine's scene: where cup and tray are

        # Teach: bring the arm to the start, record the guided path, store it.
        assert pbd(["guide", str(path_csv), "--to-start", *hub]) == 0, stack.logs()
        assert pbd(["teach", "start", "sweep", *hub]) == 0, stack.logs()
        assert pbd(["guide", str(path_csv), *hub]) == 0, stack.logs()
        capsys.readouterr()
        assert pbd(["teach", "stop", *hub]) == 0, stack.logs()
        assert "stored sweep version 1" in capsys.readouterr().out
        taught = request(session, TOPICS.demostore("get"), DemoRef("sweep"), DemonstrationMsg)
        assert [r.id for r in taught.references] == ["cup", "tray"]
        duration = float(taught.times[-1])
        assert sum(SEGMENT_S) - 0.1 < duration < sum(SEGMENT_S) + 0.3  # still ends trimmed
        assert taught.times.size > 150  # recorded at ~100 Hz
        for got, want in ((taught.poses[0], path[0]), (taught.poses[-1], path[-1])):
            assert np.linalg.norm(got[:3] - want[:3]) < 1e-3
        assert taught.gripper is not None and taught.gripper[0] == pytest.approx(0.04)
        assert taught.gripper[-1] == pytest.approx(0.0)

        # Adapt: load the taught demonstration, move cup and tray 3 cm, wait for convergence.
        assert pbd(["engine", "load", "sweep", *hub]) == 0
        collector = Collector(session)
        shift = np.array([0.03, 0.03, 0.0, 0.0, 0.0, 0.0, 0.0])  # [m]; orientations kept
        refs = tuple(ReferenceEntry(r.id, r.pose + shift, r.radius) for r in taught.references)
        publish_scene(session, SceneUpdate(refs, time.time(), 1))
        adapted = collector.converged(1, timeout_s=20.0)
        collector.close()
        assert adapted.demo_name == "sweep"
        # The end follows the tray (the robot would not get there by staying where it was).
        assert np.linalg.norm(adapted.poses[-1, :3] - (taught.poses[-1, :3] + shift[:3])) < 0.01
        assert np.linalg.norm(adapted.poses[-1, :3] - taught.poses[-1, :3]) > 0.03

        # Execute: the tool ends at the adapted trajectory's last pose (IK accuracy). The robot
        # rests at the end of the taught path, so the adapted trajectory starts there and must
        # cross back in the demonstrated time of its first samples: the robot slows those down.
        capsys.readouterr()
        assert pbd(["robot", "execute", *hub]) == 0, stack.logs()
        assert "slowed down for the joints' speed limits" in capsys.readouterr().out
        state = Cell(session, TOPICS, 5.0, None).robot.state()
        end = adapted.poses[-1]
        assert np.linalg.norm(state.tool_pose[:3] - end[:3]) <= 1e-4
        assert float(quat_angle(state.tool_pose[3:], end[3:])) <= math.radians(0.1)
        robot.stop(signal.SIGINT, timeout_s=2.0)


@pytest.mark.parametrize(
    "argv",
    [
        ["robot", "state"],
        ["robot", "execute"],
        ["robot", "stop"],
        ["teach", "start", "x"],
        ["teach", "stop"],
        ["guide", "{csv}"],
    ],
    ids=lambda a: " ".join(a[:2]),
)
def test_without_a_hub_each_command_says_so_in_one_line(
    argv: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "p.csv"
    write_path(path)
    nobody = f"tcp/127.0.0.1:{free_port()}"
    args = [a.replace("{csv}", str(path)) for a in argv]
    assert pbd([*args, "--connect", nobody, "--connect-timeout", "0.3"]) == 2
    err = capsys.readouterr().err
    assert err == f"pbd: error: no hub at {nobody} (start it with make up)\n"
