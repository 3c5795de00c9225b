"""``pbd scene show | set SCENE.json | move REF --xyz X Y Z [--rpy R P Y]``: the engine's scene.

``set`` and ``move`` publish a ``SceneUpdate`` as an operator tool would, numbered one past the
engine's current scene, and return once the engine reports that it adapts to it. ``move`` starts
from the scene the engine holds (asked on its ``scene`` queryable), so the other references keep
their current poses.

While a simulated camera runs (``make up``: perception with the synthetic source), ``set`` and
``move`` place the objects in the simulated world instead and wait until the engine's scene,
now perceived, follows (:mod:`shared.cli.simulation`). ``show`` marks the objects the camera
has lost (docs/perception.md, "Lost references") with how long ago it last saw them.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import zenoh
from scipy.spatial.transform import Rotation

from shared.contract.codec import encode
from shared.contract.convert import scene_to_msg
from shared.contract.messages import ReferenceEntry, SceneUpdate
from shared.contract.session import has_subscribers, request
from shared.contract.topics import Topics
from shared.formats import FormatError, read_scene

from . import hub, simulation
from .console import UsageError, warn
from .references import lost_label
from .registry import Command

# How often to ask the engine whether it applied the scene [s].
_POLL_S = 0.02


def configure(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``pbd scene``."""
    actions = parser.add_subparsers(
        dest="action", metavar="ACTION", required=True, parser_class=type(parser)
    )
    show = actions.add_parser("show", help="print the scene the engine adapts to")
    put = actions.add_parser("set", help="send a whole scene (a pbd.scene/1 file)")
    put.add_argument("scene", metavar="SCENE", help="a pbd.scene/1 .json file")
    move = actions.add_parser("move", help="move one reference; the others stay where they are")
    move.add_argument("ref", metavar="REF", help="the reference's id, e.g. cup")
    move.add_argument(
        "--xyz", type=float, nargs=3, required=True, metavar=("X", "Y", "Z"), help="position [m]"
    )
    move.add_argument(
        "--rpy",
        type=float,
        nargs=3,
        metavar=("R", "P", "Y"),
        help="orientation: roll, pitch, yaw about the fixed x, y, z axes [deg] "
        "(default: keep the current orientation)",
    )
    for sub in (show, put, move):
        hub.add_arguments(sub)


def _current(session: zenoh.Session, topics: Topics, timeout_s: float) -> SceneUpdate:
    return request(session, topics.engine_scene(), None, SceneUpdate, timeout_s)


def _publish(session: zenoh.Session, topics: Topics, msg: SceneUpdate, timeout_s: float) -> None:
    """Publish ``msg`` and wait until the engine's scene is it (seq and time)."""
    publisher = session.declare_publisher(topics.scene_update())
    deadline = time.monotonic() + timeout_s
    # A new publisher is routed to the engine's subscriber after ~0.2 s; before, a put is lost.
    while not has_subscribers(publisher):
        if time.monotonic() > deadline:
            raise UsageError(
                f"no engine subscribes to {topics.scene_update()} (is make up running?)"
            )
        time.sleep(_POLL_S)
    publisher.put(encode(msg))
    while True:
        now = _current(session, topics, timeout_s)
        if now.seq == msg.seq and now.source_time == msg.source_time:
            return
        if time.monotonic() > deadline:
            raise UsageError(
                f"the engine did not take scene {msg.seq} within {timeout_s} s "
                "(pbd status shows what it refused)"
            )
        time.sleep(_POLL_S)


def _show(current: SceneUpdate, now: float) -> None:
    print(f"scene {current.seq}:")
    lost = {r.id: r for r in current.lost}
    rows = [(r, "") for r in current.references] + [(o, "  (obstacle)") for o in current.obstacles]
    for ref, role in rows:
        if ref.id in lost:  # the camera does not see it: this is where it was last seen
            role += f"  ({lost_label(lost[ref.id], now)}: last seen pose)"
        x, y, z = (float(v) for v in ref.pose[:3])
        rpy = Rotation.from_quat(ref.pose[3:]).as_euler("xyz", degrees=True)
        print(
            f"  {ref.id:<12} xyz ({x:.4f}, {y:.4f}, {z:.4f}) m  "
            f"rpy ({rpy[0]:.1f}, {rpy[1]:.1f}, {rpy[2]:.1f}) deg  radius {ref.radius} m{role}"
        )


def _set(args: argparse.Namespace, current: SceneUpdate) -> SceneUpdate:
    scene = read_scene(args.scene)
    known = [r.id for r in current.objects]
    for index, ref_id in enumerate(scene.references):
        if ref_id not in known:
            raise FormatError(
                args.scene, f"references[{index}].id", f"{ref_id!r} is not one of {known}"
            )
    for ref_id in (r.id for r in current.references):
        if ref_id not in scene.references:
            warn(f"{args.scene}: references: no {ref_id!r}; it keeps its demonstrated pose")
    return scene_to_msg(scene, time.time(), current.seq + 1)


def _move(args: argparse.Namespace, current: SceneUpdate) -> SceneUpdate:
    refs = {r.id: r for r in current.references}
    obstacles = {o.id: o for o in current.obstacles}
    if args.ref not in refs and args.ref not in obstacles:
        known = ", ".join((*refs, *obstacles))
        raise UsageError(f"REF: {args.ref!r} is not in the scene (known: {known})")
    old = refs.get(args.ref) or obstacles[args.ref]
    if args.rpy is None:
        quat = old.pose[3:]
    else:
        quat = Rotation.from_euler("xyz", args.rpy, degrees=True).as_quat()
    if not np.all(np.isfinite(args.xyz)):
        raise UsageError("--xyz: numbers must be finite")
    moved = ReferenceEntry(old.id, np.concatenate((args.xyz, quat)), old.radius)
    (refs if args.ref in refs else obstacles)[args.ref] = moved
    return SceneUpdate(
        references=tuple(refs.values()),
        source_time=time.time(),
        seq=current.seq + 1,
        robot_start=current.robot_start,
        obstacles=tuple(obstacles.values()),
    )


def _simulated(
    args: argparse.Namespace, session: zenoh.Session, topics: Topics, current: SceneUpdate
) -> int:
    """``set``/``move`` with a simulated camera: move the objects in the simulated world."""
    if args.action == "set":
        msg = _set(args, current)
        if msg.robot_start is not None or msg.obstacles:
            warn(
                f"{args.scene}: robot_start, obstacles: ignored; the simulated camera sees objects"
            )
        refs = msg.references
    else:
        moved = _move(args, simulation.world(session, topics, args.timeout))
        refs = tuple(r for r in moved.references if r.id == args.ref)
    placed = simulation.place(session, topics, refs, current, args.timeout)
    seen = [r.id for r in refs if r.id not in placed.lost]
    if seen:
        print(
            f"{', '.join(seen)} moved in the simulated world; the engine adapts to the perceived "
            f"scene {placed.scene.seq} ({placed.off_m * 1000:.1f} mm, "
            f"{np.degrees(placed.off_rad):.2f} deg from the request)"
        )
    if placed.lost:
        warn(
            f"{', '.join(placed.lost)} moved out of the camera's view: lost in scene "
            f"{placed.scene.seq}, at the last seen pose; pbd robot execute refuses a motion "
            "resting on it until the camera sees it again"
        )
    return 0


def run(args: argparse.Namespace) -> int:
    """Show, set or move; the last two wait until the engine adapts to the new scene."""
    if args.action == "set":
        read_scene(args.scene)  # a bad file is reported before connecting
    with hub.connected(args) as (session, topics):
        current = _current(session, topics, args.timeout)
        if args.action == "show":
            _show(current, time.time())
            return 0
        if simulation.running(session, topics):
            return _simulated(args, session, topics, current)
        msg = _set(args, current) if args.action == "set" else _move(args, current)
        _publish(session, topics, msg, args.timeout)
    print(f"scene {msg.seq} sent; the engine adapts to it (pbd watch shows the progress)")
    return 0


COMMAND = Command(
    name="scene",
    configure=configure,
    run=run,
)
