"""Every message type survives encode → decode unchanged, NumPy scalars included."""

from __future__ import annotations

import dataclasses
import re
from typing import Any

import msgpack
import numpy as np
import pytest

from shared.contract import (
    MESSAGE_TYPES,
    AdaptedTrajectory,
    DemoCatalog,
    DemoDeleted,
    DemoInfo,
    DemonstrationMsg,
    DemoRef,
    EngineStatus,
    ErrorReply,
    InvalidMessage,
    Observation,
    ReferenceEntry,
    ReferencePoses,
    RobotCommand,
    RobotState,
    RobotStatus,
    SceneUpdate,
    TeachStart,
    decode,
    encode,
)
from shared.contract.fields import Array

RNG = np.random.default_rng(7)
T0 = 1_797_000_000.25  # [s] a Unix time


# A NumPy int, float and bool where the fields say int, float and bool: accepted on purpose.
LOOSE_SCALARS: tuple[Any, ...] = (np.int64(3), np.float32(0.5), np.bool_(True))


# Records given as plain dicts (fields are typed as records).
NOT_RECORDS: Any = ({"id": "x"},)
NOT_MAPS: Any = (1, 2)


def arr(values: Any) -> Array:
    """A float array from a literal (fields are typed as arrays)."""
    return np.array(values, dtype=np.float64)


def random_poses(n: int) -> Array:
    q = RNG.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return np.concatenate((RNG.uniform(-1.0, 1.0, size=(n, 3)), q), axis=1)


CUP = ReferenceEntry("cup", random_poses(1)[0], 0.04)
BOWL = ReferenceEntry("bowl", random_poses(1)[0], 0.09)
N = 50
GRIPPER = np.where(np.arange(N) % 7 == 0, np.nan, np.linspace(0.0, 0.08, N))

EXAMPLES: list[Any] = [
    SceneUpdate((CUP, BOWL), T0, 12, robot_start=random_poses(1)[0], obstacles=(BOWL,)),
    SceneUpdate((), T0, 0),
    ReferencePoses(
        (
            Observation("cup", True, CUP.pose),
            Observation("bowl", False),
            Observation("x", False, BOWL.pose),
        ),
        T0,
        np.int64(3),  # type: ignore[arg-type]  # NumPy scalars are accepted on purpose
    ),
    DemonstrationMsg(
        "pour",
        np.linspace(0.0, 4.9, N),
        random_poses(N),
        (CUP, BOWL),
        gripper=GRIPPER,
        extras=tuple(
            {"force": np.float32(0.5 * i), "tag": "a", "k": [np.int64(i)]} for i in range(N)
        ),
        version=4,
    ),
    DemonstrationMsg("bare", arr([0.0, 1.0]), random_poses(2)),
    AdaptedTrajectory(
        "pour",
        np.linspace(0, 1, N),
        random_poses(N),
        120,
        np.float32(0.25),  # type: ignore[arg-type]  # a NumPy scalar, accepted on purpose
        1e-4,
        True,
        12,
        T0,
        T0 + 0.1,
        gripper=GRIPPER,
        obstacles=(BOWL,),
    ),
    EngineStatus("adapting", 17, 0.5, False, T0, demo_name="pour", errors={"decode": 2}),
    EngineStatus("idle", 0, 0.0, False, T0),
    RobotState(RNG.uniform(-2, 2, 7), random_poses(1)[0], T0, gripper=0.03, moving=True),
    RobotState(np.zeros(6), random_poses(1)[0], T0),
    RobotCommand("execute", 5, T0, demo_name="pour", scene_seq=12),
    RobotCommand("stop", 6, T0),
    ErrorReply("not_found", "demonstration 'pour' has no live version"),
    DemoRef("pour", 3),
    DemoRef("pour"),
    DemoCatalog((DemoInfo("pour", 3, 2, T0), DemoInfo("wipe", 1, 1, T0))),
    DemoDeleted("pour", (1, 3)),
    RobotStatus(
        "executing",
        T0,
        "sim",
        task="execute",
        demo_name="pour",
        scene_seq=3,
        progress=1.5,
        duration=4.0,
        command_seq=7,
        errors={"infeasible": 1},
    ),
    RobotStatus(
        "idle",
        T0,
        "mock",
        teaching="wipe",
        error="demo 'x': 3 unreachable",
        error_time=T0,
        clearances={"box": 0.26, "shelf": -0.001},
    ),
    TeachStart("wipe", (ReferenceEntry("cup", random_poses(1)[0], 0.04),), T0),
]


def assert_same(a: Any, b: Any, path: str = "msg") -> None:
    """Field-by-field equality: arrays by value (NaN equal to NaN), records recursively."""
    assert type(a) is type(b), path
    if dataclasses.is_dataclass(a):
        for f in dataclasses.fields(a):
            assert_same(getattr(a, f.name), getattr(b, f.name), f"{path}.{f.name}")
    elif isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape, path
        np.testing.assert_array_equal(a, b, err_msg=path)
    elif isinstance(a, tuple | list):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same(x, y, f"{path}[{i}]")
    elif isinstance(a, dict):
        assert a.keys() == b.keys(), path
        for k in a:
            assert_same(a[k], b[k], f"{path}.{k}")
    else:
        assert a == b, f"{path}: {a!r} != {b!r}"


def test_examples_cover_every_message_type() -> None:
    assert {type(m) for m in EXAMPLES} == set(MESSAGE_TYPES.values())


@pytest.mark.parametrize("msg", EXAMPLES, ids=lambda m: type(m).__name__)
def test_round_trip(msg: Any) -> None:
    payload = encode(msg)
    back = decode(payload, type(msg))
    assert_same(msg, back)
    assert encode(back) == payload  # deterministic bytes: safe to compare or hash


def test_an_adapted_trajectory_without_obstacles_decodes_with_none() -> None:
    # Older engines do not send the field: it is optional, and empty when absent.
    traj = next(m for m in EXAMPLES if isinstance(m, AdaptedTrajectory))
    top = msgpack.unpackb(encode(traj), raw=False)  # arrays stay msgpack ExtType values
    del top["body"]["obstacles"]
    back = decode(msgpack.packb(top, use_bin_type=True), AdaptedTrajectory)
    assert back.obstacles == () and back.demo_name == "pour"


def test_numpy_scalars_become_plain_numbers() -> None:
    demo = next(m for m in EXAMPLES if isinstance(m, DemonstrationMsg))
    back = decode(encode(demo), DemonstrationMsg)
    assert type(back.extras[3]["force"]) is float and back.extras[3]["force"] == 1.5
    assert type(back.extras[3]["k"][0]) is int
    iteration, energy, converged = LOOSE_SCALARS
    status = decode(encode(EngineStatus("ready", iteration, energy, converged, T0)), EngineStatus)
    assert (type(status.iteration), type(status.energy), type(status.converged)) == (
        int,
        float,
        bool,
    )


def test_arrays_are_read_only_float64_copies() -> None:
    poses = random_poses(3)
    msg = DemonstrationMsg("d", arr([0.0, 1.0, 2.0]), poses)
    poses[0, 0] = 99.0
    assert msg.poses[0, 0] != 99.0 and msg.poses.dtype == np.float64
    with pytest.raises(ValueError, match="read-only"):
        msg.poses[0, 0] = 1.0


def test_nearly_unit_quaternions_are_renormalised() -> None:
    pose = np.array([0, 0, 0, 0, 0, 0, 1.0005])
    assert np.linalg.norm(ReferenceEntry("a", pose, 0.1).pose[3:]) == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize(
    ("build", "field"),
    [
        (lambda: SceneUpdate((CUP, CUP), T0, 0), "references: ids repeat"),
        (lambda: SceneUpdate((CUP,), T0, -1), "seq"),
        (
            lambda: SceneUpdate(NOT_RECORDS, T0, 0),
            "references[0]: expected a ReferenceEntry, got dict",
        ),
        (
            lambda: DemonstrationMsg("d", arr([0, 1]), random_poses(2), extras=NOT_MAPS),
            "extras[0]: expected a map",
        ),
        (lambda: ReferenceEntry("a", arr([0, 0, 0, 0, 0, 0, 1]), -0.1), "radius"),
        (lambda: Observation("a", True), "pose: required"),
        (lambda: DemonstrationMsg("d", arr([0.0, 1.0]), random_poses(3)), "times: 2 values for 3"),
        (
            lambda: DemonstrationMsg("d", arr([1.0, 0.0]), random_poses(2)),
            "times: must not decrease",
        ),
        (
            lambda: DemonstrationMsg(
                "d", arr([0.0, 1.0]), random_poses(2), gripper=arr([0.0, np.inf])
            ),
            "gripper",
        ),
        (lambda: DemonstrationMsg("d", arr([0.0, 1.0]), random_poses(2), extras=({},)), "extras"),
        (
            lambda: DemonstrationMsg(
                "d", arr([0, 1]), random_poses(2), extras=({"x": object()},) * 2
            ),
            "extras[0].x",
        ),
        (lambda: DemonstrationMsg("", arr([0.0, 1.0]), random_poses(2)), "name"),
        (lambda: EngineStatus("dancing", 0, 0.0, False, T0), "state"),
        (lambda: RobotCommand("execute", 0, T0), "required by action 'execute'"),
        (lambda: RobotCommand("jump", 0, T0), "action"),
        (lambda: ErrorReply("oops", "x"), "code"),
        (lambda: DemoRef("d", 0), "version"),
    ],
)
def test_invalid_messages_cannot_be_built(build: Any, field: str) -> None:
    with pytest.raises(InvalidMessage, match=re.escape(field)):
        build()


def test_a_scene_lists_its_objects_references_first() -> None:
    scene = SceneUpdate((CUP,), T0, 3, obstacles=(BOWL,))
    assert [o.id for o in scene.objects] == ["cup", "bowl"]
    assert [o.id for o in decode(encode(scene), SceneUpdate).objects] == ["cup", "bowl"]
