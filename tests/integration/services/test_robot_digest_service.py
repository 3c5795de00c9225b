"""The real robot service with ``--require-digest`` refuses an execute naming no digest.

A hub and the robot service run as processes on a free loopback port; this test plays the
engine (a converged trajectory, published and served as the latest) and the operator.
"""

from __future__ import annotations

import signal
import time
from pathlib import Path

import numpy as np
import zenoh
from service_procs import (
    START_TIMEOUT_S,
    Service,
    client_session,
    first_message,
    free_port,
    start,
    wait_until,
)

from shared.contract.codec import encode
from shared.contract.lineage import LineageStamper, trajectory_digest
from shared.contract.messages import AdaptedTrajectory, RobotCommand, RobotState
from shared.contract.robot_api import RobotStatus
from shared.contract.session import has_subscribers, request, wait_for_token
from shared.contract.topics import Topics

TOPICS = Topics()


def _status(session: zenoh.Session) -> RobotStatus:
    return request(session, TOPICS.robot_status(), None, RobotStatus, 5.0)


def _pose(session: zenoh.Session) -> np.ndarray:
    return first_message(session, TOPICS.robot_state(), RobotState, 5.0, "a robot state").tool_pose


def _line(start_pose: np.ndarray) -> AdaptedTrajectory:
    """A converged 2 s trajectory moving the tool 10 cm along y."""
    times = np.linspace(0.0, 2.0, 101)
    poses = np.tile(start_pose, (times.size, 1))
    poses[:, 1] += np.linspace(0.0, 0.1, times.size)
    now = time.time()
    traj = AdaptedTrajectory("line", times, poses, 10, 0.0, 0.0, True, 5, now, now)
    return LineageStamper().stamp(traj, 1)


def _put(session: zenoh.Session, key: str, payload: bytes) -> None:
    with session.declare_publisher(key) as pub:
        wait_until(lambda: has_subscribers(pub), START_TIMEOUT_S, f"a subscriber of {key}")
        pub.put(payload)


def test_an_execute_without_a_digest_is_refused_counted_and_logged(tmp_path: Path) -> None:
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    hub = start("services.hub", ["--listen", endpoint], tmp_path / "hub.log")
    robot: Service | None = None
    try:
        wait_until(lambda: "hub ready" in hub.log_text(), START_TIMEOUT_S, "the hub")
        args = ["--connect", endpoint, "--require-digest"]
        robot = start("services.robot", args, tmp_path / "robot.log")
        with client_session(endpoint) as session:
            wait_for_token(session, TOPICS.alive("robot"), START_TIMEOUT_S)
            held = _pose(session)
            traj = _line(held)

            def answer(query_: zenoh.Query) -> None:  # the engine's latest, for a lookup
                with query_:
                    query_.reply(TOPICS.adapted_trajectory(), encode(traj))

            with session.declare_queryable(TOPICS.adapted_trajectory(), answer):
                _put(session, TOPICS.adapted_trajectory(), encode(traj))
                bare = RobotCommand("execute", 1, time.time(), traj.demo_name, traj.scene_seq)
                _put(session, TOPICS.robot_command(), encode(bare))
                wait_until(
                    lambda: _status(session).errors.get("no_digest", 0) == 1,
                    5.0,
                    "the refusal counted",
                )
                status = _status(session)
                assert status.motion == "idle" and status.started_by is None
                assert "names no trajectory digest" in (status.error or "")
                np.testing.assert_allclose(_pose(session), held, atol=1e-9)  # it did not move
                assert "refused: it names no trajectory digest" in robot.log_text()

                named = RobotCommand(
                    "execute",
                    2,
                    time.time(),
                    traj.demo_name,
                    traj.scene_seq,
                    digest=trajectory_digest(traj),
                )
                _put(session, TOPICS.robot_command(), encode(named))
                wait_until(lambda: _status(session).started_by == 2, 5.0, "the named execute")
                assert _status(session).errors.get("no_digest", 0) == 1
        assert robot.stop(signal.SIGINT, timeout_s=2.0) < 2.0
    finally:
        for proc in (robot, hub):
            if proc is not None:
                proc.kill()
