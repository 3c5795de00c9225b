"""``python -m services.robot [--backend sim|mock] [--connect ENDPOINT] [--follow]
[--[no-]require-digest] …``."""

from __future__ import annotations

import argparse
import threading
from pathlib import Path

import zenoh

from shared.contract.topics import DEFAULT_PREFIX
from shared.recording import BUNDLED_URDF
from shared.recording.options import add_recording_arguments, check_run_id
from shared.robot import BACKENDS, DriverConfig, load_arm, make_driver, monotonic_clock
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
    add_client_arguments(parser, DEFAULT_PREFIX)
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


def run(config: RobotConfig, stop: threading.Event) -> None:
    """Serve the robot over Zenoh until ``stop`` is set."""
    arm = load_arm()
    driver_config = DriverConfig(
        arm=arm,
        clock=monotonic_clock,
        q_initial=ready_joints(arm),
        watchdog_timeout=DRIVER_WATCHDOG_S,
        retime=config.retime,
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
    log.info("robot: %s backend%s", config.backend, required)
    run_client("robot", config, build, stop, log, ready=ready)


def main(argv: list[str] | None = None) -> int:
    """Run the robot until SIGINT or SIGTERM; returns the exit status."""
    return serve("robot", parse_args(argv), run, log)


if __name__ == "__main__":
    raise SystemExit(main())
