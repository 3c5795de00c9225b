"""``python -m services.engine [--connect ENDPOINT] [--mode simulate|solve] [--max-rate HZ]
[--run-id ID] [--recordings DIR] [--viewer HOST:PORT] [--state FILE]``."""

from __future__ import annotations

import argparse
from pathlib import Path

from shared.contract.topics import DEFAULT_PREFIX
from shared.engine.errors import InvalidParameters
from shared.engine.params import FORCE_LAWS, EngineParams
from shared.recording.options import add_recording_arguments, check_run_id
from shared.service.lifecycle import add_client_arguments, client_options, configure_logging
from shared.service.runtime import serve

from .config import EngineConfig
from .core import MODES
from .memory import FILE_NAME
from .service import log, run
from .workspace import parse_workspace


def parse_args(argv: list[str] | None = None) -> EngineConfig:
    """The engine's configuration from the command line."""
    defaults = EngineConfig()
    parser = argparse.ArgumentParser(
        prog="python -m services.engine",
        description="Adapt the loaded demonstration to the newest scene, online, over Zenoh.",
    )
    add_client_arguments(parser, DEFAULT_PREFIX)
    parser.add_argument(
        "--mode",
        choices=MODES,
        default=defaults.mode,
        help="simulate: RK4 steps, online (default); solve: jump to the equilibrium by Newton's "
        "method after each scene change (linear law only)",
    )
    parser.add_argument(
        "--max-rate",
        type=float,
        default=defaults.max_rate_hz,
        metavar="HZ",
        help=f"most trajectory publications per second (default {defaults.max_rate_hz:g}; "
        "0: no limit)",
    )
    parser.add_argument("--law", choices=FORCE_LAWS, help="force law of the links")
    parser.add_argument("--max-steps", type=int, help="step budget per scene")
    parser.add_argument(
        "--workspace",
        type=parse_workspace,
        default=defaults.workspace,
        metavar="XMIN,XMAX,YMIN,YMAX,ZMIN,ZMAX",
        help="the box [m, robot base frame] every scene pose must lie in (default "
        f"{defaults.workspace.describe()}; write --workspace=-3,3,... for a leading minus)",
    )
    add_recording_arguments(parser, "engine", defaults.recordings)
    parser.add_argument(
        "--state",
        type=Path,
        metavar="FILE",
        help="the file a restarted engine resumes its demonstration and latest scene from "
        f"(default with --run-id: RECORDINGS/RUN-ID/{FILE_NAME}; without: none)",
    )
    args = parser.parse_args(argv)
    check_run_id(parser, args.run_id)
    configure_logging(args.log_level)
    try:
        params = EngineParams.given(law=args.law, max_steps=args.max_steps)
    except InvalidParameters as exc:
        parser.error(str(exc))
    return EngineConfig(
        **client_options(args),
        mode=args.mode,
        max_rate_hz=args.max_rate,
        params=params,
        run_id=args.run_id,
        recordings=args.recordings,
        viewer=args.viewer or None,
        workspace=args.workspace,
        state=_state_file(args.state, args.recordings, args.run_id),
    )


def _state_file(given: Path | None, recordings: Path, run_id: str | None) -> Path | None:
    """The engine's state file: ``--state``, else the run folder's (a restart of the same run
    resumes; a new run starts idle), else none."""
    if given is not None:
        return given
    return None if run_id is None else recordings / run_id / FILE_NAME


def main(argv: list[str] | None = None) -> int:
    """Run the engine until SIGINT or SIGTERM; returns the exit status."""
    return serve("engine", parse_args(argv), run, log, (InvalidParameters,))


if __name__ == "__main__":
    raise SystemExit(main())
