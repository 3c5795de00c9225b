"""End to end with the camera in the loop: hub + demostore + engine + perception (synthetic).

``pbd scene move`` finds the simulated world alive and moves the simulated cup; the synthetic
camera renders its marker there, perception measures it and publishes the scene, the engine
adapts. The converged trajectory must grip the cup where it was moved to, within a few mm (the
camera path adds ~0.1–1 mm). Then the cup leaves the view: the engine keeps it where it was last
seen while the tray moves.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterator

import numpy as np
import pytest
from engine_stack import Collector, Stack, running_stack, store_and_load
from scenes import example
from scenes import target_error as grip_error
from scipy.spatial.transform import Rotation
from service_procs import START_TIMEOUT_S, start, wait_until

from shared.cli.main import main as pbd
from shared.contract.messages import AdaptedTrajectory, ReferenceEntry, SceneUpdate
from shared.contract.session import request, wait_for_token
from shared.contract.topics import Topics

TOPICS = Topics()
DEMO = example()


@pytest.fixture
def stack(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Stack]:
    tmp = tmp_path_factory.mktemp("perception-e2e")
    with running_stack(tmp, ["--mode", "solve"]) as stack:
        service = start("services.perception", ["--connect", stack.endpoint], tmp / "perc.log")
        stack.services["perception"] = service
        try:
            wait_for_token(stack.session, TOPICS.alive("simworld"), START_TIMEOUT_S)
            yield stack
            service.stop(timeout_s=2.0)
        finally:
            service.kill()


def engine_pose(stack: Stack, ref: str) -> tuple[int, np.ndarray]:
    scene = request(stack.session, TOPICS.engine_scene(), None, SceneUpdate, 5.0)
    return scene.seq, next(r.pose for r in scene.references if r.id == ref)


def pose(xyz: tuple[float, float, float], yaw_deg: float) -> np.ndarray:
    quat = Rotation.from_euler("z", yaw_deg, degrees=True).as_quat()
    return np.concatenate((np.asarray(xyz, dtype=np.float64), quat))


def converged_after(collector: Collector, seq: int) -> tuple[float, AdaptedTrajectory]:
    """Arrival time [s] and the first converged trajectory for scene ``seq`` or later."""
    return collector.wait(
        lambda c: next(
            ((t, m) for t, m in c.trajectories if m.converged and m.scene_seq >= seq), None
        ),
        START_TIMEOUT_S,
        f"a converged trajectory for scene {seq} or later",
    )


def test_moving_the_simulated_cup_adapts_the_trajectory_through_the_camera(
    stack: Stack, capsys: pytest.CaptureFixture[str]
) -> None:
    collector = Collector(stack.session)
    store_and_load(stack.session, DEMO)
    # The freshly loaded engine asks for a scene (state ready): perception answers.
    start_cup = DEMO.reference("cup").pose
    wait_until(
        lambda: engine_pose(stack, "cup")[0] > 0, START_TIMEOUT_S, "the engine to get a scene"
    )
    assert np.linalg.norm(engine_pose(stack, "cup")[1][:3] - start_cup[:3]) <= 3e-3

    moved = pose((0.59, -0.03, 0.045), 120.0)
    argv = ["scene", "move", "cup", "--xyz", "0.59", "-0.03", "0.045", "--rpy", "0", "0", "120"]
    sent = time.time()
    assert pbd([*argv, "--connect", stack.endpoint]) == 0
    returned = time.time()
    assert "cup moved in the simulated world" in capsys.readouterr().out
    seq, cup = engine_pose(stack, "cup")
    arrived, final = converged_after(collector, seq)
    error = grip_error(DEMO, "cup", moved, final.poses)
    placed = request(stack.session, TOPICS.sim_world(), None, SceneUpdate, 5.0).source_time
    print(
        f"pbd scene move: {(returned - sent) * 1000:.0f} ms; cup placed → frame that saw it "
        f"{(final.source_time - placed) * 1000:.0f} ms → converged trajectory "
        f"{(arrived - final.source_time) * 1000:.0f} ms; grip {error * 1000:.2f} mm off"
    )
    assert np.linalg.norm(cup[:3] - moved[:3]) <= 3e-3
    assert error <= 3e-3

    # The cup leaves the view; moving the tray must not bring the cup back to its demonstrated
    # pose: perception keeps the last seen pose in every scene update.
    hidden = ReferenceEntry("cup", pose((0.5, 2.0, 0.045), 0.0), 0.045)
    update = SceneUpdate((hidden,), time.time(), 0)
    request(stack.session, TOPICS.sim_world_set(), update, SceneUpdate, 5.0)
    argv = ["scene", "move", "tray", "--xyz", "0.35", "0.3", "0.015", "--rpy", "0", "0", "30"]
    assert pbd([*argv, "--connect", stack.endpoint]) == 0
    seq, still = engine_pose(stack, "cup")
    _, final = converged_after(collector, seq)
    collector.close()
    assert np.linalg.norm(still[:3] - cup[:3]) <= 1e-3  # held (within the deadband), not reset
    assert math.isclose(grip_error(DEMO, "cup", moved, final.poses), error, abs_tol=1e-3)
