"""The engine's edge on poses (no Zenoh): the workspace box, and scenes that drive it non-finite.

A cup at x = 1e300 m is finite, so it decodes; before the workspace the engine applied it, the
next step overflowed and the worker failed on every chunk. Now the scene is refused with one line
naming the object and the bound, and a scene that still diverges is taken back.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pytest
from scenes import example, moved_scene

from services.engine.__main__ import parse_args
from services.engine.core import EngineCore
from services.engine.workspace import Workspace, parse_workspace
from shared.contract.codec import encode
from shared.contract.convert import demonstration_to_msg
from shared.contract.messages import ReferenceEntry, RobotState, SceneUpdate
from shared.engine.errors import EngineError
from shared.engine.model import Demonstration

UNIT = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])
FAR = 1e300  # [m] finite, and the springs' energy overflows


@pytest.fixture(scope="module")
def demo() -> Demonstration:
    return example()


def converge(core: EngineCore, budget: int = 500) -> None:
    for _ in range(budget):
        if not core.needs_work:
            return
        core.advance(0.05)
    pytest.fail("no convergence")


def test_a_scene_outside_the_workspace_is_refused_naming_object_and_bound(
    demo: Demonstration,
) -> None:
    core = EngineCore()
    core.load(demonstration_to_msg(demo, version=1))
    assert core.handle_scene(encode(moved_scene(demo, "cup", (0.59, -0.03, 0.045), 0.0, 1))).applied
    outcome = core.handle_scene(encode(moved_scene(demo, "cup", (FAR, 0.0, 0.045), 0.0, 2)))
    assert not outcome.applied and outcome.kind == "workspace"
    assert outcome.error == (
        "scene 2: reference 'cup' x = 1e+300 m is outside the workspace (-2 ≤ x ≤ 2 m)"
    )
    current = core.current_scene()
    assert current is not None and current.seq == 1  # the previous scene stays
    box = ReferenceEntry("box", np.array([0.3, 0.0, 3.0, 0.0, 0.0, 0.0, 1.0]), 0.05)
    obstacle = SceneUpdate((), time.time(), 3, obstacles=(box,))
    assert "obstacle 'box' z = 3 m is outside the workspace (-0.5 ≤ z ≤ 2.5 m)" in str(
        core.handle_scene(encode(obstacle)).error
    )
    huge = SceneUpdate((), time.time(), 4, obstacles=(ReferenceEntry("box", UNIT, 5.0),))
    assert "radius 5 m is larger than the workspace allows (1 m)" in str(
        core.handle_scene(encode(huge)).error
    )
    assert core.errors["workspace"] == 3
    core.status(time.time())  # the heartbeat still builds


def test_a_robot_state_outside_the_workspace_is_no_start(demo: Demonstration) -> None:
    core = EngineCore()
    core.load(demonstration_to_msg(demo, version=1))
    pose = np.array([0.0, FAR, 0.3, 0.0, 0.0, 0.0, 1.0])
    outcome = core.handle_robot_state(encode(RobotState(np.zeros(7), pose, time.time())))
    assert outcome is not None and outcome.kind == "robot_state"
    assert "tool_pose y = 1e+300 m is outside the workspace" in str(outcome.error)
    assert core.start_in_use is None or abs(core.start_in_use[1]) < 2.0


def test_a_demonstration_outside_the_workspace_is_not_loaded(demo: Demonstration) -> None:
    core = EngineCore(workspace=Workspace(low=(-0.1, -2.0, -0.5), high=(0.1, 2.0, 2.5)))
    with pytest.raises(EngineError, match="demonstration 'pick_place' sample 0 x = "):
        core.load(demonstration_to_msg(demo, version=1))
    assert core.state() == "idle"


def test_a_scene_that_drives_the_state_non_finite_is_taken_back(demo: Demonstration) -> None:
    # A workspace wide enough to let the cup at 1e300 through: the guard behind the box.
    core = EngineCore(workspace=Workspace(low=(-1e301,) * 3, high=(1e301,) * 3))
    core.load(demonstration_to_msg(demo, version=1))
    good = moved_scene(demo, "cup", (0.59, -0.03, 0.045), 120.0, 1)
    assert core.handle_scene(encode(good)).applied
    converge(core)
    before = core.trajectory(time.time())
    assert before is not None and before.converged
    assert core.handle_scene(encode(moved_scene(demo, "cup", (FAR, 0.0, 0.045), 0.0, 2))).applied
    core.advance(0.05)
    assert core.errors["non_finite"] == 1
    scene = core.current_scene()
    assert scene is not None and scene.seq == 1  # the previous scene is back
    after = core.trajectory(time.time())
    assert after is not None and after.scene_seq == 1
    assert np.all(np.isfinite(after.poses)) and np.isfinite(core.status(time.time()).energy)
    np.testing.assert_allclose(after.poses, before.poses, atol=1e-9)  # its state too
    # and the engine keeps serving: the next good scene adapts and converges
    assert core.handle_scene(encode(moved_scene(demo, "cup", (0.55, -0.1, 0.045), 60.0, 3))).applied
    converge(core)
    assert core.state() == "converged" and core.errors["non_finite"] == 1


def test_the_workspace_option_parses_and_refuses_with_one_line() -> None:
    config = parse_args(["--workspace=-3,3,-1,1,0,2"])
    assert config.workspace.low == (-3.0, -1.0, 0.0) and config.workspace.high == (3.0, 1.0, 2.0)
    assert parse_args([]).workspace == Workspace()
    with pytest.raises(argparse.ArgumentTypeError, match="expected 6 numbers"):
        parse_workspace("1,2,3")
    with pytest.raises(argparse.ArgumentTypeError, match="need finite xmin < xmax"):
        parse_workspace("1,0,0,1,0,1")


def test_the_default_workspace_holds_the_simulated_cell(demo: Demonstration) -> None:
    ws = Workspace()
    assert ws.path_violation("demo", demo.poses) is None
    world = [(0.5, -0.15, 0.045), (0.42, 0.22, 0.015), (0.3, -0.35, 0.04)]  # world.yml
    assert all(ws.outside("o", np.array(p)) is None for p in world)
