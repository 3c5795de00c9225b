"""Messages convert to the engine's model and back without losing anything."""

from __future__ import annotations

import numpy as np
import pytest

from shared.contract import DemonstrationMsg, SceneUpdate, decode, encode
from shared.contract.convert import (
    demonstration_from_msg,
    demonstration_to_msg,
    scene_from_msg,
    scene_to_msg,
)
from shared.contract.fields import Array
from shared.engine.errors import InvalidDemonstration
from shared.engine.model import Demonstration, Reference, Scene


def poses(n: int, seed: int) -> Array:
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return np.concatenate((rng.uniform(-1, 1, (n, 3)), q), axis=1)


CUP = Reference("cup", poses(1, 1)[0], 0.04)
BOWL = Reference("bowl", poses(1, 2)[0], 0.1)


def test_demonstration_round_trip_through_the_wire() -> None:
    n = 30
    demo = Demonstration(
        name="pour",
        times=np.linspace(0, 3, n),
        poses=poses(n, 3),
        references=(CUP, BOWL),
        gripper=np.where(np.arange(n) < 5, np.nan, 0.02),
        extras=tuple({"phase": "reach" if i < 10 else "pour", "i": i} for i in range(n)),
    )
    msg = decode(encode(demonstration_to_msg(demo, version=2)), DemonstrationMsg)
    assert msg.version == 2
    back = demonstration_from_msg(msg)
    assert back.name == demo.name and back.extras == demo.extras
    np.testing.assert_array_equal(back.times, demo.times)
    np.testing.assert_allclose(back.poses, demo.poses, atol=1e-15)
    np.testing.assert_array_equal(back.gripper, demo.gripper)
    assert [r.id for r in back.references] == ["cup", "bowl"]
    np.testing.assert_allclose(back.reference("bowl").pose, BOWL.pose, atol=1e-15)
    assert back.reference("bowl").radius == BOWL.radius


def test_default_extras_travel_as_nothing() -> None:
    demo = Demonstration("d", np.array([0.0, 1.0]), poses(2, 4), ())
    msg = demonstration_to_msg(demo)
    assert msg.extras == () and msg.gripper is None
    assert demonstration_from_msg(msg).extras == ({}, {})


def test_a_valid_message_can_still_be_refused_by_the_model() -> None:
    msg = DemonstrationMsg("one", np.array([0.0]), poses(1, 5))  # one sample: well-formed data
    with pytest.raises(InvalidDemonstration, match="at least 2 samples"):
        demonstration_from_msg(msg)


def test_scene_round_trip_through_the_wire() -> None:
    scene = Scene.of(
        [CUP, BOWL], robot_start=poses(1, 6)[0], obstacles=[Reference("box", poses(1, 7)[0], 0.2)]
    )
    msg = decode(encode(scene_to_msg(scene, source_time=12.5, seq=9)), SceneUpdate)
    assert (msg.source_time, msg.seq) == (12.5, 9)
    back = scene_from_msg(msg)
    assert sorted(back.references) == ["bowl", "cup"]
    np.testing.assert_allclose(back.references["cup"].pose, CUP.pose, atol=1e-15)
    np.testing.assert_allclose(back.robot_start, scene.robot_start, atol=1e-15)  # type: ignore[arg-type]
    assert [o.id for o in back.obstacles] == ["box"] and back.obstacles[0].radius == 0.2


def test_scene_without_start_keeps_none() -> None:
    back = scene_from_msg(scene_to_msg(Scene.of([CUP]), source_time=0.0, seq=0))
    assert back.robot_start is None and back.obstacles == ()
