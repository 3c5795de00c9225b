"""``python -m services.robot [--backend sim|mock|franka] [--robot-ip IP] [--arm NAME|PATH.urdf]
[--connect ENDPOINT] [--follow] [--[no-]require-digest] …``."""

from __future__ import annotations

import argparse
import threading
from pathlib import Path

import zenoh

from shared.contract.topics import DEFAULT_PREFIX
from shared.recording import BUNDLED_URDF
from shared.recording.options import add_recording_arguments, check_run_id
from shared.robot import (
    BACKENDS,
    DriverConfig,
    RobotError,
    RobotModelError,
    make_driver,
    monotonic_clock,
)
from shared.robot.arms import ARMS, arm_choice, resolve_arm
from shared.service.lifecycle import add_client_arguments, client_options, configure_logging
from shared.service.runtime import run_client, serve

from .config import RobotConfig
from .core import RobotCore
from .guide import ready_joints
from .recording import RobotRecording
from .service import RobotService, log

# The driver's own watchdog guards the state loop itself (it feeds the driver every tick):
# if the loop hangs this long [s], the arm stops even though the service did not decide so.
DRIVER_WATCHDOG_S = 0.5


def parse_args(argv: list[str] | None = None) -> RobotConfig:
    """The robot service's configuration from the command line."""
    d = RobotConfig()
    parser = argparse.ArgumentParser(
        prog="python -m services.robot",
        description="Publish the robot's state, execute adapted trajectories, record teaching.",
    )
    parser.add_argument("--backend", choices=sorted(BACKENDS), default=d.backend)
    parser.add_argument(
        "--arm",
        type=_arm,
        metavar="NAME|PATH.urdf",
        help=f"the arm model for IK, feasibility, collisions and the recording: one of "
        f"{', '.join(sorted(ARMS))}, or a URDF file (default: fr3 with --backend franka, "
        f"else {d.arm})",
    )
    parser.add_argument(
        "--tool-frame",
        default=d.tool_frame,
        metavar="FRAME",
        help=f"the model's tool frame (default {d.tool_frame}; every bundled arm has one)",
    )
    parser.add_argument(
        "--robot-ip",
        metavar="IP",
        help="the arm's address (--backend franka: the FCI address of the Franka controller)",
    )
    add_client_arguments(parser, DEFAULT_PREFIX)
    parser.add_argument(
        "--no-realtime",
        dest="realtime",
        action="store_false",
        help="skip libfranka's real-time kernel check: for franky-sim, never on a real arm",
    )
    parser.add_argument("--rate-hz", type=float, default=d.rate_hz, help="state rate [Hz]")
    parser.add_argument(
        "--follow", action="store_true", help="execute every converged adapted trajectory"
    )
    parser.add_argument(
        "--no-retime",
        action="store_true",
        help="refuse trajectories too fast for the joints' speed limits instead of slowing "
        "down their fastest segments",
    )
    parser.add_argument(
        "--watchdog",
        type=float,
        default=d.watchdog_s,
        metavar="S",
        help=f"stop when the execute command is not renewed for S s (default {d.watchdog_s:g})",
    )
    parser.add_argument(
        "--follow-watchdog",
        type=float,
        default=d.follow_watchdog_s,
        metavar="S",
        help=f"with --follow: stop when the engine is silent for S s "
        f"(default {d.follow_watchdog_s:g})",
    )
    parser.add_argument(
        "--require-digest",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="refuse execute commands that name no trajectory digest (default: on with "
        "--identity, off without, so that older clients keep working)",
    )
    add_recording_arguments(parser, "robot", d.recordings)
    args = parser.parse_args(argv)
    check_run_id(parser, args.run_id)
    configure_logging(args.log_level)
    # A robot with an identity runs the secure profile: there every client sends digests.
    require_digest = (
        args.identity is not None if args.require_digest is None else args.require_digest
    )
    try:
        return RobotConfig(
            **client_options(args),
            require_digest=require_digest,
            backend=args.backend,
            arm=args.arm or ("fr3" if args.backend == "franka" else d.arm),
            tool_frame=args.tool_frame,
            robot_ip=args.robot_ip,
            realtime=args.realtime,
            rate_hz=args.rate_hz,
            follow=args.follow,
            retime=not args.no_retime,
            watchdog_s=args.watchdog,
            follow_watchdog_s=args.follow_watchdog,
            run_id=args.run_id,
            recordings=args.recordings,
            viewer=args.viewer or None,
        )
    except ValueError as exc:
        parser.error(str(exc))


def _arm(value: str) -> str:
    try:
        return arm_choice(value)
    except RobotModelError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def run(config: RobotConfig, stop: threading.Event) -> None:
    """Serve the robot over Zenoh until ``stop`` is set."""
    arm = resolve_arm(config.arm, config.tool_frame)
    driver_config = DriverConfig(
        arm=arm,
        clock=monotonic_clock,
        q_initial=ready_joints(arm),
        watchdog_timeout=DRIVER_WATCHDOG_S,
        retime=config.retime,
        address=config.robot_ip,
        realtime=config.realtime,
    )
    driver = make_driver(config.backend, driver_config)

    def build(session: zenoh.Session) -> RobotService:
        driver.connect()
        # The driver's own URDF, so that the recorded joints are the ones it reports.
        urdf = Path(arm.source) if Path(arm.source).is_file() else BUNDLED_URDF
        recording = RobotRecording.open(config.run_id, config.recordings, config.viewer, urdf)
        return RobotService(RobotCore(config), driver, session, config, recording)

    def ready() -> str:
        return f" at {driver.state().tool_pose.round(4).tolist()}"

    required = ", execute commands must name a digest" if config.require_digest else ""
    where = f" at {config.robot_ip}" if config.robot_ip else ""
    log.info("robot: %s backend%s, arm %s%s", config.backend, where, arm.name, required)
    run_client("robot", config, build, stop, log, ready=ready)


def main(argv: list[str] | None = None) -> int:
    """Run the robot until SIGINT or SIGTERM; returns the exit status."""
    # A tool frame not in the model, an arm that does not answer or a backend whose optional
    # dependencies are missing: one line and exit status 2, no traceback.
    return serve("robot", parse_args(argv), run, log, refused=(RobotError,))


if __name__ == "__main__":
    raise SystemExit(main())
