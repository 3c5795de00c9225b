"""The engine says which references its trajectory rests on, and whether any is lost or stale."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from scenes import example, moved_scene

from services.engine.core import EngineCore
from shared.contract.codec import decode, encode
from shared.contract.convert import demonstration_to_msg
from shared.contract.messages import (
    AdaptedTrajectory,
    EngineStatus,
    LostReference,
    ReferenceEntry,
    ReferenceState,
    SceneUpdate,
)
from shared.engine.model import Demonstration

MOVED_CUP = (0.59, -0.03, 0.045)  # [m]


@pytest.fixture(scope="module")
def demo() -> Demonstration:
    return example()


def states(msg: AdaptedTrajectory | EngineStatus | None) -> dict[str, tuple[str, float | None]]:
    assert msg is not None
    return {r.id: (r.state, r.since) for r in msg.references}


def test_the_trajectory_rests_on_the_references_linked_to_it_within_their_spans(
    demo: Demonstration,
) -> None:
    core = EngineCore(mode="solve")
    core.load(demonstration_to_msg(demo, version=1))
    assert states(core.status(1.0)) == {
        "cup": ("demonstrated", None),
        "tray": ("demonstrated", None),
    }
    assert core.handle_scene(encode(moved_scene(demo, "cup", MOVED_CUP, 30.0, seq=1))).applied
    traj = core.trajectory(2.0)
    assert traj is not None and states(traj) == {
        "cup": ("current", None),
        "tray": ("current", None),
    }
    cup, tray = traj.references
    # The cup is grasped before the tray is reached: its span ends before the tray's begins.
    t0, t1 = float(traj.times[0]), float(traj.times[-1])
    assert t0 <= cup.start < cup.end < tray.start < tray.end <= t1
    near = np.linalg.norm(demo.poses[:, :3] - demo.references[0].pose[:3], axis=1)
    d_max = 4.0 * max(r.radius for r in demo.references)
    assert float(demo.times[np.flatnonzero(near < d_max).max()]) == pytest.approx(cup.end)


def test_a_lost_reference_is_lost_in_the_trajectory_and_the_status_until_seen_again(
    demo: Demonstration,
) -> None:
    core = EngineCore(mode="solve")
    core.load(demonstration_to_msg(demo, version=1))
    seen = moved_scene(demo, "cup", MOVED_CUP, 30.0, seq=1)
    assert core.handle_scene(encode(seen)).applied
    lost = replace(
        seen, seq=2, source_time=seen.source_time + 2.0, lost=(LostReference("cup", 5.0),)
    )
    outcome = core.handle_scene(encode(lost))
    assert outcome.applied and outcome.warning is None  # the cup stays at its last pose
    assert states(core.trajectory(3.0)) == {"cup": ("lost", 5.0), "tray": ("current", None)}
    assert states(core.status(3.0))["cup"] == ("lost", 5.0)
    # Over the wire too, for the robot and pbd.
    wire = decode(encode(core.trajectory(3.0)), AdaptedTrajectory)  # type: ignore[arg-type]
    assert [(r.id, r.state, r.trusted) for r in wire.references] == [
        ("cup", "lost", False),
        ("tray", "current", True),
    ]
    never = replace(seen, seq=3, references=seen.references[1:], lost=(LostReference("cup"),))
    assert core.handle_scene(encode(never)).applied  # a restarted camera that never saw it
    assert states(core.trajectory(4.0))["cup"] == ("lost", None)
    found = replace(seen, seq=4, source_time=seen.source_time + 3.0)
    assert core.handle_scene(encode(found)).applied
    assert states(core.trajectory(5.0)) == {"cup": ("current", None), "tray": ("current", None)}


def test_a_refused_newer_scene_makes_the_references_it_names_stale(demo: Demonstration) -> None:
    core = EngineCore(mode="solve")
    core.load(demonstration_to_msg(demo, version=1))
    seen = moved_scene(demo, "cup", MOVED_CUP, 30.0, seq=1)
    assert core.handle_scene(encode(seen)).applied
    cup = next(r for r in seen.references if r.id == "cup")
    both = SceneUpdate((cup,), seen.source_time + 1.0, 2, obstacles=(cup,))  # refused
    assert not core.handle_scene(encode(both)).applied
    traj = core.trajectory(6.0)
    assert traj is not None and traj.scene_seq == 1  # the plan is the old scene's...
    assert states(traj) == {"cup": ("stale", both.source_time), "tray": ("current", None)}
    assert core.handle_scene(encode(replace(seen, seq=3))).applied  # ...until one is applied
    assert states(core.trajectory(7.0)) == {"cup": ("current", None), "tray": ("current", None)}
    core.handle_scene(b"garbage")  # a payload that names nothing makes nothing stale
    assert states(core.trajectory(8.0))["cup"] == ("current", None)


def test_old_payloads_without_the_new_fields_still_decode() -> None:
    scene = SceneUpdate((ReferenceEntry("cup", np.array([0.5, 0, 0, 0, 0, 0, 1.0]), 0.04),), 1.0, 1)
    assert decode(encode(scene), SceneUpdate).lost == ()
    with pytest.raises(ValueError, match="state: 'gone' is not one of current, lost, stale"):
        ReferenceState("cup", "gone")


def test_a_cup_refused_outside_the_workspace_is_stale_not_current(demo: Demonstration) -> None:
    core = EngineCore(mode="solve")
    core.load(demonstration_to_msg(demo, version=1))
    seen = moved_scene(demo, "cup", MOVED_CUP, 30.0, seq=1)
    assert core.handle_scene(encode(seen)).applied
    far = moved_scene(demo, "cup", (1e300, 0.0, 0.045), 30.0, seq=2)  # the probe
    outcome = core.handle_scene(encode(far))
    assert not outcome.applied and outcome.kind == "workspace"
    assert states(core.trajectory(9.0))["cup"] == ("stale", far.source_time)


def test_a_scene_of_lost_references_only_makes_them_lost_not_demonstrated(
    demo: Demonstration,
) -> None:
    # What a perception that has seen nothing since it (re)started sends (services/perception).
    core = EngineCore(mode="solve")
    core.load(demonstration_to_msg(demo, version=1))
    assert core.handle_scene(encode(moved_scene(demo, "cup", MOVED_CUP, 30.0, seq=1))).applied
    blind = SceneUpdate((), 40.0, 2, lost=(LostReference("cup", None), LostReference("tray", None)))
    assert core.handle_scene(encode(blind)).applied
    assert states(core.trajectory(41.0)) == {"cup": ("lost", None), "tray": ("lost", None)}
    assert states(core.status(41.0)) == {"cup": ("lost", None), "tray": ("lost", None)}


# -- a restarted engine resuming a previous process's scene ----------------------------------


def resumed(demo: Demonstration) -> EngineCore:
    core = EngineCore(mode="solve")
    core.load(demonstration_to_msg(demo, version=1))  # what the control worker does first
    return core


def test_a_resumed_scene_is_stale_until_a_fresh_scene_comes(demo: Demonstration) -> None:
    remembered = moved_scene(demo, "cup", MOVED_CUP, 30.0, seq=5)
    core = resumed(demo)
    outcome = core.resume_scene(remembered, None)
    assert outcome.applied and outcome.seq == 5
    since = remembered.source_time
    assert states(core.trajectory(1.0)) == {"cup": ("stale", since), "tray": ("stale", since)}
    assert states(core.status(1.0))["cup"] == ("stale", since)
    assert core.handle_scene(encode(replace(remembered, seq=1))).applied  # a fresh one
    assert states(core.trajectory(2.0)) == {"cup": ("current", None), "tray": ("current", None)}


def test_a_resumed_scene_keeps_its_lost_and_refused_references_as_they_were(
    demo: Demonstration,
) -> None:
    seen = moved_scene(demo, "cup", MOVED_CUP, 30.0, seq=5)
    remembered = replace(seen, lost=(LostReference("cup", 7.0),))
    tray = next(r for r in seen.references if r.id == "tray")
    refused = SceneUpdate((tray,), seen.source_time + 1.0, 6, obstacles=(tray,))
    core = resumed(demo)
    assert core.resume_scene(remembered, refused).applied
    assert states(core.trajectory(1.0)) == {
        "cup": ("lost", 7.0),
        "tray": ("stale", refused.source_time),
    }
    assert core.refused is refused  # what the state file keeps for the next restart


def test_the_scene_that_came_before_the_load_wins_over_the_remembered_one(
    demo: Demonstration,
) -> None:
    # Perception told the new process that the cup is gone before its demonstration was back.
    core = EngineCore(mode="solve")
    seen = moved_scene(demo, "cup", MOVED_CUP, 30.0, seq=6)
    gone = replace(seen, lost=(LostReference("cup", 3.0),))
    assert core.handle_scene(encode(gone)).kind == "no_demonstration"
    core.load(demonstration_to_msg(demo, version=1))
    remembered = moved_scene(demo, "cup", MOVED_CUP, 30.0, seq=5)
    outcome = core.resume_scene(remembered, None)
    assert outcome.applied and outcome.seq == 6
    assert states(core.trajectory(1.0)) == {"cup": ("lost", 3.0), "tray": ("current", None)}


def test_a_scene_applied_between_the_load_and_the_resumption_is_kept(
    demo: Demonstration,
) -> None:
    core = resumed(demo)
    fresh = moved_scene(demo, "cup", MOVED_CUP, 30.0, seq=9)
    assert core.handle_scene(encode(fresh)).applied
    assert not core.resume_scene(moved_scene(demo, "cup", MOVED_CUP, 10.0, seq=5), None).applied
    traj = core.trajectory(1.0)
    assert traj is not None and traj.scene_seq == 9
    assert states(traj) == {"cup": ("current", None), "tray": ("current", None)}
