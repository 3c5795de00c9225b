"""The robot service's decisions without Zenoh: renewals, watchdog, follow, teaching trims."""

from __future__ import annotations

import numpy as np
import pytest

from services.robot.config import RobotConfig
from services.robot.core import Job, RobotCore, Tick
from services.robot.recorder import Recorder, TeachError
from shared.contract.lineage import LineageStamper
from shared.contract.messages import AdaptedTrajectory, RobotCommand
from shared.robot import DriverState, Motion, ToolTrajectory

POSE = np.array([0.45, 0.0, 0.35, 0.0, 1.0, 0.0, 0.0])


def state(t: float, motion: Motion = Motion.EXECUTING, pose: np.ndarray = POSE) -> DriverState:
    return DriverState(np.zeros(7), pose, 0.0, t, motion, None, None)


def trajectory(
    seq: int, converged: bool = True, name: str = "d", dz: float = 0.0
) -> AdaptedTrajectory:
    poses = np.tile(POSE, (3, 1))
    poses[-1, 2] += dz  # [m] a different end: a different digest
    return AdaptedTrajectory(name, np.arange(3.0), poses, 1, 0.0, 0.0, converged, seq, 1.0, 1.0)


def execute(seq: int, scene: int = 1) -> RobotCommand:
    return RobotCommand("execute", seq, 1.0, "d", scene)


def run(core: RobotCore, job: Job | None, now: float) -> Job:
    assert job is not None and core.current(job)
    core.started(job, 2.0, now)
    return job


def test_a_renewed_execute_only_feeds_and_a_silent_operator_trips_the_watchdog() -> None:
    core = RobotCore(RobotConfig(watchdog_s=0.5))
    core.on_trajectory(trajectory(1), 0.0)
    run(core, core.on_command(execute(10), 0.0), 0.0)
    assert core.on_command(execute(11), 0.3) is None  # the same command again: a renewal
    assert core.tick(state(0.7), 0.7) is Tick.FEED  # 0.4 s after the renewal
    assert core.tick(state(0.81), 0.81) is Tick.TRIP  # 0.51 s after it
    assert core.status(state(0.82, Motion.STOPPED), 2.0).motion == "watchdog"
    assert core.errors["watchdog"] == 1
    assert core.on_command(execute(12), 1.0) is None  # a late renewal does not restart it
    again = core.on_command(execute(5000), 2.0)  # a new request (its seq does not follow)
    assert again is not None and again.trajectory is not None and again.command_seq == 5000


def test_a_stop_drops_queued_jobs_and_a_new_key_is_a_new_job() -> None:
    core = RobotCore(RobotConfig())
    core.on_trajectory(trajectory(1), 0.0)
    queued = core.on_command(execute(1), 0.0)
    assert queued is not None and queued.trajectory is not None
    core.on_command(RobotCommand("stop", 2, 1.0), 0.1)
    assert not core.current(queued)
    assert core.on_command(execute(2), 0.15) is None  # a renewal in flight: no restart
    lookup = core.on_command(execute(3, scene=7), 0.2)  # a scene the robot has not seen
    assert lookup is not None and lookup.trajectory is None
    assert core.resolve(lookup, trajectory(1)) is None  # the engine has another one
    assert core.errors["unknown_trajectory"] == 1


def test_guiding_has_no_remote_watchdog_and_is_not_retargeted() -> None:
    core = RobotCore(RobotConfig(follow=True))
    path = ToolTrajectory(np.arange(2.0), np.tile(POSE, (2, 1)))
    run(core, core.guide_job("path", path, reply=None), 0.0)
    assert core.tick(state(100.0), 100.0) is Tick.FEED
    assert core.on_trajectory(trajectory(2), 100.0) is None


def test_follow_runs_each_converged_scene_once_and_retargets_to_newer_ones() -> None:
    core = RobotCore(RobotConfig(follow=True, follow_watchdog_s=3.0))
    engine = LineageStamper()
    assert core.on_trajectory(engine.stamp(trajectory(1, converged=False), "d"), 0.0) is None
    job = run(core, core.on_trajectory(engine.stamp(trajectory(1), "d"), 0.0), 0.0)
    assert job.task == "follow"
    newer = core.on_trajectory(engine.stamp(trajectory(2, dz=0.01), "d"), 1.0)
    assert newer is not None and newer.retarget
    assert core.tick(state(3.9), 3.9) is Tick.FEED  # 2.9 s after the engine's last message
    core.tick(state(4.0, Motion.FINISHED), 4.0)
    assert core.on_trajectory(trajectory(1), 5.0) is None  # the scene it already ran
    assert core.on_trajectory(trajectory(3), 5.0) is not None


def test_a_recording_loses_its_still_ends_and_starts_at_zero() -> None:
    rec = Recorder("r", (), max_samples=100)
    for i in range(20):
        x = 0.45 + 0.01 * min(max(i - 5, 0), 10)  # still for 5 samples, moving, then still
        rec.add(10.0 + 0.01 * i, np.array([x, *POSE[1:]]), 0.04)
    demo = rec.demonstration()
    # Kept: the last still sample before the motion (i = 5) to the first after it (i = 15).
    assert demo.times[0] == 0.0 and demo.times.size == 11
    assert demo.poses[0, 0] == pytest.approx(0.45) and demo.poses[-1, 0] == pytest.approx(0.55)
    with pytest.raises(TeachError, match="need at least 2"):
        Recorder("short", (), 10).demonstration()
