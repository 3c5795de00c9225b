"""Decoding refuses every invalid payload with one DecodeError whose one-line text names the field.

The payloads are written by hand in the documented wire format (docs/messages.md), as a foreign
sender would write them, so they can hold what no valid message object can.
"""

from __future__ import annotations

import re
from typing import Any

import msgpack
import numpy as np
import pytest

from shared.contract import (
    DecodeError,
    DemonstrationMsg,
    InvalidMessage,
    RobotState,
    SceneUpdate,
    codec,
    decode,
    encode,
)
from shared.contract.fields import MAX_SAMPLES

UNIT = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]


def ext(arr: np.ndarray[Any, Any], dtype: str | None = None, shape: Any = None) -> msgpack.ExtType:
    """An array in the wire format; ``dtype``/``shape`` override the header to lie about it."""
    header = [dtype or arr.dtype.str, list(arr.shape) if shape is None else shape, arr.tobytes()]
    return msgpack.ExtType(codec.ARRAY_EXT, msgpack.packb(header, use_bin_type=True))


def demo_body(**override: Any) -> dict[str, Any]:
    body: dict[str, Any] = {
        "name": "pour",
        "times": ext(np.array([0.0, 1.0])),
        "poses": ext(np.array([UNIT, UNIT])),
        "references": [],
        "gripper": None,
        "extras": [],
        "version": 0,
    }
    body.update(override)
    return body


def wire(body: Any, schema: Any = DemonstrationMsg.SCHEMA) -> bytes:
    payload: bytes = msgpack.packb({"schema": schema, "body": body}, use_bin_type=True)
    return payload


def expect_error(payload: bytes, pattern: str, cls: Any = DemonstrationMsg) -> None:
    with pytest.raises(DecodeError, match=pattern) as info:
        decode(payload, cls)
    assert "\n" not in str(info.value)


def test_a_hand_written_payload_decodes() -> None:
    # The reference point for every case below: only the named field is broken there.
    msg = decode(wire(demo_body()), DemonstrationMsg)
    assert msg.name == "pour" and msg.poses.shape == (2, 7)


@pytest.mark.parametrize(
    ("payload", "pattern"),
    [
        (
            wire(demo_body(), schema="pbd.scene_update/1"),
            "expected pbd.demonstration, got pbd.scene_update",
        ),
        (
            wire(demo_body(), schema="pbd.demonstration/2"),
            "version 2 of pbd.demonstration is not supported",
        ),
        (wire(demo_body(), schema="demonstration"), "schema: expected a tag like"),
        (wire(demo_body(), schema=None), "schema"),
        (msgpack.packb([1, 2]), "expected a map with 'schema' and 'body'"),
        (b"\xc1garbage", "payload: not a msgpack message"),
        (
            encode(DemonstrationMsg("d", np.array([0.0, 1.0]), np.array([UNIT, UNIT])))[:-5],
            "payload: not a msgpack message",
        ),
        (b"", "payload: not a msgpack message"),
    ],
)
def test_bad_envelope(payload: bytes, pattern: str) -> None:
    expect_error(payload, pattern)


@pytest.mark.parametrize(
    ("override", "pattern"),
    [
        (
            {"poses": ext(np.array([UNIT[:6], UNIT[:6]]))},
            r"poses: expected shape \(n, 7\), got \(2, 6\)",
        ),
        ({"poses": ext(np.array(UNIT))}, r"poses: expected shape \(n, 7\), got \(7,\)"),
        ({"times": ext(np.array([0.0, 1.0, 2.0]))}, "times: 3 values for 2 poses"),
        ({"times": ext(np.array([0.0, np.nan]))}, "times: NaN or infinite value at flat index 1"),
        ({"poses": ext(np.array([UNIT, [0, np.inf, 0, 0, 0, 0, 1]]))}, "poses: NaN or infinite"),
        (
            {"poses": ext(np.array([UNIT, [0, 0, 0, 0, 0, 0, 1.1]]))},
            r"poses: quaternion length 1\.1 is not 1 \(row 1\)",
        ),
        ({"poses": ext(np.array([UNIT, [0, 0, 0, 0, 0, 0, 0]]))}, "poses: quaternion length 0"),
        ({"gripper": ext(np.array([0.0, -np.inf]))}, "gripper: infinite value"),
        ({"name": 5}, "name: expected a string"),
        ({"version": "3"}, "version: expected an integer"),
        ({"version": True}, "version: expected an integer"),
        ({"references": {"cup": 1}}, "field references: expected an array"),
        (
            {"references": [{"id": "cup", "pose": UNIT}]},
            re.escape("pbd.demonstration/1: field references[0].radius is missing"),
        ),
        (
            {"references": [{"id": "cup", "pose": [0, 0, 0, 1, 1, 0, 0], "radius": 0.1}]},
            "reference 'cup' pose: quaternion",
        ),
        ({"extras": [{"a": 1}]}, "extras: 1 values for 2 samples"),
        (
            {"times": ext(np.array([0.0, 1.0]), dtype="|O")},
            "field times: array dtype '|O' not allowed",
        ),
        (
            {"times": ext(np.array([0.0, 1.0]), shape=[3])},
            "field times: array byte length does not match shape",
        ),
        ({"times": ext(np.array([0.0, 1.0]), shape=[-2])}, "field times: bad array shape"),
        ({"times": msgpack.ExtType(9, b"")}, "field times: unknown msgpack extension type 9"),
        (
            {"times": msgpack.ExtType(codec.ARRAY_EXT, b"\x01")},
            r"field times: array extension body is not \[dtype, shape, bytes\]",
        ),
        ({"times": None}, "field times: must not be nil"),
    ],
)
def test_bad_field(override: dict[str, Any], pattern: str) -> None:
    expect_error(wire(demo_body(**override)), pattern)


def test_missing_field_is_named() -> None:
    body = demo_body()
    del body["poses"]
    expect_error(wire(body), re.escape("pbd.demonstration/1: field poses is missing"))


def test_unknown_fields_are_ignored() -> None:
    # Adding an optional field keeps the version: old readers must still read new payloads.
    assert decode(wire(demo_body(comment="new in a later build")), DemonstrationMsg).name == "pour"


def test_bad_nested_pose_in_another_message() -> None:
    body = {"joint_positions": [0.0], "tool_pose": [0, 0, 0, 1, 0, 0, 1], "source_time": 1.0}
    expect_error(wire(body, RobotState.SCHEMA), "tool_pose: quaternion length 1.41421", RobotState)
    body = {"references": [], "source_time": 1.0, "seq": 0, "robot_start": [0, 0, 0]}
    expect_error(wire(body, SceneUpdate.SCHEMA), r"robot_start: expected shape \(7,\)", SceneUpdate)


def test_too_many_samples() -> None:
    n = MAX_SAMPLES + 1
    payload = wire(demo_body(times=ext(np.zeros(n)), poses=ext(np.zeros((1, 7)), shape=[n, 7])))
    expect_error(payload, f"field times: array of {n} rows, at most {MAX_SAMPLES} allowed")


def test_too_large_payload() -> None:
    expect_error(b"\x00" * (codec.MAX_PAYLOAD + 1), f"at most {codec.MAX_PAYLOAD} allowed")


def test_decode_error_is_a_value_error() -> None:
    assert issubclass(DecodeError, ValueError)


def test_plain_number_lists_are_accepted_for_arrays() -> None:
    # Senders in other languages may not implement the array extension.
    body = {"joint_positions": [0.1, 0.2], "tool_pose": UNIT, "source_time": 1.0, "gripper": 0}
    state = decode(wire(body, RobotState.SCHEMA), RobotState)
    assert state.joint_positions.tolist() == [0.1, 0.2] and state.gripper == 0.0
    assert state.moving is False  # a sender that predates the field: at rest


def test_encode_refuses_what_decode_would_refuse() -> None:
    # 1,000,000 samples fit without a gripper (61 MiB); with one they exceed 64 MiB.
    n = MAX_SAMPLES
    poses = np.tile(UNIT, (n, 1))
    fits = DemonstrationMsg("long", np.zeros(n), poses)
    assert len(encode(fits)) <= codec.MAX_PAYLOAD
    too_big = DemonstrationMsg("long", np.zeros(n), poses, gripper=np.zeros(n))
    with pytest.raises(
        InvalidMessage, match=r"pbd.demonstration/1: encoded size \d+ bytes exceeds"
    ):
        encode(too_big)


def test_a_long_string_for_an_array_gives_a_short_error() -> None:
    # numpy's conversion error quotes the string it failed on: the error line must not grow with
    # the payload (found by the soak's fuzzing, a 4 KB string in a trajectory's gripper).
    payload = wire(demo_body(gripper="x" * 5000))
    expect_error(payload, r"gripper: not an array of numbers \(could not convert")
    with pytest.raises(DecodeError) as info:
        decode(payload, DemonstrationMsg)
    assert len(str(info.value)) < 300
