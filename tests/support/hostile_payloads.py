"""Hostile payloads for fuzzing the wire: hypothesis strategies and a fixed set of known attacks.

A payload for a key that expects message class ``cls`` is drawn from four families, so that
every layer of a reader is reached: random bytes (the unpacker), msgpack of the right shape with
values of any type (the schema and field checks), a *valid* message of ``cls`` with one field
replaced by a hostile value (the checks deep inside a record: a reference's pose, an extras
record), and valid messages with extreme but finite values (the service behind the contract).
:data:`KNOWN` holds the attacks found by hand (issue 12): deep nesting, 50 MB of empty arrays,
50,000 obstacles, a cup at x = 1e300, version 2**64 − 1, names with NUL, U+202E or ``..``.
"""

from __future__ import annotations

import dataclasses
import functools
import time
from collections.abc import Iterator
from typing import Any

import msgpack
import numpy as np
from hypothesis import strategies as st

from shared.contract import (
    DemonstrationMsg,
    DemoRef,
    EngineStatus,
    Observation,
    ReferenceEntry,
    ReferencePoses,
    RobotCommand,
    RobotState,
    SceneUpdate,
    TeachStart,
    codec,
    encode,
)
from shared.contract.messages import AdaptedTrajectory

UNIT = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])
CUP = np.array([0.5, -0.15, 0.045, 0.0, 0.0, 0.0, 1.0])

#: Strings that have broken or fooled readers: control and bidirectional characters, paths,
#: lengths just past the limits, and the names and ids the system itself uses.
HOSTILE_TEXT = st.one_of(
    st.sampled_from(
        [
            "", "\x00", "pick\x00place", "a\u202eb", "\u200b", "../../etc/passwd", "..", "/",
            "C:\\Windows", "\n", "cup\r\n", " ", "pick_place", "cup", "tray", "box", "execute",
            "stop", "ready", "idle", "x" * 129, "x" * 4097, "é" * 5000, "%s%n{0}", "\x1b[2J",
        ]
    ),
    st.text(max_size=40),
)  # fmt: skip

#: Numbers at the edges: NaN, infinities, 1e300 (finite, and its square overflows), the int64
#: and uint64 ends, negative zero, the smallest subnormal.
NUMBERS = st.one_of(
    st.sampled_from([0, -1, 1e300, -1e300, 5e-324, -0.0, 2**63 - 1, 2**63, 2**64 - 1, -(2**63)]),
    st.integers(min_value=-(2**63), max_value=2**64 - 1),
    st.floats(allow_nan=True, allow_infinity=True),
)


def _ext(dtype: str, shape: list[int], raw: bytes) -> msgpack.ExtType:
    body = msgpack.packb([dtype, shape, raw], use_bin_type=True)
    return msgpack.ExtType(codec.ARRAY_EXT, body)


#: Array extensions: honest ones of hostile numbers, and ones whose header lies.
ARRAYS = st.one_of(
    st.builds(
        lambda values: _ext("<f8", [7], np.asarray(values, dtype=np.float64).tobytes()),
        st.lists(NUMBERS.map(float), min_size=7, max_size=7),
    ),
    st.builds(
        _ext,
        st.sampled_from(["<f8", "<f4", "|O", ">f8", "<i8", "|u1", "x" * 20]),
        st.lists(st.integers(min_value=-1, max_value=2**40), max_size=6),
        st.binary(max_size=64),
    ),
)

SCALARS = st.one_of(st.none(), st.booleans(), NUMBERS, HOSTILE_TEXT, st.binary(max_size=32))

#: Any value: scalars, arrays and nested lists and maps of them.
VALUES = st.recursive(
    st.one_of(SCALARS, ARRAYS),
    lambda inner: st.one_of(
        st.lists(inner, max_size=6), st.dictionaries(HOSTILE_TEXT, inner, max_size=6)
    ),
    max_leaves=24,
)


def _reference(ref_id: str, pose: np.ndarray[Any, Any] = CUP) -> ReferenceEntry:
    return ReferenceEntry(ref_id, pose, 0.045)


def valid_samples(now: float) -> dict[str, Any]:
    """One valid message of each request or published class, by schema tag."""
    times = np.linspace(0.0, 1.0, 5)
    poses = np.tile(CUP, (5, 1))
    samples: list[Any] = [
        SceneUpdate((_reference("cup"),), now, 1, UNIT, (_reference("box"),)),
        RobotState(np.zeros(7), UNIT, now),
        EngineStatus("adapting", 3, 0.1, False, now, "pick_place", {"decode": 1}, 1),
        AdaptedTrajectory("pick_place", times, poses, 1, 0.1, 0.0, False, 1, now, now),
        RobotCommand("execute", 1, now, "pick_place", 1),
        DemoRef("pick_place", 1),
        DemonstrationMsg("fuzz", times, poses, (_reference("cup"),), extras=({"k": 1},) * 5),
        TeachStart("fuzz", (_reference("cup"),), now),
        ReferencePoses((Observation("cup", True, CUP, now),), now, 1),
    ]
    return {type(m).SCHEMA: m for m in samples}


def _wire(schema: Any, body: Any) -> bytes:
    payload: bytes = msgpack.packb({"schema": schema, "body": body}, use_bin_type=True)
    return payload


def _mutated(sample: Any, data: st.DataObject) -> bytes:
    """``sample`` on the wire with one field (or one field of a nested record) made hostile."""
    body = msgpack.unpackb(encode(sample), raw=False, ext_hook=msgpack.ExtType)["body"]
    target = body
    field = data.draw(st.sampled_from(sorted(body)), label="field")
    items = target[field] if isinstance(target[field], list) else []
    nested: list[int] = [i for i, v in enumerate(items) if isinstance(v, dict)]
    deeper: bool = data.draw(st.booleans(), label="deeper")
    if nested and deeper:
        target = target[field][data.draw(st.sampled_from(nested), label="record")]
        field = data.draw(st.sampled_from(sorted(target)), label="nested field")
    target[field] = data.draw(VALUES, label="value")
    return _wire(sample.SCHEMA, body)


@st.composite
def payloads(draw: st.DrawFn, schema: str | None) -> bytes:
    """A hostile payload for a key whose request (or message) schema is ``schema``."""
    sample = valid_samples(time.time()).get(schema) if schema is not None else None
    family = draw(st.sampled_from(["bytes", "shape", "mutated", "mutated", "extreme"]))
    if family == "bytes":
        return draw(st.binary(max_size=512))
    if family == "shape" or sample is None:
        tag = draw(st.one_of(st.just(schema), HOSTILE_TEXT, SCALARS))
        return _wire(tag, draw(st.one_of(VALUES, st.dictionaries(HOSTILE_TEXT, VALUES))))
    if family == "mutated":
        return _mutated(sample, draw(st.data()))
    return _extreme(sample, draw(st.floats(-1e300, 1e300)))


def _extreme(sample: Any, value: float) -> bytes:
    """``sample`` with every pose position and float moved to ``value``: valid, and absurd."""
    changes: dict[str, Any] = {}
    for fld in dataclasses.fields(sample):
        current = getattr(sample, fld.name)
        if isinstance(current, float) and fld.name != "source_time":
            changes[fld.name] = abs(value)
        elif isinstance(current, tuple) and current and isinstance(current[0], ReferenceEntry):
            changes[fld.name] = tuple(_far(r, value) for r in current)
    try:
        return encode(dataclasses.replace(sample, **changes))
    except ValueError:  # refused on construction (a negative energy…): send the wire form
        return encode(sample)


def _far(ref: ReferenceEntry, value: float) -> ReferenceEntry:
    pose = ref.pose.copy()
    pose[0] = value
    return ReferenceEntry(ref.id, pose, ref.radius)


def known_attacks(schema: str | None) -> Iterator[bytes]:
    """The attacks of issue 12 (and their relatives) addressed to ``schema``: every key gets
    them before the random payloads (made one at a time: one of them is 50 MB; the bulky bodies
    are built once, see :func:`_bulk`)."""
    tag = schema or "pbd.none/1"
    head = _head(tag)
    empty_arrays, nested, many_references, many_obstacles = _bulk()
    now = time.time()
    yield head + empty_arrays  # 50 MB of empty arrays
    yield from (
        b"",
        b"\xc1",  # never used in msgpack
        b"\x91" * 100_000 + b"\xc0",  # deep nesting
        head + b"\x81\xa5extra" + b"\x91" * 1000 + b"\xc0",
        head + nested,
        b"\xdd\xff\xff\xff\xff",  # an array header claiming 4 billion elements
        head + many_references,
        _head(SceneUpdate.SCHEMA) + many_obstacles,
        encode(SceneUpdate((_reference("cup", np.array([1e300, 0, 0, 0, 0, 0, 1.0])),), now, 9)),
        encode(RobotState(np.zeros(7), np.array([0, 1e300, 0.3, 0, 0, 0, 1.0]), now)),
        _wire(DemoRef.SCHEMA, {"name": "pick_place", "version": 2**64 - 1}),
        _wire(DemoRef.SCHEMA, {"name": "../../etc/passwd"}),
        _wire(DemoRef.SCHEMA, {"name": "pick\x00place"}),
        _wire(DemoRef.SCHEMA, {"name": "a\u202eb"}),
        _wire(tag, {"name": "../../etc/passwd", "times": [0, 1], "poses": [UNIT.tolist()] * 2}),
        # A long string where numbers belong: numpy's error quotes it (the soak's fuzzing found
        # a 4,195-character error line this way).
        _wire(tag, {"name": "x", "times": "x" * 5000, "poses": "x" * 5000, "gripper": "x" * 5000}),
    )  # fmt: skip


def _head(schema: str) -> bytes:
    """The start of a ``{"schema": schema, "body": …}`` payload: a body's bytes follow."""
    head: bytes = b"\x82" + msgpack.packb("schema") + msgpack.packb(schema) + msgpack.packb("body")
    return head


@functools.cache
def _bulk() -> tuple[bytes, bytes, bytes, bytes]:
    """The bulky bodies, built once per process: 50 M empty arrays in ``extras``; a million
    nested empty arrays as ``references``; 50,000 references; 50,000 obstacles."""
    inner = b"\xdc" + (1000).to_bytes(2, "big") + b"\x90" * 1000
    obstacle = {"id": "o", "pose": UNIT.tolist(), "radius": 0.01}
    reference = {"id": "o", "pose": UNIT.tolist(), "radius": 0}
    scene = {"references": [], "source_time": 1.0, "seq": 1, "obstacles": [obstacle] * 50_000}
    return (
        b"\x81\xa6extras" + _empty_arrays(50_000_000),
        b"\x81\xaareferences" + b"\xdc" + (1000).to_bytes(2, "big") + inner * 1000,
        msgpack.packb({"references": [reference] * 50_000}),
        msgpack.packb(scene),
    )


def _empty_arrays(n: int) -> bytes:
    """A msgpack array of ``n`` empty arrays (``n`` + 5 bytes)."""
    return b"\xdd" + n.to_bytes(4, "big") + b"\x90" * n
