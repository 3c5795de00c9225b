"""``pbd teach start NAME [--scene FILE] | stop``: kinesthetic teaching with the robot service.

``start`` takes the scene's objects at that moment (the engine's current scene, its references
and its obstacles alike: every object seen is a reference of the new demonstration; or a
``pbd.scene/1`` file's references) and tells the robot service to record its own tool-pose
stream (joints, tool pose, gripper at the state rate). Move the arm meanwhile: by hand on a
real arm, with ``pbd guide PATH.csv`` in simulation. ``stop`` ends the recording, stores it in
the demostore as a new version of NAME and prints that version; ``pbd engine load NAME`` then
adapts it.
"""

from __future__ import annotations

import argparse
import time

from shared.contract.convert import reference_to_entry
from shared.contract.demostore_api import DemoRef
from shared.contract.messages import DemonstrationMsg, SceneUpdate
from shared.contract.robot_api import RobotStatus, TeachStart
from shared.contract.session import RemoteError, request
from shared.formats import read_scene

from . import hub
from .console import UsageError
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


def _references(args: argparse.Namespace, scene: SceneUpdate | None) -> TeachStart:
    if args.scene is not None:
        refs = tuple(reference_to_entry(r) for r in read_scene(args.scene).references.values())
    else:
        assert scene is not None
        # The engine's obstacles include the objects the *loaded* demonstration does not know;
        # for the new one they are references like the others.
        refs = scene.objects
    return TeachStart(args.name, refs, time.time())


def run(args: argparse.Namespace) -> int:
    """Start or stop a recording."""
    if args.action == "start" and args.scene is not None:
        read_scene(args.scene)  # a bad file is reported before connecting
    with hub.connected(args) as (session, topics):
        if args.action == "start":
            scene = None
            if args.scene is None:
                try:
                    scene = request(session, topics.engine_scene(), None, SceneUpdate, args.timeout)
                except RemoteError as exc:
                    raise UsageError(
                        f"teach start: no scene to take the references from ({exc.message}); "
                        "load a demonstration into the engine or pass --scene FILE"
                    ) from None
            msg = _references(args, scene)
            request(session, topics.robot_teach("start"), msg, RobotStatus, args.timeout)
            ids = ", ".join(r.id for r in msg.references) or "none"
            print(f"recording {args.name} (references: {ids}); pbd teach stop to store it")
            return 0
        demo = request(session, topics.robot_teach("stop"), None, DemonstrationMsg, args.timeout)
        ref = request(session, topics.demostore("put"), demo, DemoRef, args.timeout)
    duration = float(demo.times[-1] - demo.times[0])
    print(f"stored {ref.name} version {ref.version} ({demo.times.size} samples, {duration:.2f} s)")
    return 0


COMMAND = Command(
    name="teach",
    configure=configure,
    run=run,
)
