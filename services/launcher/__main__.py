"""``python -m services.launcher [--endpoint E] [--recordings DIR] [--run-id ID]
[--viewer HOST:PORT] [--engine-mode simulate|solve] [--identities DIR] [--robot-backend NAME]
[--robot-ip IP] [--arm NAME|PATH.urdf]`` (``make up``),
``--down``."""

from __future__ import annotations

import argparse
import dataclasses
import os
import signal
import sys
import time
from pathlib import Path

import psutil

from shared.cli.registry import command_names
from shared.contract.session import init_rust_logging
from shared.recording import new_run_id
from shared.recording.options import check_run_id
from shared.recording.recorder import viewer_url
from shared.recording.retention import DEFAULT_KEEP_RUNS, prune_runs
from shared.recording.segments import (
    CAP_ENV,
    DEFAULT_MAX_BYTES,
    DEFAULT_SEGMENT_BYTES,
    MIB,
    SEGMENT_ENV,
    PolicyError,
    SegmentPolicy,
)
from shared.robot import BACKENDS, RobotModelError
from shared.robot.arms import arm_choice
from shared.security.identity import Identity, SecurityError

from .launcher import SECURE_ENDPOINT, LaunchConfig, run
from .manifest import DEFAULT_MANIFEST, ManifestError, load_manifest, problems
from .procs import Output
from .replay import ReplayError, rerun_executable
from .webviewer import WEB, WebViewerError, start_web_viewer


def parse_args(argv: list[str] | None = None) -> tuple[LaunchConfig, bool, int]:
    """The launcher's configuration, whether to stop a running one instead (``--down``), and
    how many runs to keep (``--keep-runs``)."""
    defaults = LaunchConfig()
    parser = argparse.ArgumentParser(
        prog="python -m services.launcher",
        description="Start the hub and the services of deploy/services.yaml; Ctrl-C stops them.",
    )
    parser.add_argument(
        "--endpoint",
        help=f"the hub's endpoint (default {defaults.endpoint}; with --identities "
        f"{SECURE_ENDPOINT})",
    )
    parser.add_argument(
        "--identities",
        type=Path,
        metavar="DIR",
        help="run secure (make up SECURE=1): TLS, identities from DIR (pbd secure init) and "
        "the hub's access control",
    )
    parser.add_argument(
        "--recordings",
        type=Path,
        default=defaults.recordings,
        help="directory of the store, up.log and launcher.pid (default: recordings)",
    )
    parser.add_argument("--manifest", type=Path, default=DEFAULT_MANIFEST)
    parser.add_argument(
        "--stop-timeout",
        type=float,
        default=defaults.stop_timeout_s,
        metavar="S",
        help="seconds from SIGTERM to SIGKILL per service",
    )
    parser.add_argument(
        "--run-id", help="the run's id (default: a new one, the UTC time: 20261213T222300.123Z)"
    )
    parser.add_argument(
        "--viewer",
        metavar="HOST:PORT",
        help="the services also stream to a live Rerun viewer there (make up VIEWER=...); "
        "'web': start Rerun's web viewer for the run (http://127.0.0.1:9090)",
    )
    parser.add_argument(
        "--engine-mode",
        choices=("simulate", "solve"),
        help="override the engine's --mode (make up MODE=simulate records every RK4 step)",
    )
    parser.add_argument(
        "--robot-backend",
        metavar="NAME",
        help="the robot's driver backend instead of the manifest's (make up BACKEND=franka)",
    )
    parser.add_argument(
        "--robot-ip", metavar="IP", help="the arm's address (make up BACKEND=franka ROBOT_IP=...)"
    )
    parser.add_argument(
        "--no-realtime",
        action="store_true",
        help="the robot skips libfranka's real-time kernel check: franky-sim (make up REALTIME=0)",
    )
    parser.add_argument(
        "--arm",
        metavar="NAME|PATH.urdf",
        help="the robot's arm model: fr3, panda, ur5e, lwr7 or a URDF file (make up ARM=fr3)",
    )
    parser.add_argument(
        "--recording-cap",
        type=float,
        metavar="MIB",
        help="keep at most this much recording per service per run, dropping the oldest "
        f"segments (default {DEFAULT_MAX_BYTES // MIB}; docs/recording.md)",
    )
    parser.add_argument(
        "--recording-segment",
        type=float,
        metavar="MIB",
        help=f"size of one recording segment (default {DEFAULT_SEGMENT_BYTES // MIB})",
    )
    parser.add_argument(
        "--keep-runs",
        type=int,
        default=DEFAULT_KEEP_RUNS,
        metavar="N",
        help="keep the newest N runs in the recordings folder, deleting older run folders at "
        f"start (default {DEFAULT_KEEP_RUNS}; 0 keeps all; docs/recording.md)",
    )
    parser.add_argument(
        "--no-spares",
        dest="spares",
        action="store_false",
        help="keep no warm spare processes (a restart then starts a new interpreter)",
    )
    parser.add_argument("--down", action="store_true", help="stop the launcher running here")
    args = parser.parse_args(argv)
    check_run_id(parser, args.run_id)
    if args.keep_runs < 0:
        parser.error(f"--keep-runs {args.keep_runs}: give 0 (keep all) or more")
    if args.viewer is not None and args.viewer != WEB:
        try:
            viewer_url(args.viewer)
        except ValueError as exc:
            parser.error(str(exc))
    _check_robot_args(parser, args)
    endpoint = args.endpoint or (defaults.endpoint if args.identities is None else SECURE_ENDPOINT)
    recording_env = {
        name: str(value)
        for name, value in ((CAP_ENV, args.recording_cap), (SEGMENT_ENV, args.recording_segment))
        if value is not None
    }
    try:
        SegmentPolicy.from_env({**os.environ, **recording_env})
    except PolicyError as exc:
        parser.error(str(exc))
    config = LaunchConfig(
        endpoint=endpoint,
        identities=args.identities,
        recordings=args.recordings,
        manifest=args.manifest,
        stop_timeout_s=args.stop_timeout,
        run_id=args.run_id or new_run_id(),
        viewer=args.viewer,
        engine_mode=args.engine_mode,
        robot_args=_robot_args(args),
        env=recording_env,
        spares=args.spares,
    )
    return config, args.down, args.keep_runs


def _check_robot_args(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """A usage error now, not a robot service that fails at every restart."""
    if args.robot_backend is not None and args.robot_backend not in BACKENDS:
        parser.error(
            f"--robot-backend {args.robot_backend!r}: known backends: {', '.join(sorted(BACKENDS))}"
        )
    if args.robot_backend == "franka" and not args.robot_ip:
        parser.error(
            "--robot-backend franka needs --robot-ip IP (make up BACKEND=franka ROBOT_IP=...)"
        )
    if args.arm is not None:
        try:
            arm_choice(args.arm)
        except RobotModelError as exc:
            parser.error(str(exc))


def _robot_args(args: argparse.Namespace) -> tuple[str, ...]:
    """The robot's overriding options of ``make up BACKEND=... ROBOT_IP=... ARM=...``."""
    pairs = (("--backend", args.robot_backend), ("--robot-ip", args.robot_ip), ("--arm", args.arm))
    given = tuple(item for flag, value in pairs if value for item in (flag, value))
    return given + (("--no-realtime",) if args.no_realtime else ())


def _running_pid(pid_file: Path) -> int | None:
    """The pid in ``pid_file`` if that process is alive."""
    try:
        pid = int(pid_file.read_text().strip())
        os.kill(pid, 0)
    except (OSError, ValueError):
        return None
    return pid


def _alive(pid: int) -> bool:
    try:
        return bool(psutil.Process(pid).status() != psutil.STATUS_ZOMBIE)
    except psutil.NoSuchProcess:
        return False


def down(config: LaunchConfig, timeout_s: float = 30.0) -> int:
    """Send SIGTERM to the launcher of ``config.pid_file`` and wait until it is gone."""
    pid = _running_pid(config.pid_file)
    if pid is None:
        print(f"launcher: nothing running ({config.pid_file} names no live process)")
        return 0
    os.kill(pid, signal.SIGTERM)
    deadline = time.monotonic() + timeout_s
    # The pid file goes first, the process a moment later (a zombie until its parent reaps it).
    while _running_pid(config.pid_file) == pid or _alive(pid):
        if time.monotonic() > deadline:
            print(f"launcher: pid {pid} still running after {timeout_s} s", file=sys.stderr)
            return 1
        time.sleep(0.1)
    print(f"launcher: stopped pid {pid}")
    return 0


def missing_identities(config: LaunchConfig, names: list[str]) -> str | None:
    """What is missing of the identities a secure run needs (one line), or None."""
    for role in [*names, "operator"]:
        identity = config.identity(role)
        if identity is None:
            return None
        try:
            Identity(identity).check()
        except SecurityError as exc:
            return f"{exc} (make certs creates them)"
    return None


def main(argv: list[str] | None = None) -> int:
    """Run ``make up`` (or ``make down`` with ``--down``); returns the exit status."""
    config, stop, keep_runs = parse_args(argv)
    if stop:
        return down(config)
    try:
        manifest = load_manifest(config.manifest)
    except ManifestError as exc:
        print(f"launcher: {exc}", file=sys.stderr)
        return 2
    missing = missing_identities(config, [p.name for p in manifest.started])
    if missing:
        print(f"launcher: {missing}", file=sys.stderr)
        return 2
    wrong = problems(manifest, command_names(), config.prefix)
    if wrong:
        print(f"launcher: {config.manifest}: " + "; ".join(wrong), file=sys.stderr)
        return 2
    config.recordings.mkdir(parents=True, exist_ok=True)
    other = _running_pid(config.pid_file)
    if other is not None:
        print(f"launcher: already running (pid {other}); stop it with make down", file=sys.stderr)
        return 1
    init_rust_logging()
    config.pid_file.write_text(f"{os.getpid()}\n")
    web = None
    if config.viewer == WEB:
        try:
            web = start_web_viewer(rerun_executable(), log=config.recordings / "webviewer.log")
        except (WebViewerError, ReplayError) as exc:
            print(f"launcher: web viewer: {exc}", file=sys.stderr)
            config.pid_file.unlink(missing_ok=True)
            return 1
        config = dataclasses.replace(config, viewer=web.viewer)
        print(f"launcher: web viewer of the live run: {web.page()}", flush=True)
    # One less than kept: this run's folder will be the newest one.
    doomed = prune_runs(config.recordings, keep_runs - 1) if keep_runs > 0 else []
    for folder in doomed:
        print(f"launcher: deleted the old run {folder.name} (--keep-runs {keep_runs})")
    try:
        with config.log_file.open("w") as log:
            return run(config, manifest, Output(sys.stdout, log))
    finally:
        if web is not None:
            web.stop()
        config.pid_file.unlink(missing_ok=True)


if __name__ == "__main__":
    raise SystemExit(main())
