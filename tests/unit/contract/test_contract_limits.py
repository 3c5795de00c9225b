"""The contract's limits: hostile payloads are refused with one DecodeError, cheaply, at the edge.

Payloads are written by hand in the wire format (docs/messages.md) as a foreign sender would;
each case is one that decoded (or blew up) before the limits of shared.contract.limits existed.
"""

from __future__ import annotations

import gc
import sqlite3
import time
from pathlib import Path
from typing import Any

import msgpack
import numpy as np
import pytest

from services.demostore.handlers import handle
from services.demostore.store import DemoNotFound, DemoStore
from shared.contract import (
    DecodeError,
    DemoCatalog,
    DemonstrationMsg,
    DemoRef,
    ErrorReply,
    InvalidMessage,
    ReferenceEntry,
    SceneUpdate,
    codec,
    decode,
    encode,
    limits,
)

UNIT = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]


def wire(body: Any, schema: str) -> bytes:
    payload: bytes = msgpack.packb({"schema": schema, "body": body}, use_bin_type=True)
    return payload


def raw_wire(schema: str, field: str, value: bytes, **body: Any) -> bytes:
    """``body`` and ``field: value`` with ``value`` already packed (to write what msgpack-python
    would refuse to pack, such as 1,000 levels of nesting)."""
    head = b"\x82" + pack("schema") + pack(schema) + pack("body") + bytes([0x81 + len(body)])
    rest = b"".join(pack(k) + pack(v) for k, v in body.items())
    return head + rest + pack(field) + value


def pack(value: Any) -> bytes:
    packed: bytes = msgpack.packb(value, use_bin_type=True)
    return packed


def array(values: Any) -> msgpack.ExtType:
    arr = np.asarray(values, dtype=np.float64)
    header = [arr.dtype.str, list(arr.shape), arr.tobytes()]
    return msgpack.ExtType(codec.ARRAY_EXT, msgpack.packb(header, use_bin_type=True))


#: The fields of a valid scene and demonstration besides the one a test fills in.
SCENE = {"source_time": 1.0, "seq": 1}
DEMO = {"name": "pour", "times": array([0.0, 1.0]), "poses": array([UNIT, UNIT])}


def entry(i: int) -> dict[str, Any]:
    return {"id": f"o{i}", "pose": UNIT, "radius": 0.01}


def scene(**body: Any) -> bytes:
    return wire({"references": [], "source_time": 1.0, "seq": 1, **body}, SceneUpdate.SCHEMA)


def refused(payload: bytes, cls: Any, pattern: str) -> str:
    with pytest.raises(DecodeError, match=pattern) as info:
        decode(payload, cls)
    assert "\n" not in str(info.value)
    return str(info.value)


# -- sizes and structure --------------------------------------------------------------------


def test_a_small_message_past_its_payload_limit_is_refused_by_size() -> None:
    payload = scene(pad="x" * 100) + b"\x00" * limits.MAX_SMALL_PAYLOAD
    refused(payload, SceneUpdate, f"at most {limits.MAX_SMALL_PAYLOAD} allowed")
    assert codec.payload_limit(DemonstrationMsg) == limits.MAX_PAYLOAD


def test_fifty_megabytes_of_empty_arrays_are_refused_at_the_header() -> None:
    n = 50_000_000
    flat = b"\xdd" + n.to_bytes(4, "big") + b"\x90" * n
    t0 = time.perf_counter()
    payload = raw_wire(DemonstrationMsg.SCHEMA, "extras", flat, **DEMO)
    refused(payload, DemonstrationMsg, "max_array_len")
    # msgpack stops at the array's header: nothing of the 50 million lists is built.
    assert time.perf_counter() - t0 < 1.0


def test_nested_empty_arrays_stop_at_the_container_budget() -> None:
    # 1 MB of empty arrays inside a scene: within the size limit, but a million lists.
    inner = b"\xdc" + (1000).to_bytes(2, "big") + b"\x90" * 1000
    nested = b"\xdc" + (1000).to_bytes(2, "big") + inner * 1000
    payload = raw_wire(SceneUpdate.SCHEMA, "references", nested, **SCENE)
    assert len(payload) < limits.MAX_SMALL_PAYLOAD
    refused(payload, SceneUpdate, f"more than {limits.MAX_CONTAINERS} arrays and maps")


@pytest.mark.parametrize("collector_on", [True, False], ids=["collector-on", "collector-off"])
def test_decoding_leaves_the_garbage_collector_as_it_found_it(collector_on: bool) -> None:
    # The codec pauses the collector while msgpack builds containers; neither a decoded message
    # nor a refused one may leave it switched the other way.
    good = encode(SceneUpdate((), 1.0, 1))
    bad = b"\xdc\x00\x02\x90"  # an array, not a message
    was = gc.isenabled()
    try:
        gc.enable() if collector_on else gc.disable()
        decode(good, SceneUpdate)
        assert gc.isenabled() is collector_on
        with pytest.raises(DecodeError):
            decode(bad, SceneUpdate)
        assert gc.isenabled() is collector_on
    finally:
        gc.enable() if was else gc.disable()


def test_a_demonstration_with_samples_may_hold_many_containers() -> None:
    n = 2 * limits.MAX_CONTAINERS  # one extras record per sample: twice the small budget in maps
    times = np.linspace(0.0, 1.0, n)
    msg = DemonstrationMsg("big", times, np.tile(UNIT, (n, 1)), extras=({"k": 1},) * n)
    assert decode(encode(msg), DemonstrationMsg).extras[-1] == {"k": 1}


@pytest.mark.parametrize("kind", [b"\x91", b"\x81\xa1a"], ids=["arrays", "maps"])
@pytest.mark.parametrize("depth", [20, 1010, 100_000])
def test_deep_nesting_is_a_decode_error(kind: bytes, depth: int) -> None:
    deep = kind * depth + b"\xc0"
    cases: list[tuple[Any, str, dict[str, Any]]] = [
        (SceneUpdate, "references", SCENE),
        (DemonstrationMsg, "extras", DEMO),
    ]
    for cls, field, body in cases:
        with pytest.raises(DecodeError, match=r"nested|expected a"):
            decode(raw_wire(cls.SCHEMA, field, deep, **body), cls)
        with pytest.raises(DecodeError, match=r"schema|nested"):
            decode(b"\x82" + pack("schema") + deep + pack("body") + b"\x80", cls)


def test_a_string_past_the_longest_is_refused_before_it_is_built() -> None:
    refused(scene(pad="x" * (limits.MAX_STRING_BYTES + 1)), SceneUpdate, "max_str_len")


def test_counts_of_references_and_obstacles_are_bounded() -> None:
    most = limits.MAX_OBSTACLES
    decode(scene(obstacles=[entry(i) for i in range(most)]), SceneUpdate)
    refused(
        scene(obstacles=[entry(i) for i in range(most + 1)]),
        SceneUpdate,
        f"obstacles: {most + 1} entries, at most {most} allowed",
    )
    refs = [entry(i) for i in range(limits.MAX_REFERENCES + 1)]
    refused(scene(references=refs), SceneUpdate, "references: 257 entries, at most 256")


# -- names, ids and integers ----------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "pattern"),
    [
        ("../../etc/passwd", "U\\+002F \\(SOLIDUS\\) not allowed in a name"),
        ("a\\b", "REVERSE SOLIDUS"),
        ("pour..v2", "'..' not allowed"),
        ("pour\x00", "U\\+0000 at character 4 not allowed"),
        ("abc\u202edef", "U\\+202E \\(RIGHT-TO-LEFT OVERRIDE\\)"),
        ("line\nbreak", "U\\+000A"),
        ("zero\u200bwidth", "U\\+200B \\(ZERO WIDTH SPACE\\)"),
        (" pour", "must not begin or end with a space"),
        ("", "must not be empty"),
        ("x" * (limits.MAX_NAME + 1), f"at most {limits.MAX_NAME} allowed"),
    ],
)
def test_bad_demonstration_names_are_refused(name: str, pattern: str) -> None:
    refused(wire({"name": name}, DemoRef.SCHEMA), DemoRef, pattern)
    with pytest.raises(InvalidMessage, match=pattern):
        DemonstrationMsg(name, np.array([0.0, 1.0]), np.array([UNIT, UNIT]))


@pytest.mark.parametrize("name", ["pick_place", "sweep", "Tasse v2 (links)", "注ぐ-1", "a.b+c@d"])
def test_good_names_still_pass(name: str) -> None:
    assert decode(encode(DemoRef(name, 3)), DemoRef).name == name


def test_reference_ids_refuse_what_does_not_print_and_allow_separators() -> None:
    assert ReferenceEntry("shelf/top", np.array(UNIT), 0.1).id == "shelf/top"
    refused(scene(references=[{**entry(0), "id": "cup\u202e"}]), SceneUpdate, "U\\+202E")
    long_id = "x" * (limits.MAX_ID + 1)
    refused(scene(references=[{**entry(0), "id": long_id}]), SceneUpdate, "at most 128")


def test_integers_past_int64_are_refused() -> None:
    refused(wire({"name": "pour", "version": 2**64 - 1}, DemoRef.SCHEMA), DemoRef, "2\\*\\*63")
    assert decode(wire({"name": "pour", "version": 2**63 - 1}, DemoRef.SCHEMA), DemoRef).version
    refused(scene(seq=2**63), SceneUpdate, "seq: must be ≤")


# -- the store at the edge ------------------------------------------------------------------


def test_a_get_of_version_two_to_the_64_is_a_bad_request(tmp_path: Path) -> None:
    with DemoStore(tmp_path / "demos.sqlite") as store:
        payload = wire({"name": "pour", "version": 2**64 - 1}, DemoRef.SCHEMA)
        ok, answer = handle(store, "get", payload)
        assert not ok
        error = decode(answer, ErrorReply)
        assert error.code == "bad_request" and "version" in error.message
        with pytest.raises(DemoNotFound):  # the store itself never hands SQLite an overflow
            store.get("pour", 2**64 - 1)


def test_the_catalogue_leaves_out_a_name_stored_before_names_were_checked(
    tmp_path: Path,
) -> None:
    path = tmp_path / "demos.sqlite"
    with DemoStore(path) as store:
        store.put(DemonstrationMsg("pour", np.array([0.0, 1.0]), np.array([UNIT, UNIT])))
    with sqlite3.connect(path) as db:  # what an older release let through
        db.execute("INSERT INTO demo_versions VALUES (?, 1, 0.0, 0, x'00')", ("../../etc/passwd",))
    with DemoStore(path) as store:
        ok, answer = handle(store, "list", b"")
        assert ok
        assert [d.name for d in decode(answer, DemoCatalog).demos] == ["pour"]
