"""``pbd guide PATH.csv [--to-start] [--no-wait]``: move the simulated arm as a guiding hand would.

The path is a CSV table with the header ``t,x,y,z,qx,qy,qz,qw[,gripper]`` (seconds, metres, an
xyzw quaternion in the robot base frame, the gripper opening in metres; an empty gripper cell
keeps the opening; :mod:`shared.client.paths`). The robot service first brings the arm to the
path's first pose at a safe speed, then plays the path at its timing through IK; a path out of
reach is refused with the feasibility summary, and the parts too fast for the arm's joints are
slowed down (the command says so: a recording made meanwhile keeps the slower timing).
``--to-start`` only brings the arm to the first pose (before ``pbd teach start``, so that the
recording holds the path alone). By default the command returns once the arm has finished.
"""

from __future__ import annotations

import argparse

from shared.client.paths import read_path

from . import hub
from .registry import Command


def configure(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``pbd guide``."""
    parser.add_argument("path", metavar="PATH.csv", help="columns t,x,y,z,qx,qy,qz,qw[,gripper]")
    parser.add_argument(
        "--to-start", action="store_true", help="only move the arm to the path's first pose"
    )
    parser.add_argument("--no-wait", action="store_true", help="return once the arm moves")
    hub.add_arguments(parser)
    parser.set_defaults(timeout=60.0)


def run(args: argparse.Namespace) -> int:
    """Send the path to the robot service and wait for the arm (unless ``--no-wait``)."""
    path = read_path(args.path)
    with hub.connected(args) as cell:
        status = cell.robot.guide(path, to_start=args.to_start, wait=False, timeout_s=args.timeout)
        given = 0.0 if args.to_start else float(path.times[-1] - path.times[0])
        # A path of one pose (--to-start) has no timing to slow down: the approach is the
        # robot's own.
        slowed = (
            f", slowed down from {given:.2f} s for the joints' speed limits"
            if given > 0.0 and status.duration is not None and status.duration > given + 1e-3
            else ""
        )
        print(f"guiding the arm along {path.name} ({status.duration or 0.0:.2f} s{slowed})")
        if args.no_wait:
            return 0
        status = cell.robot.wait_until_guided(args.timeout)
        print(f"robot: {status.motion}")
    return 0 if status.motion == "finished" else 1


COMMAND = Command(
    name="guide",
    configure=configure,
    run=run,
)
