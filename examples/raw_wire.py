"""The wire without the project: publish a scene update and read the adapted trajectory, with
nothing but ``zenoh`` and ``msgpack`` (docs/messages.md is all it follows).

    python examples/raw_wire.py [--connect tcp/127.0.0.1:7447] [--dx 0.02]

It asks the engine for its scene (``pbd/engine/scene``), moves the cup by ``dx`` metres along x,
publishes that on ``pbd/scene/update`` (schema ``pbd.scene_update/1``), waits for the
trajectory answering it on ``pbd/engine/trajectory``, prints its last pose, and puts the cup
back. Arrays travel as msgpack extension type 1: ``[dtype, shape, raw little-endian bytes]``.
"""

from __future__ import annotations

import argparse
import array
import json
import sys
import time
from typing import Any

import msgpack
import zenoh

ARRAY_EXT = 1  # msgpack extension type of an array (docs/messages.md, "Wire format")


def _ext_hook(code: int, data: bytes) -> Any:
    """An array as a flat list of floats and its shape (no NumPy needed)."""
    if code != ARRAY_EXT:
        return msgpack.ExtType(code, data)
    dtype, shape, raw = msgpack.unpackb(data)
    if dtype != "<f8":
        raise ValueError(f"this example reads float64 arrays only, got {dtype}")
    values = array.array("d", raw)
    if sys.byteorder != "little":
        values.byteswap()
    return {"shape": shape, "values": values.tolist()}


def _pack_array(values: list[float], shape: list[int]) -> msgpack.ExtType:
    raw = array.array("d", values)
    if sys.byteorder != "little":
        raw.byteswap()
    return msgpack.ExtType(ARRAY_EXT, msgpack.packb(["<f8", shape, raw.tobytes()]))


def _decode(payload: bytes, schema: str) -> dict[str, Any]:
    msg = msgpack.unpackb(payload, ext_hook=_ext_hook)
    if msg.get("schema") != schema:
        raise ValueError(f"expected {schema}, got {msg.get('schema')}")
    body: dict[str, Any] = msg["body"]
    return body


def _get(session: zenoh.Session, key: str, schema: str) -> dict[str, Any]:
    for reply in session.get(key, timeout=5.0):
        if reply.ok is not None:
            return _decode(reply.ok.payload.to_bytes(), schema)
    raise SystemExit(f"{key}: no answer (is make up running?)")


def _scene(body: dict[str, Any], seq: int, cup_dx: float) -> bytes:
    """The engine's scene ``body`` as a new update, the cup moved by ``cup_dx`` [m]."""

    def entry(ref: dict[str, Any]) -> dict[str, Any]:
        pose = list(ref["pose"]["values"])
        if ref["id"] == "cup":
            pose[0] += cup_dx
        return {"id": ref["id"], "pose": _pack_array(pose, [7]), "radius": ref["radius"]}

    update = {
        "references": [entry(r) for r in body["references"]],
        "obstacles": [entry(o) for o in body["obstacles"]],
        "source_time": time.time(),
        "seq": seq,
        "robot_start": None,  # below: the engine's, if its scene has one
    }
    if body.get("robot_start") is not None:
        update["robot_start"] = _pack_array(body["robot_start"]["values"], [7])
    payload: bytes = msgpack.packb({"schema": "pbd.scene_update/1", "body": update})
    return payload


def _matching(publisher: zenoh.Publisher) -> bool:
    """Whether a subscriber is routed to ``publisher`` (the flag is its status's ``matching``:
    the 1.10 type stubs call the status itself a bool)."""
    status: Any = publisher.matching_status
    return bool(status.matching)


def _converged(arrived: list[dict[str, Any]], seq: int, timeout_s: float) -> dict[str, Any]:
    """The first converged trajectory answering scene ``seq`` that arrives within the time."""
    deadline = time.monotonic() + timeout_s
    while True:
        for traj in list(arrived):
            if traj["scene_seq"] == seq and traj["converged"]:
                return traj
        if time.monotonic() > deadline:
            raise SystemExit(f"no converged trajectory for scene {seq} within {timeout_s} s")
        time.sleep(0.01)


def main(endpoint: str, dx: float) -> int:
    config = zenoh.Config()
    config.insert_json5("mode", json.dumps("client"))
    config.insert_json5("connect/endpoints", json.dumps([endpoint]))
    config.insert_json5("scouting/multicast/enabled", "false")
    with zenoh.open(config) as session:
        scene = _get(session, "pbd/engine/scene", "pbd.scene_update/1")
        arrived: list[dict[str, Any]] = []

        def on_trajectory(sample: zenoh.Sample) -> None:
            arrived.append(_decode(sample.payload.to_bytes(), "pbd.adapted_trajectory/1"))

        with (
            session.declare_subscriber("pbd/engine/trajectory", on_trajectory),
            session.declare_publisher("pbd/scene/update") as pub,
        ):
            deadline = time.monotonic() + 5.0
            # Until the engine's subscriber is routed to us (~0.2 s) a put is lost.
            while not _matching(pub):
                if time.monotonic() > deadline:
                    raise SystemExit("no engine subscribes to pbd/scene/update")
                time.sleep(0.02)
            for seq, offset in ((scene["seq"] + 1, dx), (scene["seq"] + 2, 0.0)):
                pub.put(_scene(scene, seq, offset))
                traj = _converged(arrived, seq, 10.0)
                n, _ = traj["poses"]["shape"]
                last = traj["poses"]["values"][(n - 1) * 7 : n * 7]
                latency_ms = (traj["publish_time"] - traj["source_time"]) * 1000
                print(
                    f"scene {seq} (cup {offset:+.3f} m in x): converged, {n} samples, last pose "
                    f"{[round(v, 4) for v in last]}, {latency_ms:.1f} ms after the update"
                )
    return 0


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--connect", default="tcp/127.0.0.1:7447", metavar="ENDPOINT")
    parser.add_argument("--dx", type=float, default=0.02, help="cup offset along x [m]")
    args = parser.parse_args()
    raise SystemExit(main(args.connect, args.dx))
