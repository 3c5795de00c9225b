"""``pbd robot state | execute | stop``: the running robot service (services/robot).

``execute`` runs the engine's current adapted trajectory, named by its digest
(shared.contract.lineage): the robot runs only that content, and joins the motion only to newer
trajectories of its lineage. It is a dead man's switch: the command is renewed every
:data:`RENEW_S` while the arm moves, and the robot stops within its watchdog (0.5 s) of the last
renewal, so Ctrl-C (which also sends a stop) or a killed terminal stops the arm. It returns once
the robot reports the approved trajectory (or its descendant) finished, printing which one ran
and where it ends: status 0; refused (infeasible), stopped, watchdog, or another trajectory
running: status 1.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import zenoh

from shared.contract.codec import decode, encode
from shared.contract.fields import Array
from shared.contract.lineage import short, trajectory_digest
from shared.contract.messages import AdaptedTrajectory, RobotCommand, RobotState
from shared.contract.robot_api import RobotStatus
from shared.contract.session import ServiceUnavailable, has_subscribers, request
from shared.contract.topics import Topics

from . import hub
from .console import UsageError, error
from .registry import Command

RENEW_S = 0.1  # [s] execute renewal period (the robot's watchdog is 0.5 s)
_POLL_S = 0.02  # [s]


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
    for sub in (state, execute, stop):
        hub.add_arguments(sub)
    execute.set_defaults(timeout=60.0)


def robot_status(session: zenoh.Session, topics: Topics, timeout_s: float) -> RobotStatus:
    """The robot service's current status (raises ServiceUnavailable without one)."""
    return request(session, topics.robot_status(), None, RobotStatus, timeout_s)


def wait_status(
    session: zenoh.Session,
    topics: Topics,
    done: Callable[[RobotStatus], bool],
    timeout_s: float,
    what: str,
    tick: Callable[[], None] = lambda: None,
) -> RobotStatus:
    """Poll the robot's status until ``done``; ``tick`` runs between polls. UsageError after
    ``timeout_s`` [s]."""
    deadline = time.monotonic() + timeout_s
    while True:
        status = robot_status(session, topics, min(timeout_s, 5.0))
        if done(status):
            return status
        if time.monotonic() > deadline:
            raise UsageError(f"the robot did not {what} within {timeout_s:g} s")
        tick()
        time.sleep(_POLL_S)


def robot_state(session: zenoh.Session, topics: Topics, timeout_s: float) -> RobotState:
    """The next RobotState the robot publishes."""
    deadline = time.monotonic() + timeout_s
    with session.declare_subscriber(topics.robot_state(), zenoh.handlers.RingChannel(1)) as sub:
        # Polled, not recv(): a blocked main thread would ignore Ctrl-C.
        while (sample := sub.try_recv()) is None:
            if time.monotonic() > deadline:
                raise UsageError(
                    f"no robot state on {topics.robot_state()} within {timeout_s:g} s "
                    "(is services.robot running?)"
                )
            time.sleep(_POLL_S)
        return decode(sample.payload.to_bytes(), RobotState)


def command_publisher(session: zenoh.Session, topics: Topics, timeout_s: float) -> zenoh.Publisher:
    """A publisher of robot commands, once the robot's subscriber is routed to it."""
    publisher = session.declare_publisher(topics.robot_command())
    deadline = time.monotonic() + timeout_s
    while not has_subscribers(publisher):
        if time.monotonic() > deadline:
            raise UsageError(f"no robot subscribes to {topics.robot_command()}")
        time.sleep(_POLL_S)
    return publisher


def _print_state(state: RobotState, status: RobotStatus) -> None:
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
        print(f"{_named(status.trajectory_seq, status.digest)} ends at {_where(status.end_pose)} m")
    if status.error is not None:
        print(f"last error: {status.error}")


def _seq() -> int:
    # Commands of one sender increase by one; a time base keeps successive runs increasing.
    return time.time_ns() // 1_000_000


def _refusals(status: RobotStatus) -> int:
    # Trajectories of another lineage refused while the arm moves are not refusals of ours:
    # the motion goes on (they are reported at the end).
    return sum(n for kind, n in status.errors.items() if kind != "lineage")


def _where(pose: Array | None) -> str:
    return "unknown" if pose is None else ", ".join(f"{float(v):.4f}" for v in pose[:3])


def _execute(session: zenoh.Session, topics: Topics, args: argparse.Namespace) -> int:
    traj = request(session, topics.adapted_trajectory(), None, AdaptedTrajectory, 5.0)
    if not traj.converged and not args.any:
        raise UsageError(
            f"the engine's trajectory for scene {traj.scene_seq} has not converged "
            "(pbd watch --until-converged; or --any)"
        )
    digest = trajectory_digest(traj)
    before = robot_status(session, topics, 5.0)
    refusals, foreign = _refusals(before), before.errors.get("lineage", 0)
    publisher = command_publisher(session, topics, 5.0)
    first = seq = _seq()

    def send(action: str = "execute") -> None:
        nonlocal seq
        if action == "execute":
            cmd = RobotCommand(
                action, seq, time.time(), traj.demo_name, traj.scene_seq, digest, traj.seq
            )
        else:
            cmd = RobotCommand(action, seq, time.time())
        publisher.put(encode(cmd))
        seq += 1

    def started(status: RobotStatus) -> bool:
        return status.started_by is not None and status.started_by >= first

    def ours(status: RobotStatus) -> bool:
        # What the robot runs descends from the trajectory approved here (the robot's guard).
        return status.task == "execute" and status.approved == digest

    def ended(status: RobotStatus) -> bool:
        seen = status.command_seq is not None and status.command_seq >= first
        refused = seen and _refusals(status) > refusals
        return refused or (started(status) and (not ours(status) or status.motion != "executing"))

    send()
    duration = float(traj.times[-1] - traj.times[0])
    print(
        f"executing {traj.demo_name!r} scene {traj.scene_seq}: {_named(traj.seq, digest)} "
        f"({duration:.2f} s) to {_where(traj.poses[-1])} m"
    )
    try:
        status = wait_status(session, topics, ended, args.timeout, "finish", send)
    except KeyboardInterrupt:
        send("stop")
        raise
    except ServiceUnavailable as exc:  # the link to the robot is gone (or the robot is)
        send("stop")  # in case only its answers are lost; without renewals it stops anyway
        error(f"robot: lost ({exc}); the arm stops within its watchdog of the last command")
        return 1
    if status.errors.get("lineage", 0) > foreign:
        count = status.errors["lineage"] - foreign
        print(f"robot: refused {count} trajectory message(s) not of this trajectory's lineage")
    if status.motion == "finished" and ours(status) and started(status):
        _print_finished(session, topics, status, digest, duration)
        return 0
    # Not a bad command line (that is status 2): the robot said no, or stopped on its way.
    if _refusals(status) > refusals:
        error(f"robot refused: {status.error}")
    elif started(status) and not ours(status):
        error(f"robot: runs {_named(status.trajectory_seq, status.digest)}, not the approved one")
    elif status.errors.get("lineage", 0) > foreign and status.motion == "stopped":
        error(f"robot: stopped before the end: {status.error}")
    else:
        error(f"robot: {status.motion} before the end")
    return 1


def _named(seq: int | None, digest: str | None) -> str:
    return f"trajectory {'?' if seq is None else seq} (sha256 {short(digest)})"


def _print_finished(
    session: zenoh.Session, topics: Topics, status: RobotStatus, approved: str, duration: float
) -> None:
    """What the robot executed: its trajectory, where that ends and where the arm stands."""
    state = robot_state(session, topics, 5.0)
    ran = status.duration
    slowed = (
        f" after {ran:.2f} s (slowed down for the joints' speed limits)"
        if ran is not None and ran > duration + 1e-3
        else ""
    )
    joined = "" if status.digest == approved else f", joined from sha256 {short(approved)}"
    print(
        f"finished {_named(status.trajectory_seq, status.digest)}{joined}: "
        f"ends at {_where(status.end_pose)} m, the arm at {_where(state.tool_pose)} m{slowed}"
    )


def run(args: argparse.Namespace) -> int:
    """Show the state, execute the current trajectory, or stop."""
    with hub.connected(args) as (session, topics):
        if args.action == "state":
            _print_state(
                robot_state(session, topics, args.timeout),
                robot_status(session, topics, args.timeout),
            )
            return 0
        if args.action == "stop":
            publisher = command_publisher(session, topics, args.timeout)
            publisher.put(encode(RobotCommand("stop", _seq(), time.time())))
            status = wait_status(
                session, topics, lambda s: s.motion != "executing", args.timeout, "stop"
            )
            print(f"robot: {status.motion}")
            return 0
        return _execute(session, topics, args)


COMMAND = Command(
    name="robot",
    configure=configure,
    run=run,
)
