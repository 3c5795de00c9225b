"""``pbd teach start NAME [--scene FILE] | stop``: kinesthetic teaching with the robot service.

``start`` takes the scene's objects at that moment (the engine's current scene, its references
and its obstacles alike: every object seen is a reference of the new demonstration; or a
``pbd.scene/1`` file's references) and tells the robot service to record its own tool-pose
stream (joints, tool pose, gripper at the state rate). Move the arm meanwhile: by hand on a
real arm, with ``pbd guide PATH.csv`` in simulation. ``stop`` ends the recording, stores it in
the demostore as a new version of NAME and prints that version; ``pbd engine load NAME`` then
adapts it. Both are calls of the client (:meth:`shared.client.Robot.teach_start`, ``teach_stop``).
"""

from __future__ import annotations

import argparse

from shared.client import ReferenceEntry

from . import hub
from .registry import Command


def configure(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``pbd teach``."""
    actions = parser.add_subparsers(
        dest="action", metavar="ACTION", required=True, parser_class=type(parser)
    )
    start = actions.add_parser("start", help="start recording the robot as demonstration NAME")
    start.add_argument("name", metavar="NAME", help="the demonstration's name in the store")
    start.add_argument(
        "--scene",
        metavar="FILE",
        help="take the references from this pbd.scene/1 file (default: the engine's scene)",
    )
    stop = actions.add_parser("stop", help="stop recording and store the demonstration")
    for sub in (start, stop):
        hub.add_arguments(sub)


def _file_references(path: str) -> tuple[ReferenceEntry, ...]:
    from shared.contract.convert import reference_to_entry
    from shared.formats import read_scene

    return tuple(reference_to_entry(r) for r in read_scene(path).references.values())


def run(args: argparse.Namespace) -> int:
    """Start or stop a recording."""
    refs = None
    if args.action == "start" and args.scene is not None:
        refs = _file_references(args.scene)  # a bad file is reported before connecting
    with hub.connected(args) as cell:
        if args.action == "start":
            taken = cell.robot.teach_start(args.name, refs)
            ids = ", ".join(r.id for r in taken) or "none"
            print(f"recording {args.name} (references: {ids}); pbd teach stop to store it")
            return 0
        demo, ref = cell.robot.teach_stop()
    assert ref is not None
    duration = float(demo.times[-1] - demo.times[0])
    print(f"stored {ref.name} version {ref.version} ({demo.times.size} samples, {duration:.2f} s)")
    return 0


COMMAND = Command(
    name="teach",
    configure=configure,
    run=run,
)
