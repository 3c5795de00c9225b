"""``pbd scene show | set SCENE.json | move REF --xyz X Y Z [--rpy R P Y] | reset``: the scene.

``set``, ``move`` and ``reset`` go through the client (:class:`shared.client.SceneControl`): they
publish a ``SceneUpdate`` numbered one past the engine's current scene and return once the
engine adapts to it; ``move`` keeps the other objects where they are, ``reset`` puts every
reference of the loaded demonstration back at its demonstrated pose. While a simulated camera
runs (``make up``) they place the objects in the simulated world instead and wait until the
engine's scene, now perceived, follows. ``show`` marks the objects the camera has lost
(docs/perception.md, "Lost references") with how long ago it last saw them.
"""

from __future__ import annotations

import argparse
import math
import time

from shared.client import Cell, Moved, SceneUpdate, rpy_from_quat

from . import hub
from .console import warn
from .references import lost_label
from .registry import Command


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
    reset = actions.add_parser(
        "reset", help="every reference back at its pose in the demonstration"
    )
    for sub in (show, put, move, reset):
        hub.add_arguments(sub)


def show(current: SceneUpdate, now: float) -> None:
    """Print ``current`` as ``pbd scene show`` does."""
    print(f"scene {current.seq}:")
    lost = {r.id: r for r in current.lost}
    rows = [(r, "") for r in current.references] + [(o, "  (obstacle)") for o in current.obstacles]
    for ref, role in rows:
        if ref.id in lost:  # the camera does not see it: this is where it was last seen
            role += f"  ({lost_label(lost[ref.id], now)}: last seen pose)"
        x, y, z = (float(v) for v in ref.pose[:3])
        rpy = [math.degrees(a) for a in rpy_from_quat(ref.pose[3:])]
        print(
            f"  {ref.id:<12} xyz ({x:.4f}, {y:.4f}, {z:.4f}) m  "
            f"rpy ({rpy[0]:.1f}, {rpy[1]:.1f}, {rpy[2]:.1f}) deg  radius {ref.radius} m{role}"
        )


def report(moved: Moved, what: str) -> None:
    """What a set, move or reset did, in a line (and a warning per thing ignored)."""
    for line in moved.warnings:
        warn(line)
    if not moved.simulated:
        seq = moved.scene.seq
        print(f"scene {seq} sent; the engine adapts to it (pbd watch shows the progress)")
        return
    if what:
        print(
            f"{what} moved in the simulated world; the engine adapts to the perceived "
            f"scene {moved.scene.seq} ({moved.off_m * 1000:.1f} mm, "
            f"{math.degrees(moved.off_rad):.2f} deg from the request)"
        )
    if moved.lost:
        warn(
            f"{', '.join(moved.lost)} moved out of the camera's view: lost in scene "
            f"{moved.scene.seq}, at the last seen pose; pbd robot execute refuses a motion "
            "resting on it until the camera sees it again"
        )


def _act(cell: Cell, args: argparse.Namespace) -> Moved:
    if args.action == "set":
        return cell.scene.set(args.scene)
    if args.action == "reset":
        return cell.scene.reset()
    return cell.scene.move(args.ref, args.xyz, rpy_deg=args.rpy)


def run(args: argparse.Namespace) -> int:
    """Show, set, move or reset; the last three wait until the engine adapts to the new scene."""
    if args.action == "set":
        from shared.formats import read_scene

        read_scene(args.scene)  # a bad file is reported before connecting
    with hub.connected(args) as cell:
        if args.action == "show":
            show(cell.scene.show(), time.time())
            return 0
        moved = _act(cell, args)
    report(moved, ", ".join(i for i in moved.ids if i not in moved.lost))
    return 0


COMMAND = Command(
    name="scene",
    configure=configure,
    run=run,
)
