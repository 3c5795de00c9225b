"""``pbd guide PATH.csv [--to-start] [--no-wait]``: move the simulated arm as a guiding hand would.

The path is a CSV table with the header ``t,x,y,z,qx,qy,qz,qw[,gripper]`` (seconds, metres, an
xyzw quaternion in the robot base frame, the gripper opening in metres; an empty gripper cell
keeps the opening). The robot service first brings the arm to the path's first pose at a safe
speed, then plays the path at its timing through IK; a path out of reach is refused with the
feasibility summary, and the parts too fast for the arm's joints are slowed down (the command
says so: a recording made meanwhile keeps the slower timing). ``--to-start`` only brings the
arm to the first pose (before ``pbd teach start``, so that the recording holds the path alone).
By default the command returns once the arm has finished.
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path

import numpy as np

from shared.contract.fields import InvalidMessage
from shared.contract.messages import DemonstrationMsg
from shared.contract.robot_api import RobotStatus
from shared.contract.session import request
from shared.formats import POSE_COLUMNS, FormatError
from shared.formats.json_io import read_text

from . import hub
from .registry import Command
from .robot import wait_status


def configure(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``pbd guide``."""
    parser.add_argument("path", metavar="PATH.csv", help="columns t,x,y,z,qx,qy,qz,qw[,gripper]")
    parser.add_argument(
        "--to-start", action="store_true", help="only move the arm to the path's first pose"
    )
    parser.add_argument("--no-wait", action="store_true", help="return once the arm moves")
    hub.add_arguments(parser)
    parser.set_defaults(timeout=60.0)


def _cell(row: dict[str, str], column: str, source: str, line: int) -> float:
    text = (row.get(column) or "").strip()
    if column == "gripper" and not text:
        return math.nan
    try:
        value = float(text)
    except ValueError:
        raise FormatError(source, f"line {line}, {column}", f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise FormatError(source, f"line {line}, {column}", f"{text!r} is not finite")
    return value


def read_path(path: str) -> DemonstrationMsg:
    """The path as a demonstration without references (name: the file's stem)."""
    reader = csv.DictReader(read_text(path).splitlines())
    columns = [c.strip() for c in reader.fieldnames or []]
    missing = [c for c in POSE_COLUMNS if c not in columns]
    if missing:
        raise FormatError(path, "line 1", f"missing column(s) {missing} (t,x,y,z,qx,qy,qz,qw)")
    reader.fieldnames = columns
    has_gripper = "gripper" in columns
    rows = [
        [_cell(row, c, path, i + 2) for c in (*POSE_COLUMNS, *(("gripper",) * has_gripper))]
        for i, row in enumerate(reader)
        if any((v or "").strip() for v in row.values() if isinstance(v, str))
    ]
    if not rows:
        raise FormatError(path, "rows", "no samples")
    table = np.array(rows, dtype=np.float64)
    try:
        return DemonstrationMsg(
            name=Path(path).stem,
            times=table[:, 0],
            poses=table[:, 1:8],
            gripper=table[:, 8] if has_gripper else None,
        )
    except InvalidMessage as exc:
        raise FormatError(path, "rows", str(exc)) from None


def run(args: argparse.Namespace) -> int:
    """Send the path to the robot service and wait for the arm (unless ``--no-wait``)."""
    path = read_path(args.path)
    if args.to_start:
        gripper = None if path.gripper is None else path.gripper[:1]
        path = DemonstrationMsg(path.name, path.times[:1], path.poses[:1], gripper=gripper)
    with hub.connected(args) as (session, topics):
        status = request(session, topics.robot_guide(), path, RobotStatus, args.timeout)
        given = float(path.times[-1] - path.times[0])
        # A path of one pose (--to-start) has no timing to slow down: the approach is the
        # robot's own.
        slowed = (
            f", slowed down from {given:.2f} s for the joints' speed limits"
            if given > 0.0 and status.duration is not None and status.duration > given + 1e-3
            else ""
        )
        print(f"guiding the arm along {path.name} ({status.duration or 0.0:.2f} s{slowed})")
        if not args.no_wait:
            status = wait_status(
                session,
                topics,
                lambda s: s.task != "guide" or s.motion in ("finished", "stopped", "watchdog"),
                args.timeout,
                "finish the path",
            )
            print(f"robot: {status.motion}")
    return 0 if args.no_wait or status.motion == "finished" else 1


COMMAND = Command(
    name="guide",
    configure=configure,
    run=run,
)
