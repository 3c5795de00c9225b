"""The engine's robot start (no Zenoh): the resting arm's tool pose is where a scene without
``robot_start`` starts; a moving arm changes nothing; an explicit ``robot_start`` wins."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scenes import example, moved_scene
from scipy.spatial.transform import Rotation

from services.engine.core import START_TOLERANCE_M, EngineCore, start_moved
from shared.contract.codec import encode
from shared.contract.convert import demonstration_to_msg
from shared.contract.messages import RobotState
from shared.engine.model import Demonstration
from shared.engine.params import EngineParams
from shared.engine.pose import quat_angle

MOVED_CUP = (0.59, -0.03, 0.045)  # [m] 15 cm from the demonstrated cup
T0 = 1.7e9  # [s]


@pytest.fixture(scope="module")
def demo() -> Demonstration:
    return example()


def loaded(demo: Demonstration) -> EngineCore:
    # solve mode: one Newton solve per scene, so converging takes milliseconds.
    core = EngineCore(EngineParams(), "solve")
    core.load(demonstration_to_msg(demo, version=1))
    return core


def offset(pose: np.ndarray, xyz: tuple[float, float, float], yaw_deg: float = 0.0) -> np.ndarray:
    """``pose`` moved by ``xyz`` [m] and turned ``yaw_deg`` about the world z axis."""
    out = pose.copy()
    out[:3] += xyz
    out[3:] = (
        Rotation.from_euler("z", yaw_deg, degrees=True) * Rotation.from_quat(pose[3:])
    ).as_quat()
    return out


def state(pose: np.ndarray, moving: bool = False) -> bytes:
    return encode(RobotState(np.zeros(7), pose, T0, 0.04, moving))


def scene(demo: Demonstration, seq: int, start: np.ndarray | None = None) -> bytes:
    msg = moved_scene(demo, "cup", MOVED_CUP, 120.0, seq)
    if start is not None:
        msg = type(msg)(msg.references, msg.source_time, msg.seq, robot_start=start)
    return encode(msg)


def first_sample(core: EngineCore) -> np.ndarray:
    """The converged trajectory's first pose."""
    for _ in range(200):
        if not core.needs_work:
            break
        core.advance(0.05)
    traj = core.trajectory(T0)
    assert traj is not None and traj.converged
    pose: np.ndarray = traj.poses[0]
    return pose


def assert_on(pose: np.ndarray, want: np.ndarray) -> None:
    assert float(np.linalg.norm(pose[:3] - want[:3])) <= 1e-3, (pose, want)
    assert math.degrees(float(quat_angle(pose[3:], want[3:]))) <= 0.5, (pose, want)


def test_without_a_robot_the_demonstrated_start_stays(demo: Demonstration) -> None:
    core = loaded(demo)
    assert core.handle_scene(scene(demo, 1)).applied
    in_use = core.start_in_use
    assert in_use is not None
    np.testing.assert_allclose(in_use, demo.poses[0], atol=1e-12)
    assert_on(first_sample(core), demo.poses[0])


def test_a_scene_starts_at_the_resting_arm(demo: Demonstration) -> None:
    core = loaded(demo)
    rest = offset(demo.poses[0], (0.05, -0.04, 0.03), yaw_deg=15.0)
    assert core.handle_robot_state(state(rest)) is None  # no scene yet: nothing to re-adapt
    assert core.handle_scene(scene(demo, 1)).applied
    assert_on(first_sample(core), rest)
    current = core.current_scene()
    # The robot's pose is not the sender's: `pbd scene move` re-sends this scene and must not
    # freeze the start by making it explicit.
    assert current is not None and current.robot_start is None


def test_a_moving_arm_changes_no_start(demo: Demonstration) -> None:
    core = loaded(demo)
    on_the_way = offset(demo.poses[0], (0.08, 0.02, -0.05))
    core.handle_robot_state(state(on_the_way, moving=True))
    assert core.handle_scene(scene(demo, 1)).applied
    assert_on(first_sample(core), demo.poses[0])  # not the mid-motion pose
    revision = core.revision
    elsewhere = offset(demo.poses[0], (-0.03, 0.06, 0.0))
    assert core.handle_robot_state(state(elsewhere, moving=True)) is None
    assert core.revision == revision and not core.needs_work
    # A new scene while it still moves keeps the start in use too.
    assert core.handle_scene(scene(demo, 2)).applied
    assert_on(first_sample(core), demo.poses[0])


def test_the_arm_coming_to_rest_elsewhere_re_adapts_the_scene(demo: Demonstration) -> None:
    core = loaded(demo)
    core.handle_robot_state(state(demo.poses[0]))
    assert core.handle_scene(scene(demo, 4)).applied
    first_sample(core)
    end = offset(demo.poses[0], (0.04, 0.07, -0.04), yaw_deg=-10.0)
    core.handle_robot_state(state(end, moving=True))  # executing: nothing yet
    assert not core.needs_work
    outcome = core.handle_robot_state(state(end))  # at rest
    assert outcome is not None and outcome.applied and outcome.seq == 4
    assert core.needs_work and core.restarts == 1 and core.scenes_applied == 1
    assert_on(first_sample(core), end)
    traj = core.trajectory(T0)
    assert traj is not None and traj.scene_seq == 4  # the same scene, from the new start
    assert core.handle_robot_state(state(end)) is None  # resting there: done once
    # A scene during the next motion keeps that start (the one being executed).
    core.handle_robot_state(state(demo.poses[0], moving=True))
    assert core.handle_scene(scene(demo, 5)).applied
    assert_on(first_sample(core), end)


def test_an_explicit_robot_start_wins(demo: Demonstration) -> None:
    core = loaded(demo)
    explicit = offset(demo.poses[0], (0.0, 0.05, 0.02))
    core.handle_robot_state(state(offset(demo.poses[0], (0.06, 0.0, 0.0))))
    assert core.handle_scene(scene(demo, 1, start=explicit)).applied
    assert_on(first_sample(core), explicit)
    assert core.handle_robot_state(state(offset(demo.poses[0], (-0.05, 0.0, 0.0)))) is None
    assert not core.needs_work
    assert_on(first_sample(core), explicit)


def test_a_move_below_the_tolerance_does_not_re_adapt(demo: Demonstration) -> None:
    core = loaded(demo)
    core.handle_robot_state(state(demo.poses[0]))
    assert core.handle_scene(scene(demo, 1)).applied
    first_sample(core)
    revision = core.revision
    nudged = offset(demo.poses[0], (0.0006, -0.0005, 0.0), yaw_deg=0.3)  # 0.8 mm, 0.3°
    assert core.handle_robot_state(state(nudged)) is None
    assert core.revision == revision and not core.needs_work and core.restarts == 0
    # Just past either tolerance it does.
    assert start_moved(demo.poses[0], offset(demo.poses[0], (1.2 * START_TOLERANCE_M, 0, 0)))
    assert start_moved(demo.poses[0], offset(demo.poses[0], (0, 0, 0), yaw_deg=0.6))
    assert core.handle_robot_state(state(offset(demo.poses[0], (0.002, 0.0, 0.0)))) is not None
    assert core.restarts == 1


def test_a_bad_robot_state_is_counted_and_changes_nothing(demo: Demonstration) -> None:
    core = loaded(demo)
    outcome = core.handle_robot_state(b"\x93not a state")
    assert outcome is not None and not outcome.applied and outcome.error is not None
    assert core.errors == {"robot_state": 1}
    assert core.handle_scene(scene(demo, 1)).applied
    assert_on(first_sample(core), demo.poses[0])
