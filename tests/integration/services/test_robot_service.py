"""The robot service over real Zenoh: state rate, execute, stop, watchdog, refusals, exit.

One hub and one robot service (sim backend) serve the whole module; this test process plays the
engine (it publishes ``engine/trajectory`` and answers its queryable) and the operator. Every
test starts from wherever the previous one left the arm: trajectories begin at the current pose.
"""

from __future__ import annotations

import math
import signal
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pytest
import zenoh
from scenes import example
from service_procs import (
    START_TIMEOUT_S,
    Service,
    client_session,
    first_message,
    free_port,
    start,
    wait_until,
)

from services.robot.guide import READY_POSE
from shared.cli.main import main as pbd
from shared.contract.codec import encode
from shared.contract.lineage import LineageStamper, trajectory_digest
from shared.contract.messages import AdaptedTrajectory, RobotCommand, RobotState
from shared.contract.robot_api import RobotStatus
from shared.contract.session import has_subscribers, request, wait_for_token
from shared.contract.topics import Topics
from shared.engine.pose import quat_angle

TOPICS = Topics()
ENGINE = LineageStamper()  # this test process plays one engine session: one lineage
POS_TOL = 1e-4  # [m] the driver's IK accuracy
ANG_TOL = math.radians(0.1)


@dataclass
class Robot:
    """The running robot service and a session playing the engine and the operator."""

    endpoint: str
    session: zenoh.Session
    service: Service
    trajectory: AdaptedTrajectory | None = None  # what our engine queryable answers

    def status(self) -> RobotStatus:
        return request(self.session, TOPICS.robot_status(), None, RobotStatus, 5.0)

    def state(self) -> RobotState:
        return first_message(self.session, TOPICS.robot_state(), RobotState, 5.0, "a robot state")

    def wait(self, done: object, what: str, timeout_s: float = 10.0) -> RobotStatus:
        seen: list[RobotStatus] = []

        def check() -> bool:
            seen.append(self.status())
            return bool(done(seen[-1]))  # type: ignore[operator]

        wait_until(check, timeout_s, what, poll_s=0.02)
        return seen[-1]


@pytest.fixture(scope="module")
def robot(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Robot]:
    tmp: Path = tmp_path_factory.mktemp("robot")
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    hub = start("services.hub", ["--listen", endpoint], tmp / "hub.log")
    service: Service | None = None
    try:
        wait_until(lambda: "hub ready" in hub.log_text(), START_TIMEOUT_S, "the hub")
        service = start("services.robot", ["--connect", endpoint], tmp / "robot.log")
        with client_session(endpoint) as session:
            wait_for_token(session, TOPICS.alive("robot"), START_TIMEOUT_S)
            bot = Robot(endpoint, session, service)

            def answer(query_: zenoh.Query) -> None:
                with query_:
                    if bot.trajectory is not None:
                        query_.reply(TOPICS.adapted_trajectory(), encode(bot.trajectory))

            with session.declare_queryable(TOPICS.adapted_trajectory(), answer):
                yield bot
        # SIGINT → the service exits within 2 s (Service.stop fails the test otherwise).
        assert service.stop(signal.SIGINT, timeout_s=2.0) < 2.0
        assert service.proc.returncode == 0, service.log_text()
    finally:
        for proc in (service, hub):
            if proc is not None:
                proc.kill()


def line(
    start_pose: np.ndarray, offset: tuple[float, float, float], duration_s: float, seq: int
) -> AdaptedTrajectory:
    """A converged trajectory moving the tool by ``offset`` [m] in ``duration_s`` (min-jerk)."""
    n = int(duration_s * 50) + 1
    u = np.linspace(0.0, 1.0, n)
    s = 10 * u**3 - 15 * u**4 + 6 * u**5
    poses = np.tile(start_pose, (n, 1))
    poses[:, :3] += np.outer(s, offset)
    times = np.linspace(0.0, duration_s, n)
    now = time.time()
    return ENGINE.stamp(
        AdaptedTrajectory("line", times, poses, 10, 0.0, 0.0, True, seq, now, now), 1
    )


def publish_trajectory(robot: Robot, traj: AdaptedTrajectory) -> None:
    """Publish ``traj`` as the engine does and wait until the robot holds it (answer too)."""
    robot.trajectory = traj
    with robot.session.declare_publisher(TOPICS.adapted_trajectory()) as pub:
        wait_until(lambda: has_subscribers(pub), START_TIMEOUT_S, "the robot's subscriber")
        pub.put(encode(traj))


def command(robot: Robot, action: str, seq: int, traj: AdaptedTrajectory | None = None) -> None:
    with robot.session.declare_publisher(TOPICS.robot_command()) as pub:
        wait_until(lambda: has_subscribers(pub), START_TIMEOUT_S, "the robot's subscriber")
        name, scene = (traj.demo_name, traj.scene_seq) if traj is not None else (None, None)
        pub.put(encode(RobotCommand(action, seq, time.time(), name, scene)))


def assert_at(pose: np.ndarray, want: np.ndarray) -> None:
    assert float(np.linalg.norm(pose[:3] - want[:3])) <= POS_TOL, (pose, want)
    assert float(quat_angle(pose[3:], want[3:])) <= ANG_TOL, (pose, want)


def test_state_is_published_at_the_configured_rate(robot: Robot) -> None:
    arrivals: list[float] = []
    with robot.session.declare_subscriber(
        TOPICS.robot_state(), lambda _s: arrivals.append(time.monotonic())
    ):
        wait_until(lambda: len(arrivals) > 5, 5.0, "robot states")
        first = len(arrivals)
        t0 = time.monotonic()
        wait_until(lambda: time.monotonic() - t0 >= 1.0, 2.0, "a one-second window")
        count = len(arrivals) - first
    assert 70 <= count <= 130, f"{count} states in 1 s at 100 Hz"
    state = robot.state()
    assert state.joint_positions.shape == (7,)
    assert state.gripper is not None
    assert abs(state.source_time - time.time()) < 1.0


def test_pbd_robot_execute_reaches_the_last_pose(
    robot: Robot, capsys: pytest.CaptureFixture[str]
) -> None:
    start_pose = robot.state().tool_pose
    traj = line(start_pose, (0.05, 0.08, -0.05), 1.0, seq=1)
    publish_trajectory(robot, traj)
    assert pbd(["robot", "execute", "--connect", robot.endpoint]) == 0, capsys.readouterr()
    status = robot.status()
    assert (status.motion, status.task, status.demo_name) == ("finished", "execute", "line")
    assert_at(robot.state().tool_pose, traj.poses[-1])


def test_a_stop_command_freezes_the_arm_and_renewals_do_not_restart_it(robot: Robot) -> None:
    traj = line(robot.state().tool_pose, (0.0, -0.15, 0.0), 3.0, seq=2)
    publish_trajectory(robot, traj)
    stop_renewing = threading.Event()
    sent: list[int] = []

    def renew() -> None:  # the dead man's switch, as pbd robot execute holds it
        seq = 100
        while not stop_renewing.wait(0.1):
            command(robot, "execute", seq, traj)
            sent.append(seq)
            seq += 1

    renewer = threading.Thread(target=renew, daemon=True)
    renewer.start()
    try:
        robot.wait(lambda s: s.motion == "executing" and s.scene_seq == 2, "the execution")
        wait_until(lambda: (robot.status().progress or 0.0) > 0.5, 5.0, "some progress")
        command(robot, "stop", 200)
        status = robot.wait(lambda s: s.motion == "stopped", "the stop")
        held = robot.state().tool_pose
        after_stop = len(sent)
        wait_until(lambda: len(sent) >= after_stop + 3, 5.0, "three renewals after the stop")
        assert robot.status().motion == "stopped"
    finally:
        stop_renewing.set()
        renewer.join(2.0)
    assert status.progress is not None and status.progress < 2.5
    assert float(np.linalg.norm(held[:3] - traj.poses[-1][:3])) > 0.02  # stopped on the way
    np.testing.assert_allclose(robot.state().tool_pose, held, atol=1e-9)  # and it stays


def test_the_watchdog_stops_an_execute_that_is_not_renewed(robot: Robot) -> None:
    traj = line(robot.state().tool_pose, (0.0, 0.15, 0.05), 3.0, seq=3)
    publish_trajectory(robot, traj)
    before = robot.status().errors.get("watchdog", 0)
    sent = time.monotonic()
    command(robot, "execute", 300, traj)  # once: nobody renews it
    status = robot.wait(lambda s: s.motion == "watchdog", "the watchdog", timeout_s=5.0)
    assert time.monotonic() - sent < 2.0  # 0.5 s watchdog, plus IK and polling
    assert status.errors["watchdog"] == before + 1
    assert "no execute command for 0.5 s" in (status.error or "")
    assert float(np.linalg.norm(robot.state().tool_pose[:3] - traj.poses[-1][:3])) > 0.02


def test_an_infeasible_trajectory_is_reported_and_not_executed(robot: Robot) -> None:
    demo = example()
    far = demo.poses.copy()
    far[:, 0] += 1.0  # the bundled pick-and-place a metre farther out: beyond this arm's reach
    now = time.time()
    traj = AdaptedTrajectory(demo.name, demo.times, far, 1, 0.0, 0.0, True, 4, now, now)
    publish_trajectory(robot, traj)
    held = robot.state().tool_pose
    before = robot.status().errors.get("infeasible", 0)
    assert pbd(["robot", "execute", "--connect", robot.endpoint]) == 1
    status = robot.status()
    assert status.errors["infeasible"] == before + 1
    assert "unreachable" in (status.error or "") and "pick_place" in (status.error or "")
    assert status.motion != "executing"
    np.testing.assert_allclose(robot.state().tool_pose, held, atol=1e-9)


def test_a_newer_converged_trajectory_retargets_the_running_execution(robot: Robot) -> None:
    start_pose = robot.state().tool_pose
    first = line(start_pose, (0.0, 0.12, 0.0), 2.0, seq=5)
    publish_trajectory(robot, first)
    done = threading.Event()

    def renew() -> None:
        seq = 400
        while not done.wait(0.1):
            command(robot, "execute", seq, first)  # the operator holds the first command
            seq += 1

    renewer = threading.Thread(target=renew, daemon=True)
    renewer.start()
    try:
        robot.wait(lambda s: s.motion == "executing" and s.scene_seq == 5, "the execution")
        wait_until(lambda: (robot.status().progress or 0.0) > 0.6, 5.0, "some progress")
        second = line(start_pose, (0.0, 0.12, -0.06), 2.0, seq=6)  # same time axis, lower end
        publish_trajectory(robot, second)
        status = robot.wait(lambda s: s.motion == "finished", "the end", timeout_s=10.0)
    finally:
        done.set()
        renewer.join(2.0)
    assert (status.task, status.scene_seq, status.started_by) == ("execute", 6, 400)
    assert_at(robot.state().tool_pose, second.poses[-1])


def forge(robot: Robot, traj: AdaptedTrajectory) -> None:
    """Publish ``traj`` on the engine's key as a stranger does (not what the engine answers)."""
    with robot.session.declare_publisher(TOPICS.adapted_trajectory()) as pub:
        wait_until(lambda: has_subscribers(pub), START_TIMEOUT_S, "the robot's subscriber")
        pub.put(encode(traj))


def execute_in_background(robot: Robot, result: dict[str, int]) -> threading.Thread:
    """``pbd robot execute`` held by an operator, in a thread (its code lands in ``result``)."""

    def operator() -> None:
        result["code"] = pbd(["robot", "execute", "--connect", robot.endpoint])

    thread = threading.Thread(target=operator, daemon=True)
    thread.start()
    return thread


def test_a_forged_trajectory_during_pbd_robot_execute_does_not_retarget_it(
    robot: Robot, capsys: pytest.CaptureFixture[str]
) -> None:
    start_pose = robot.state().tool_pose
    genuine = line(start_pose, (0.0, 0.10, 0.0), 2.0, seq=7)
    publish_trajectory(robot, genuine)
    before = robot.status().errors.get("lineage", 0)
    result: dict[str, int] = {}
    operator = execute_in_background(robot, result)
    try:
        robot.wait(lambda s: s.motion == "executing" and s.scene_seq == 7, "the execution")
        wait_until(lambda: (robot.status().progress or 0.0) > 0.4, 5.0, "some progress")
        # The attack: a converged trajectory of the same demonstration, newer scene,
        # ending elsewhere; then one that copies the engine's session with a made-up parent.
        now = time.time()
        far = genuine.poses.copy()
        far[:, 2] -= np.linspace(0.0, 0.08, far.shape[0])
        forged = AdaptedTrajectory("line", genuine.times, far, 10, 0.0, 0.0, True, 8, now, now)
        forge(robot, forged)
        forge(robot, replace(forged, session=genuine.session, seq=99, parent="0" * 64))
        robot.wait(lambda s: s.errors.get("lineage", 0) == before + 2, "both refused")
    finally:
        operator.join(15.0)
    out = capsys.readouterr().out
    assert result.get("code") == 0, out
    prefix = trajectory_digest(genuine)[:12]
    assert f"finished trajectory {genuine.seq} (sha256 {prefix})" in out, out
    assert "refused 2 trajectory message(s)" in out
    status = robot.status()
    assert (status.digest, status.approved) == (trajectory_digest(genuine),) * 2
    assert status.scene_seq == 7 and status.end_pose is not None
    assert_at(robot.state().tool_pose, genuine.poses[-1])
    assert pbd(["robot", "state", "--connect", robot.endpoint]) == 0
    assert f"trajectory {genuine.seq} (sha256 {prefix}) ends at" in capsys.readouterr().out


def test_a_fork_of_the_engines_lineage_stops_the_arm_and_pbd_does_not_say_finished(
    robot: Robot, capsys: pytest.CaptureFixture[str]
) -> None:
    start_pose = robot.state().tool_pose
    genuine = line(start_pose, (0.0, -0.10, 0.0), 2.5, seq=9)
    publish_trajectory(robot, genuine)
    result: dict[str, int] = {}
    operator = execute_in_background(robot, result)
    try:
        robot.wait(lambda s: s.motion == "executing" and s.scene_seq == 9, "the execution")
        wait_until(lambda: (robot.status().progress or 0.0) > 0.3, 5.0, "some progress")
        # A stranger who reads the traffic names the running trajectory as parent: joined ...
        far = genuine.poses.copy()
        far[:, 2] -= np.linspace(0.0, 0.08, far.shape[0])
        lookalike = replace(genuine, poses=far, scene_seq=10, seq=(genuine.seq or 0) + 1)
        forge(robot, replace(lookalike, parent=trajectory_digest(genuine)))
        robot.wait(lambda s: s.scene_seq == 10, "the stranger's trajectory joined")
        # ... until the engine's own next one names the same parent: a fork, the arm stops.
        publish_trajectory(robot, line(start_pose, (0.0, -0.10, 0.02), 2.5, seq=10))
        status = robot.wait(lambda s: s.motion == "stopped", "the arm stopped")
    finally:
        operator.join(15.0)
    out = capsys.readouterr()
    assert result.get("code") == 1, out
    assert "finished" not in out.out
    assert "two trajectories claim the engine's session" in out.err
    assert "two trajectories claim" in (status.error or "")


def test_follow_executes_each_converged_scene_once(robot: Robot, tmp_path: Path) -> None:
    topics = Topics("pbd/follow")  # a second robot on the same hub, under its own prefix
    args = ["--connect", robot.endpoint, "--prefix", topics.prefix, "--follow"]
    follower = start("services.robot", [*args, "--follow-watchdog", "10"], tmp_path / "f.log")
    try:
        wait_for_token(robot.session, topics.alive("robot"), START_TIMEOUT_S)

        def finished(seq: int) -> bool:
            s = request(robot.session, topics.robot_status(), None, RobotStatus, 5.0)
            return (s.motion, s.task, s.scene_seq) == ("finished", "follow", seq)

        with robot.session.declare_publisher(topics.adapted_trajectory()) as pub:
            wait_until(lambda: has_subscribers(pub), START_TIMEOUT_S, "the follower")
            first = line(READY_POSE, (0.0, 0.05, 0.0), 0.5, seq=1)
            pub.put(encode(replace(first, converged=False)))  # not converged: not followed
            pub.put(encode(first))
            wait_until(lambda: finished(1), 10.0, "the first trajectory followed")
            pub.put(encode(first))  # the same scene again: not executed twice
            second = line(first.poses[-1], (0.0, 0.0, 0.05), 0.5, seq=2)
            pub.put(encode(second))
            wait_until(lambda: finished(2), 10.0, "the second trajectory followed")
        starts = follower.log_text().count("follow 'line' scene")
        assert starts == 2, follower.log_text()
    finally:
        follower.stop(signal.SIGINT, timeout_s=2.0)


def test_pbd_robot_recover_is_answered_by_a_simulated_arm_with_nothing_to_recover(
    robot: Robot, capsys: pytest.CaptureFixture[str]
) -> None:
    capsys.readouterr()
    assert pbd(["robot", "recover", "--connect", robot.endpoint]) == 0
    out = capsys.readouterr().out
    assert "nothing to recover: a simulated arm has no error states" in out, out
