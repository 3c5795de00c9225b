"""The engine over real Zenoh: subprocess hub, demostore and engine; this process plays the peers.

One stack serves the module (starting three interpreters costs seconds); the tests run in order
and each publishes scenes with its own sequence numbers.
"""

from __future__ import annotations

import signal
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
import zenoh
from engine_stack import (
    TOPICS,
    Collector,
    Stack,
    publish,
    publish_scene,
    running_stack,
    store_and_load,
)
from scenes import example, moved_scene, target_error
from service_procs import START_TIMEOUT_S, client_session, start, wait_until

from shared.contract.codec import encode
from shared.contract.demostore_api import DemoRef
from shared.contract.messages import AdaptedTrajectory, EngineStatus, ReferenceEntry, SceneUpdate
from shared.contract.session import RemoteError, query, request, wait_for_token

DEMO = example()


@pytest.fixture(scope="module")
def stack(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Stack]:
    with running_stack(tmp_path_factory.mktemp("engine")) as stack:
        store_and_load(stack.session, DEMO)
        yield stack


@pytest.fixture
def collector(stack: Stack) -> Iterator[Collector]:
    c = Collector(stack.session)
    yield c
    c.close()


def status(stack: Stack) -> EngineStatus:
    return request(stack.session, TOPICS.engine_status(), None, EngineStatus, 5.0)


def test_load_errors_are_answered_and_counted(stack: Stack) -> None:
    with pytest.raises(RemoteError, match="not_found: load: demonstration 'nope'") as info:
        request(stack.session, TOPICS.engine_load(), DemoRef("nope"), DemoRef, 10.0)
    assert info.value.code == "not_found"
    with pytest.raises(RemoteError, match="bad_request: load: payload") as bad:
        query(stack.session, TOPICS.engine_load(), b"\xc1", 10.0)
    assert bad.value.code == "bad_request"
    now = status(stack)
    assert now.errors["unknown_demo"] >= 1 and now.errors["bad_request"] >= 1
    assert now.demo_name == DEMO.name  # still the loaded one


def test_a_moved_cup_gives_a_converged_trajectory_on_it(stack: Stack, collector: Collector) -> None:
    scene = moved_scene(DEMO, "cup", (0.59, -0.03, 0.045), 120.0, seq=10)
    publish_scene(stack.session, scene)
    final = collector.converged(10)
    assert target_error(DEMO, "cup", scene.references[0].pose, final.poses) <= 1e-3
    assert final.source_time == scene.source_time and final.demo_name == DEMO.name
    # At most 30 Hz on average (the limiter allows a burst of two; it is tested in
    # test_engine_core.py). A fast adaptation may publish only its converged answer.
    times = [m.publish_time for _, m in collector.trajectories if m.scene_seq == 10]
    assert times
    if len(times) >= 3:
        assert (len(times) - 2) / (times[-1] - times[0]) <= 30.5
    # Late joiners get the same answer from the queryables.
    current = request(stack.session, TOPICS.adapted_trajectory(), None, AdaptedTrajectory, 5.0)
    assert current.converged and current.scene_seq == 10
    np.testing.assert_array_equal(current.poses, final.poses)
    held = request(stack.session, TOPICS.engine_scene(), None, SceneUpdate, 5.0)
    assert held.seq == 10 and [r.id for r in held.references] == ["cup", "tray"]


def test_bad_scenes_are_counted_and_the_engine_keeps_serving(
    stack: Stack, collector: Collector
) -> None:
    before = status(stack).errors.get("decode", 0)
    publish(stack.session, [b"\x93garbage"])

    def counted(c: Collector) -> EngineStatus | None:
        hits = [s for s in c.statuses if s.errors.get("decode", 0) > before]
        return hits[0] if hits else None

    after = collector.wait(counted, 10.0, "a decode refusal in the status")
    assert after.scene_seq == 10  # the refused scene replaced nothing
    assert stack.services["engine"].proc.poll() is None
    log = stack.services["engine"].log_text()
    assert "scene refused" in log and "Traceback" not in log


def test_an_object_the_demonstration_does_not_know_becomes_an_obstacle(stack: Stack) -> None:
    held = request(stack.session, TOPICS.engine_scene(), None, SceneUpdate, 5.0)
    mug = ReferenceEntry("mug", np.array([0.5, 0.0, 0.1, 0.0, 0.0, 0.0, 1.0]), 0.04)
    publish(stack.session, [encode(SceneUpdate((*held.references, mug), 1.0, 11))])

    def applied() -> bool:
        now = request(stack.session, TOPICS.engine_scene(), None, SceneUpdate, 5.0)
        return now.seq == 11 and [o.id for o in now.obstacles] == ["mug"]

    wait_until(applied, 10.0, "scene 11 with the mug as an obstacle")
    log = stack.services["engine"].log_text
    wait_until(lambda: "'mug' not in the demonstration" in log(), 5.0, "the engine's note")


def test_a_burst_of_1000_updates_is_applied_in_part_and_the_last_one_wins(
    stack: Stack, collector: Collector
) -> None:
    before = status(stack)
    scenes = [
        moved_scene(DEMO, "cup", (0.50 + 0.0001 * i, -0.15 + 0.0001 * i, 0.045), 30.0, 100 + i)
        for i in range(1000)
    ]
    publish(
        stack.session,
        [encode(s) for s in scenes],
        congestion_control=zenoh.CongestionControl.BLOCK,  # all 1,000 must reach the engine
    )
    final = collector.converged(1099)
    after = status(stack)
    received = after.scenes_received - before.scenes_received
    applied = after.scenes_applied - before.scenes_applied
    assert received == 1000, stack.logs()
    assert 1 <= applied <= 50, f"{applied} of 1000 applied: the updates queued up"
    print(f"burst: {applied} of {received} updates applied")
    assert target_error(DEMO, "cup", scenes[-1].references[0].pose, final.poses) <= 1e-3
    # Nothing older than the last scene was published after it converged.
    last = max(i for i, (_, m) in enumerate(collector.trajectories) if m.scene_seq == 1099)
    assert all(m.scene_seq == 1099 for _, m in collector.trajectories[last:])


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_stops_the_engine_within_2_s_even_while_it_adapts(
    stack: Stack, tmp_path: Path, sig: int
) -> None:
    # A second engine on the same hub, busy adapting when the signal comes.
    engine = start("services.engine", ["--connect", stack.endpoint], tmp_path / "engine.log")
    try:
        wait_until(lambda: "engine ready" in engine.log_text(), START_TIMEOUT_S, "engine 2")
        with client_session(stack.endpoint) as session:
            wait_for_token(session, TOPICS.alive("engine"), START_TIMEOUT_S)
            request(session, TOPICS.engine_load(), DemoRef(DEMO.name), DemoRef, 10.0)
            publish_scene(session, moved_scene(DEMO, "cup", (0.6, 0.0, 0.045), 0.0, seq=5000))
        wait_until(lambda: "loaded" in engine.log_text(), START_TIMEOUT_S, "engine 2 to load")
        assert engine.stop(sig) < 2.0
        assert engine.proc.returncode == 0 and "engine stopped" in engine.log_text()
    finally:
        engine.kill()
