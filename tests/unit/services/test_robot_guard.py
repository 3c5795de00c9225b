"""The robot's own guard without Zenoh: digests, lineage stamps, what joins a running motion."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from services.robot.config import RobotConfig
from services.robot.core import Job, RobotCore, Tick
from shared.contract.codec import decode, encode
from shared.contract.fields import InvalidMessage
from shared.contract.lineage import LineageStamper, trajectory_digest
from shared.contract.messages import AdaptedTrajectory, RobotCommand
from shared.robot import DriverState, Motion

POSE = np.array([0.45, 0.0, 0.35, 0.0, 1.0, 0.0, 0.0])


def state(t: float, motion: Motion = Motion.EXECUTING) -> DriverState:
    return DriverState(np.zeros(7), POSE, 0.0, t, motion, None, None)


def line(dz: float, scene: int = 1, converged: bool = True) -> AdaptedTrajectory:
    """A 3-sample trajectory whose end is ``dz`` [m] above the start (its content)."""
    poses = np.tile(POSE, (3, 1))
    poses[-1, 2] += dz
    return AdaptedTrajectory("d", np.arange(3.0), poses, 1, 0.0, 0.0, converged, scene, 1.0, 1.0)


def approve(msg: AdaptedTrajectory, seq: int) -> RobotCommand:
    """The execute command ``pbd robot execute`` sends for ``msg``."""
    return RobotCommand(
        "execute", seq, 1.0, msg.demo_name, msg.scene_seq, trajectory_digest(msg), msg.seq
    )


def started(core: RobotCore, job: Job | None, now: float = 0.0) -> Job:
    assert job is not None and job.trajectory is not None and core.current(job)
    core.started(job, 2.0, now)
    core.tick(state(now), now)
    return job


def test_the_digest_covers_times_poses_and_gripper_and_nothing_else() -> None:
    msg = line(0.01)
    digest = trajectory_digest(msg)
    assert len(digest) == 64 and digest == trajectory_digest(replace(msg, iteration=7))
    assert digest == trajectory_digest(replace(msg, publish_time=99.0, scene_seq=5))
    assert digest != trajectory_digest(line(0.0100001))
    assert digest != trajectory_digest(replace(msg, times=np.array([0.0, 1.0, 2.5])))
    assert digest != trajectory_digest(replace(msg, gripper=np.zeros(3)))


def test_the_stamp_numbers_distinct_trajectories_and_chains_the_converged_ones() -> None:
    engine = LineageStamper("s")
    a = engine.stamp(line(0.0, converged=False), "demo v1")
    assert (a.session, a.seq, a.parent) == ("s", 1, "")
    b = engine.stamp(line(0.01), "demo v1")
    assert (b.seq, b.parent) == (2, "")  # the first converged one: no parent yet
    again = engine.stamp(line(0.01), "demo v1")  # republished or queried: the same stamp
    assert (again.seq, again.parent) == (2, "")
    c = engine.stamp(line(0.02), "demo v1")
    assert (c.seq, c.parent) == (3, trajectory_digest(b))
    reloaded = engine.stamp(line(0.03), "demo v2")  # a load starts a new chain
    assert (reloaded.seq, reloaded.parent) == (4, "")
    assert LineageStamper().session != LineageStamper().session


def test_lineage_fields_round_trip_and_old_commands_still_decode() -> None:
    msg = LineageStamper("s").stamp(line(0.01), "d")
    back = decode(encode(msg), AdaptedTrajectory)
    assert (back.session, back.seq, back.parent) == ("s", 1, "")
    cmd = decode(encode(approve(msg, 3)), RobotCommand)
    assert (cmd.digest, cmd.trajectory_seq) == (trajectory_digest(msg), 1)
    old = RobotCommand("execute", 4, 1.0, "d", 1)  # a sender that predates the digest
    assert decode(encode(old), RobotCommand).digest is None
    with pytest.raises(InvalidMessage, match="digest: expected 64 lower-case hex"):
        RobotCommand("execute", 5, 1.0, "d", 1, "not-a-digest")


def test_an_execute_runs_the_trajectory_it_names_not_a_later_one_of_the_same_scene() -> None:
    core = RobotCore(RobotConfig())
    engine = LineageStamper("s")
    genuine = engine.stamp(line(0.01), "d")
    core.on_trajectory(genuine, 0.0)
    core.on_trajectory(line(0.2), 0.0)  # a stranger's, same demonstration and scene, later
    job = started(core, core.on_command(approve(genuine, 10), 0.0))
    np.testing.assert_array_equal(job.trajectory.poses if job.trajectory else [], genuine.poses)
    status = core.status(state(0.1), 1.0)
    assert status.digest == status.approved == trajectory_digest(genuine)
    assert status.trajectory_seq == 1 and status.end_pose is not None
    np.testing.assert_array_equal(status.end_pose, genuine.poses[-1])


def test_a_looked_up_trajectory_must_have_the_named_digest() -> None:
    core = RobotCore(RobotConfig())
    genuine = LineageStamper("s").stamp(line(0.01), "d")
    lookup = core.on_command(approve(genuine, 10), 0.0)  # the robot never received it
    assert lookup is not None and lookup.trajectory is None
    assert core.resolve(lookup, line(0.2)) is None  # someone else answered the query
    assert core.errors["unknown_trajectory"] == 1
    assert "unknown_trajectory" in core.errors and core.error is not None
    assert trajectory_digest(genuine)[:12] in core.error
    again = core.on_command(approve(genuine, 20), 1.0)
    assert again is not None and again.trajectory is None
    resolved = core.resolve(again, genuine)
    assert resolved is not None and resolved.digest == trajectory_digest(genuine)


def test_only_a_descendant_of_the_running_trajectory_joins_it() -> None:
    core = RobotCore(RobotConfig())
    engine = LineageStamper("s")
    first = engine.stamp(line(0.01), "d")
    core.on_trajectory(first, 0.0)
    started(core, core.on_command(approve(first, 10), 0.0))
    strangers = [
        line(0.2, scene=2),  # no lineage at all: the forged trajectory
        LineageStamper("other").stamp(line(0.2, scene=2), "d"),  # another engine session
        replace(line(0.2, scene=2), session="s", seq=9, parent="0" * 64),  # a made-up parent
        replace(line(0.2, scene=2), session="s", seq=9, parent=""),  # a root: a load, not ours
    ]
    for i, forged in enumerate(strangers, start=1):
        assert core.on_trajectory(forged, 0.1) is None
        assert core.errors["lineage"] == i, core.error
        assert "the motion goes on" in (core.error or "")
    assert core.tick(state(0.2), 0.2) is Tick.FEED  # untouched: still executing
    engine.stamp(line(0.015, scene=2, converged=False), "d")  # an intermediate one, unseen
    child = engine.stamp(line(0.02, scene=2), "d")
    joined = core.on_trajectory(child, 0.3)
    assert joined is not None and joined.retarget
    assert (joined.digest, joined.approved) == (trajectory_digest(child), trajectory_digest(first))


def test_a_fork_of_the_running_lineage_stops_the_arm() -> None:
    core = RobotCore(RobotConfig())
    engine = LineageStamper("s")
    first = engine.stamp(line(0.01), "d")
    core.on_trajectory(first, 0.0)
    started(core, core.on_command(approve(first, 10), 0.0))
    # A stranger who reads the traffic copies the session and names the running trajectory
    # as parent before the engine's next one: joined (only access control prevents that) ...
    forged = replace(line(0.2, scene=2), session="s", seq=2, parent=trajectory_digest(first))
    job = started(core, core.on_trajectory(forged, 0.1), 0.1)
    assert job.retarget
    # ... but the engine's own next trajectory names the same parent: a fork, the arm stops.
    assert core.on_trajectory(engine.stamp(line(0.02, scene=2), "d"), 0.2) is None
    assert core.tick(state(0.25), 0.25) is Tick.TRIP
    status = core.status(state(0.3, Motion.STOPPED), 1.0)
    assert status.motion == "stopped" and "two trajectories claim" in (status.error or "")


def test_a_refinement_of_the_running_scene_does_not_retarget_but_keeps_the_chain() -> None:
    core = RobotCore(RobotConfig())
    engine = LineageStamper("s")
    first = engine.stamp(line(0.01, scene=1), "d")
    core.on_trajectory(first, 0.0)
    started(core, core.on_command(approve(first, 10), 0.0))
    refined = engine.stamp(line(0.011, scene=1), "d")  # converged again, same scene
    assert core.on_trajectory(refined, 0.1) is None and not core.errors
    newer = engine.stamp(line(0.02, scene=2), "d")  # its parent is the refinement
    assert newer.parent == trajectory_digest(refined)
    joined = core.on_trajectory(newer, 0.2)
    assert joined is not None and joined.retarget
