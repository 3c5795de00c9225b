"""``pbd robot state | execute | stop | recover``: the running robot service (services/robot).

``execute`` runs the engine's current adapted trajectory through the client
(:meth:`shared.client.Robot.execute`): named by its digest, under a dead man's switch renewed
every 0.1 s while the arm moves (Ctrl-C, which also sends a stop, or a killed terminal stops the
arm within the robot's 0.5 s watchdog). It returns once the robot reports the approved
trajectory (or its descendant) finished, printing which one ran, where it ends and the
smallest clearance of the arm to each obstacle: status 0; refused (infeasible), stopped,
watchdog, or another trajectory running: status 1. ``recover`` asks a real arm in an error
state (``fault``: a reflex, a lost link) to recover; the robot never does that by itself.
"""

from __future__ import annotations

import argparse
import time

from shared.client import Execution, RobotState, RobotStatus, Trajectory
from shared.client.counters import ROBOT, explain
from shared.client.robot import named
from shared.contract.fields import Array
from shared.contract.lineage import short

from . import hub
from .references import ago
from .registry import Command


def configure(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``pbd robot``."""
    actions = parser.add_subparsers(
        dest="action", metavar="ACTION", required=True, parser_class=type(parser)
    )
    state = actions.add_parser("state", help="print the robot's joints, tool pose and status")
    execute = actions.add_parser("execute", help="execute the engine's current trajectory")
    execute.add_argument(
        "--any", action="store_true", help="also a trajectory that has not converged yet"
    )
    stop = actions.add_parser("stop", help="stop the arm where it is")
    recover = actions.add_parser(
        "recover", help="clear a real arm's error state (a reflex, a lost link) after its cause"
    )
    for sub in (state, execute, stop, recover):
        hub.add_arguments(sub)
    execute.set_defaults(timeout=60.0)


def _where(pose: Array | None) -> str:
    return "unknown" if pose is None else ", ".join(f"{float(v):.4f}" for v in pose[:3])


def print_state(state: RobotState, status: RobotStatus, now: float) -> None:
    """What ``pbd robot state`` prints."""
    x, y, z, *quat = (float(v) for v in state.tool_pose)
    joints = ", ".join(f"{q:.3f}" for q in state.joint_positions)
    gripper = "none" if state.gripper is None else f"{state.gripper:.4f} m"
    quat_text = ", ".join(f"{q:.4f}" for q in quat)
    print(f"tool   xyz ({x:.4f}, {y:.4f}, {z:.4f}) m  quat xyzw ({quat_text})")
    print(f"joints ({joints}) rad  gripper {gripper}")
    task = "" if status.task is None else f" ({status.task} {status.demo_name!r})"
    teaching = "" if status.teaching is None else f", recording {status.teaching!r}"
    print(f"motion {status.motion}{task}{teaching}  [{status.backend}]")
    if status.digest is not None:  # what runs (or ran last), as pbd robot execute names it
        print(f"{named(status.trajectory_seq, status.digest)} ends at {_where(status.end_pose)} m")
    if status.error is not None:
        when = "" if status.error_time is None else f" ({ago(status.error_time, now)})"
        print(f"last error{when}: {status.error}")
    for kind, count in sorted(status.errors.items()):
        print(f"  refused: {explain(kind, count, ROBOT)}")


def _started(traj: Trajectory) -> None:
    msg = traj.message
    duration = float(msg.times[-1] - msg.times[0])
    print(
        f"executing {msg.demo_name!r} scene {msg.scene_seq}: {named(msg.seq, traj.digest)} "
        f"({duration:.2f} s) to {_where(msg.poses[-1])} m",
        flush=True,
    )


def print_finished(done: Execution) -> None:
    """What the robot executed: its trajectory, where that ends, where the arm stands, and the
    smallest clearance to each obstacle."""
    status = done.status
    if done.foreign:
        print(
            f"robot: refused {done.foreign} trajectory message(s) not of this trajectory's lineage"
        )
    slowed = (
        f" after {status.duration:.2f} s (slowed down for the joints' speed limits)"
        if done.slowed and status.duration is not None
        else ""
    )
    joined = f", joined from sha256 {short(done.trajectory.digest)}" if done.joined else ""
    print(
        f"finished {named(status.trajectory_seq, status.digest)}{joined}: "
        f"ends at {_where(status.end_pose)} m, the arm at {_where(done.tool_pose)} m{slowed}"
    )
    for obstacle, distance in sorted(done.clearances.items()):
        print(f"  clearance to {obstacle}: {distance * 1000:.0f} mm (the whole arm, closest point)")


def run(args: argparse.Namespace) -> int:
    """Show the state, execute the current trajectory, or stop."""
    with hub.connected(args) as cell:
        if args.action == "state":
            print_state(cell.robot.state(), cell.robot.status(), time.time())
            return 0
        if args.action == "stop":
            print(f"robot: {cell.robot.stop().motion}")
            return 0
        if args.action == "recover":
            status = cell.robot.recover()
            print(f"robot: {status.motion}; {status.error}")
            return 0
        done = cell.robot.execute(
            require_converged=not args.any, timeout_s=args.timeout, on_start=_started
        )
        print_finished(done)
    return 0


COMMAND = Command(
    name="robot",
    configure=configure,
    run=run,
)
