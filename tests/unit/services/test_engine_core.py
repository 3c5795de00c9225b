"""The engine's pure logic (no Zenoh): loading, scenes, refusals, stepping, the latest-wins slot."""

from __future__ import annotations

import threading

import numpy as np
import pytest
from scenes import example, moved_scene, target_error

from services.engine.core import EngineCore
from services.engine.latest import LatestSlot, RateLimiter
from shared.contract.codec import encode
from shared.contract.convert import demonstration_to_msg
from shared.contract.messages import ReferenceEntry, SceneUpdate
from shared.engine.errors import EngineError, InvalidParameters
from shared.engine.model import Demonstration
from shared.engine.params import EngineParams

MOVED_CUP = (0.59, -0.03, 0.045)  # [m] 15 cm from the demonstrated cup


@pytest.fixture(scope="module")
def demo() -> Demonstration:
    return example()


def loaded(demo: Demonstration, mode: str = "simulate") -> EngineCore:
    core = EngineCore(EngineParams(), mode)  # type: ignore[arg-type]
    core.load(demonstration_to_msg(demo, version=1))
    return core


def run_to_convergence(core: EngineCore, budget: int = 500) -> None:
    for _ in range(budget):
        if not core.needs_work:
            return
        core.advance(0.05)
    pytest.fail("no convergence")


def test_states_from_idle_to_converged_and_the_samples_follow_the_cup(demo: Demonstration) -> None:
    core = EngineCore()
    assert core.state() == "idle" and core.trajectory(1.0) is None and core.current_scene() is None
    core.load(demonstration_to_msg(demo, version=1))
    assert core.state() == "ready" and core.trajectory(1.0) is None
    scene = moved_scene(demo, "cup", MOVED_CUP, 120.0, seq=7)
    outcome = core.handle_scene(encode(scene))
    assert outcome.applied and outcome.error is None and outcome.warning is None
    assert core.state() == "adapting" and core.needs_work
    run_to_convergence(core)
    assert core.state() == "converged"
    traj = core.trajectory(2e9)
    assert traj is not None and traj.converged and traj.scene_seq == 7
    assert traj.source_time == scene.source_time and traj.publish_time == 2e9
    assert traj.gripper is not None and traj.times.shape == (demo.n,)
    cup_now = scene.references[0].pose
    assert target_error(demo, "cup", cup_now, traj.poses) <= 1e-3
    status = core.status(3.0)
    assert (status.state, status.scene_seq, status.scenes_applied) == ("converged", 7, 1)
    assert status.errors == {}


def test_refused_inputs_are_counted_and_the_previous_scene_stays(demo: Demonstration) -> None:
    core = EngineCore()
    scene = moved_scene(demo, "cup", MOVED_CUP, 120.0, seq=1)
    early = core.handle_scene(encode(scene))
    assert early.error == "no demonstration loaded; scene ignored"
    assert early.kind == "no_demonstration"
    core.load(demonstration_to_msg(demo, version=1))
    assert core.handle_scene(encode(scene)).applied
    bad = core.handle_scene(b"\x93not a scene")
    assert not bad.applied and bad.error is not None and "msgpack" in bad.error
    assert core.errors == {"no_demonstration": 1, "decode": 1}
    current = core.current_scene()
    assert current is not None and current.seq == 1  # the refused ones changed nothing
    assert core.scenes_received == 3 and core.scenes_applied == 1


def test_an_object_the_demonstration_does_not_know_is_an_obstacle(demo: Demonstration) -> None:
    core = loaded(demo, "solve")
    scene = moved_scene(demo, "cup", MOVED_CUP, 0.0, seq=1)
    core.handle_scene(encode(scene))
    core.advance(10.0)
    free = core.trajectory(1.0)
    assert free is not None
    # A mug right on the adapted path, as a camera would report it: one more reference.
    on_path = free.poses[free.poses.shape[0] // 3, :3] + [0.0, 0.0, 0.01]
    mug = ReferenceEntry("mug", np.concatenate((on_path, [0.0, 0.0, 0.0, 1.0])), 0.04)
    outcome = core.handle_scene(encode(SceneUpdate((*scene.references, mug), 2.0, 2)))
    assert outcome.applied and outcome.error is None and outcome.warning is None
    assert outcome.note == "scene 2: 'mug' not in the demonstration 'pick_place': obstacles"
    current = core.current_scene()
    assert current is not None
    assert [r.id for r in current.obstacles] == ["mug"]
    assert "mug" not in [r.id for r in current.references]
    core.advance(10.0)
    bent = core.trajectory(3.0)
    assert bent is not None and [o.id for o in bent.obstacles] == ["mug"]
    # It repels: no sample is left inside the mug's bounding sphere.
    assert np.min(np.linalg.norm(bent.poses[:, :3] - on_path, axis=1)) > mug.radius
    assert core.errors == {}


def test_a_missing_reference_warns_and_keeps_its_demonstrated_pose(demo: Demonstration) -> None:
    core = loaded(demo)
    full = moved_scene(demo, "cup", MOVED_CUP, 120.0, seq=3)
    cup_only = SceneUpdate(full.references[:1], full.source_time, 3)
    outcome = core.handle_scene(encode(cup_only))
    assert outcome.applied and outcome.warning is not None and "'tray'" in outcome.warning
    assert core.errors == {"missing_reference": 1}
    current = core.current_scene()
    assert current is not None
    tray = next(r for r in current.references if r.id == "tray")
    np.testing.assert_array_equal(tray.pose, demo.reference("tray").pose)


def test_a_new_scene_continues_from_the_current_state(demo: Demonstration) -> None:
    core = loaded(demo)
    core.handle_scene(encode(moved_scene(demo, "cup", MOVED_CUP, 120.0, seq=1)))
    core.advance(0.05)
    before = core.trajectory(1.0)
    assert before is not None and before.iteration > 0
    core.handle_scene(encode(moved_scene(demo, "cup", MOVED_CUP, 90.0, seq=2)))
    after = core.trajectory(1.0)
    assert after is not None and after.iteration == 0 and after.scene_seq == 2
    np.testing.assert_array_equal(after.poses, before.poses)  # online: not reset to the demo
    assert not np.allclose(after.poses, demo.poses)


def test_a_demonstration_the_engine_cannot_adapt_leaves_the_loaded_one(
    demo: Demonstration,
) -> None:
    core = loaded(demo)
    short = demonstration_to_msg(demo, version=1)
    one_sample = type(short)(name="short", times=short.times[:1], poses=short.poses[:1])
    with pytest.raises(EngineError, match="at least 2 samples"):
        core.load(one_sample)
    assert core.demo_name == demo.name


def test_solve_mode_reaches_the_equilibrium_in_one_advance(demo: Demonstration) -> None:
    core = loaded(demo, "solve")
    scene = moved_scene(demo, "cup", MOVED_CUP, 120.0, seq=1)
    core.handle_scene(encode(scene))
    assert core.advance(10.0) <= 2 and core.converged
    traj = core.trajectory(1.0)
    assert traj is not None
    assert target_error(demo, "cup", scene.references[0].pose, traj.poses) <= 1e-3


def test_the_trajectory_names_the_obstacles_it_was_adapted_around(demo: Demonstration) -> None:
    core = loaded(demo, "solve")
    box = ReferenceEntry("box", np.array([0.2, 0.5, 0.3, 0.0, 0.0, 0.0, 1.0]), 0.05)
    scene = moved_scene(demo, "cup", MOVED_CUP, 0.0, seq=1)
    core.handle_scene(encode(SceneUpdate(scene.references, scene.source_time, 1, obstacles=(box,))))
    core.advance(10.0)
    traj = core.trajectory(1.0)
    assert traj is not None and [o.id for o in traj.obstacles] == ["box"]
    np.testing.assert_array_equal(traj.obstacles[0].pose, box.pose)


def test_an_id_both_reference_and_obstacle_is_refused_and_counted(demo: Demonstration) -> None:
    core = loaded(demo, "solve")
    box = ReferenceEntry("box", np.array([0.2, 0.5, 0.3, 0.0, 0.0, 0.0, 1.0]), 0.05)
    scene = moved_scene(demo, "cup", MOVED_CUP, 0.0, seq=1)
    both = SceneUpdate((*scene.references, box), 1.0, 1, obstacles=(box,))
    outcome = core.handle_scene(encode(both))
    assert not outcome.applied and outcome.kind == "invalid_scene"
    assert outcome.error == "scene 1: 'box' both a reference and an obstacle"
    assert core.errors == {"invalid_scene": 1}
    current = core.current_scene()  # still the demonstrated scene (seq 0)
    assert current is not None and current.seq == 0 and current.obstacles == ()


def test_solve_mode_is_refused_with_the_papers_cubic_law() -> None:
    with pytest.raises(InvalidParameters, match="mode 'solve'"):
        EngineCore(EngineParams(law="paper"), "solve")


def test_the_slot_keeps_only_the_newest_value() -> None:
    slot: LatestSlot[int] = LatestSlot()
    for i in range(1000):
        slot.put(i)
    assert slot.take() == (999, 999) and slot.take() is None
    slot.put(1000)
    assert slot.take() == (1000, 0)
    assert (slot.received, slot.superseded) == (1001, 999)


def test_a_put_wakes_a_waiting_worker() -> None:
    slot: LatestSlot[str] = LatestSlot()
    woke = threading.Event()

    def worker() -> None:
        if slot.wait(10.0):
            woke.set()

    thread = threading.Thread(target=worker)
    thread.start()
    slot.put("scene")
    thread.join(5.0)
    assert woke.is_set() and not thread.is_alive()


def test_the_rate_limiter_holds_the_rate_and_lets_jitter_through() -> None:
    limiter = RateLimiter(30.0, burst=2.0)
    # A burst of two, then one event per 1/30 s.
    assert limiter.wait_s(100.0) == 0.0
    limiter.mark(100.0)
    assert limiter.wait_s(100.0) == 0.0
    limiter.mark(100.0)
    assert limiter.wait_s(100.01) == pytest.approx(1 / 30 - 0.01)
    assert limiter.wait_s(100.0 + 1 / 30 + 1e-9) == 0.0
    # As many events as allowed for 10 s: the long-run rate stays 30 Hz (+ the burst).
    now, events = 200.0, 0
    limiter = RateLimiter(30.0, burst=2.0)
    while now < 210.0:
        now += limiter.wait_s(now)
        limiter.mark(now)
        events += 1
        now += 1e-4
    assert 300 <= events <= 302
    # A 30 Hz stream that comes 5 ms early now and then is never held back.
    limiter = RateLimiter(30.0, burst=2.0)
    t = 300.0
    for k in range(60):
        t = 300.0 + k / 30.0 - (0.005 if k % 7 == 3 else 0.0)
        assert limiter.wait_s(t) == 0.0
        limiter.mark(t)
    off = RateLimiter(0.0)
    off.mark(5.0)
    assert off.wait_s(5.0) == 0.0
