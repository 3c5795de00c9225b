"""The robot never starts, nor goes on with, a motion resting on a lost or stale reference."""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from services.robot.config import RobotConfig
from services.robot.core import RobotCore, Tick
from shared.contract.messages import AdaptedTrajectory, ReferenceState, RobotCommand
from shared.robot import DriverState, Motion

POSE = np.array([0.45, 0.0, 0.35, 0.0, 1.0, 0.0, 0.0])
N = 5  # samples, one per second


def trajectory(seq: int, *refs: ReferenceState) -> AdaptedTrajectory:
    poses = np.tile(POSE, (N, 1))
    times = np.arange(float(N))
    return AdaptedTrajectory("d", times, poses, 1, 0.0, 0.0, True, seq, 1.0, 1.0, references=refs)


def cup(state: str = "current", since: float | None = None) -> ReferenceState:
    return ReferenceState("cup", state, since, start=0.0, end=2.0)  # grasped by t = 2 s


def tray() -> ReferenceState:
    return ReferenceState("tray", "current", None, start=3.0, end=4.0)


def at(sample: int, t: float) -> DriverState:
    return DriverState(np.zeros(7), POSE, 0.0, t, Motion.EXECUTING, float(sample), sample)


def executing(core: RobotCore) -> None:
    core.on_trajectory(trajectory(1, cup(), tray()), 0.0)
    job = core.on_command(RobotCommand("execute", 1, 1.0, "d", 1), 0.0)
    assert job is not None and job.trajectory is not None
    core.started(job, 4.0, 0.0)


def test_an_execute_resting_on_a_lost_cup_is_refused_with_its_age() -> None:
    core = RobotCore(RobotConfig())
    core.on_trajectory(trajectory(2, cup("lost", time.time() - 2.3), tray()), 0.0)
    assert core.on_command(RobotCommand("execute", 1, 1.0, "d", 2), 0.0) is None
    assert core.errors == {"lost_reference": 1}
    assert core.error is not None and core.error.startswith("cup lost 2.")
    assert "s ago: execute 'd' scene 2 rests on it (cup 0.00-2.00 s); not executed" in core.error
    never = trajectory(3, cup("lost"), replace(tray(), state="stale", since=time.time()))
    core.on_trajectory(never, 0.0)
    assert core.on_command(RobotCommand("execute", 2, 1.0, "d", 3), 0.0) is None
    assert core.error is not None and core.error.startswith(
        "cup lost (never seen), tray stale (a newer scene naming it was refused 0.0 s ago)"
    )
    core.on_trajectory(trajectory(4, cup(), tray()), 0.0)  # seen again: it runs
    assert core.on_command(RobotCommand("execute", 3, 1.0, "d", 4), 0.0) is not None


def test_a_reference_lost_before_the_end_of_its_span_stops_the_motion() -> None:
    core = RobotCore(RobotConfig())
    executing(core)
    assert core.tick(at(1, 1.0), 0.1) is Tick.FEED  # t = 1 s: on the way to the grasp
    lost = core.on_trajectory(trajectory(2, cup("lost", time.time() - 1.0), tray()), 0.1)
    assert lost is None  # no retarget onto it
    assert core.errors["lost_reference"] == 1
    assert (
        core.error is not None and "cup lost 1.0 s ago: the motion still rests on it" in core.error
    )
    assert core.error.endswith("stopped at 1.00 s")
    assert core.tick(at(1, 1.01), 0.2) is Tick.TRIP


def test_a_reference_lost_past_its_span_lets_the_motion_finish() -> None:
    core = RobotCore(RobotConfig())
    executing(core)
    assert core.tick(at(3, 3.0), 0.1) is Tick.FEED  # t = 3 s: the cup is in the hand
    core.on_trajectory(trajectory(1, cup("lost", time.time()), tray()), 0.1)
    assert core.tick(at(3, 3.01), 0.2) is Tick.FEED and not core.errors
    # The tray it still has to reach is another matter.
    stale = replace(tray(), state="stale", since=time.time())
    core.on_trajectory(trajectory(1, cup("lost", time.time()), stale), 0.2)
    assert core.tick(at(3, 3.02), 0.3) is Tick.TRIP and core.errors == {"lost_reference": 1}


def test_follow_refuses_a_lost_trajectory_once_not_at_every_publication() -> None:
    core = RobotCore(RobotConfig(follow=True))
    for _ in range(3):
        assert core.on_trajectory(trajectory(1, cup("lost", time.time())), 0.0) is None
    assert core.errors == {"lost_reference": 1}
    assert core.on_trajectory(trajectory(2, cup()), 0.0) is not None


# -- a lost report while the worker holds the job (its IK solving) ---------------------------


def idle(t: float) -> DriverState:
    return DriverState(np.zeros(7), POSE, 0.0, t, Motion.IDLE, None, None)


def test_an_execute_whose_cup_is_lost_while_its_ik_solves_never_moves() -> None:
    core = RobotCore(RobotConfig())
    core.on_trajectory(trajectory(1, cup(), tray()), 0.0)
    job = core.on_command(RobotCommand("execute", 1, 1.0, "d", 1), 0.0)
    assert job is not None  # the worker takes it: IK solving, nothing executing yet
    lost = core.on_trajectory(trajectory(1, cup("lost", time.time() - 1.0), tray()), 0.05)
    assert lost is None and not core.current(job)
    assert core.errors == {"lost_reference": 1}
    assert core.error is not None and core.error.startswith("cup lost 1.0 s ago: execute 'd'")
    assert "scene 1 rests on it (cup 0.00-2.00 s); not executed" in core.error
    assert core.tick(idle(0.06), 0.06) is Tick.TRIP  # the driver's stop supersedes the solve
    assert core.tick(idle(0.07), 0.07) is Tick.IDLE  # once
    # The solve finished before the stop landed: the motion is not ours, the worker stops it.
    assert core.started(job, 4.0, 0.3) is False
    assert core.execution is None
    assert core.status(at(0, 0.31), time.time()).task is None


def test_follow_refuses_the_job_in_flight_once_and_then_follows_the_cup_seen_again() -> None:
    core = RobotCore(RobotConfig(follow=True))
    job = core.on_trajectory(trajectory(1, cup(), tray()), 0.0)
    assert job is not None
    for k in range(3):  # the engine publishes the lost trajectory again and again
        assert core.on_trajectory(trajectory(1, cup("lost", time.time()), tray()), 0.1 * k) is None
    assert core.errors == {"lost_reference": 1} and not core.current(job)
    again = core.on_trajectory(trajectory(2, cup(), tray()), 0.4)  # the cup is back
    assert again is not None and core.current(again)
    # The stop pending for the refused job must not supersede the new one's solve.
    assert core.tick(idle(0.41), 0.41) is Tick.IDLE
    assert core.started(again, 4.0, 0.5) is True


def test_a_job_the_worker_is_done_with_is_not_refused_again() -> None:
    core = RobotCore(RobotConfig())
    core.on_trajectory(trajectory(1, cup(), tray()), 0.0)
    job = core.on_command(RobotCommand("execute", 1, 1.0, "d", 1), 0.0)
    assert job is not None
    core.ended(job)  # infeasible, say: nothing runs, nothing will
    core.on_trajectory(trajectory(1, cup("lost", time.time()), tray()), 0.1)
    assert not core.errors and core.current(job)
    assert core.tick(idle(0.2), 0.2) is Tick.IDLE


def test_a_lost_report_for_another_demonstration_leaves_the_job_alone() -> None:
    core = RobotCore(RobotConfig())
    core.on_trajectory(trajectory(1, cup(), tray()), 0.0)
    job = core.on_command(RobotCommand("execute", 1, 1.0, "d", 1), 0.0)
    assert job is not None
    other = replace(trajectory(1, cup("lost", time.time())), demo_name="other")
    core.on_trajectory(other, 0.1)
    assert not core.errors and core.current(job)
    assert core.started(job, 4.0, 0.2) is True


def test_a_stop_command_while_ik_solves_keeps_the_motion_from_counting_as_ours() -> None:
    core = RobotCore(RobotConfig())
    core.on_trajectory(trajectory(1, cup(), tray()), 0.0)
    job = core.on_command(RobotCommand("execute", 1, 1.0, "d", 1), 0.0)
    assert job is not None
    core.on_command(RobotCommand("stop", 2, 1.0), 0.1)
    assert core.started(job, 4.0, 0.3) is False and core.execution is None


def test_a_restarted_engines_stale_scene_does_not_stop_the_motion_but_refuses_a_new_one() -> None:
    # A resumed engine calls the scene it resumed stale since that scene's source time (1.0 s,
    # the one the motion was adapted to): no news about the world, the motion goes on.
    core = RobotCore(RobotConfig())
    executing(core)
    assert core.tick(at(1, 1.0), 0.1) is Tick.FEED
    unconfirmed = replace(cup(), state="stale", since=1.0)
    resumed = replace(tray(), state="stale", since=1.0)
    core.on_trajectory(trajectory(1, unconfirmed, resumed), 0.1)
    assert core.tick(at(1, 1.01), 0.2) is Tick.FEED and not core.errors
    assert core.on_command(RobotCommand("execute", 50, 1.0, "d", 1), 0.2) is None  # anew
    assert core.errors == {"lost_reference": 1}
    # A newer scene refused (since 2.0 s, after the motion's scene): it stops.
    core.on_trajectory(trajectory(1, replace(unconfirmed, since=2.0), tray()), 0.3)
    assert core.tick(at(1, 1.02), 0.3) is Tick.TRIP
