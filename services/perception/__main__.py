"""``python -m services.perception [--camera CALIB.yml] [--markers MAP.yml] [--extrinsics POSE]
[--source synthetic|camera:N|video:PATH|images:DIR] [--world WORLD.yml] [--rate-hz 15]``.

Defaults are the bundled example's files in deploy/perception/. Every input is read and the
source opened before connecting, so a bad file or a missing camera is one line and exit 2.
"""

from __future__ import annotations

import argparse
import math
import threading
from dataclasses import dataclass
from pathlib import Path

from shared.contract.topics import DEFAULT_PREFIX
from shared.perception.camera import read_calibration
from shared.perception.errors import PerceptionError
from shared.perception.extrinsics import parse_extrinsics
from shared.perception.markermap import read_reference_map
from shared.perception.pipeline import PerceptionPipeline, PipelineConfig
from shared.perception.sources import FrameSource
from shared.recording.options import add_recording_arguments, check_run_id
from shared.service.lifecycle import add_client_arguments, client_options, configure_logging
from shared.service.runtime import serve

from .config import PerceptionConfig, lost_after_error
from .core import PerceptionCore
from .service import log
from .service import run as serve_inputs
from .simworld import SimWorld, SimWorldCamera, UnknownObject, read_world
from .sources import SourceSpec, file_source, parse_source


def parse_args(argv: list[str] | None = None) -> PerceptionConfig:
    """The service's configuration from the command line."""
    d = PerceptionConfig()
    parser = argparse.ArgumentParser(
        prog="python -m services.perception",
        description="Reference poses from ArUco markers: publish ReferencePoses every frame and "
        "a SceneUpdate for the engine when the scene changes.",
    )
    parser.add_argument("--camera", type=Path, default=d.camera, help="calibration YAML")
    parser.add_argument("--markers", type=Path, default=d.markers, help="marker map YAML")
    parser.add_argument(
        "--extrinsics",
        default=d.extrinsics,
        help="camera pose in the base frame: file or 7 numbers",
    )
    parser.add_argument(
        "--source",
        default=d.source,
        help="synthetic (the simulated world, default), camera:N, video:PATH, images:DIR "
        "or synthetic:SCENE.yml",
    )
    parser.add_argument(
        "--world", type=Path, default=d.world, help="the simulated world's start (synthetic)"
    )
    parser.add_argument(
        "--rate-hz",
        type=float,
        default=d.rate_hz,
        help=f"frames per second (default {d.rate_hz:g})",
    )
    parser.add_argument(
        "--deadband-mm", type=float, default=d.deadband_m * 1000, help="scene update threshold"
    )
    parser.add_argument(
        "--deadband-deg",
        type=float,
        default=math.degrees(d.deadband_rad),
        help="scene update threshold [deg]",
    )
    parser.add_argument(
        "--lost-after",
        type=float,
        default=d.lost_after_s,
        metavar="SECONDS",
        help=f"a reference not seen for this long is lost (default {d.lost_after_s:g} s)",
    )
    add_client_arguments(parser, DEFAULT_PREFIX)
    add_recording_arguments(parser, "perception", d.recordings)
    args = parser.parse_args(argv)
    check_run_id(parser, args.run_id)
    configure_logging(args.log_level)
    try:
        parse_source(args.source)
    except ValueError as exc:
        parser.error(str(exc))
    if args.deadband_mm < 0 or args.deadband_deg < 0:
        parser.error("--deadband-mm, --deadband-deg: must be ≥ 0")
    if (problem := lost_after_error(args.lost_after, args.rate_hz)) is not None:
        parser.error(problem)
    return PerceptionConfig(
        camera=args.camera,
        markers=args.markers,
        extrinsics=args.extrinsics,
        source=args.source,
        world=args.world,
        rate_hz=args.rate_hz,
        deadband_m=args.deadband_mm / 1000.0,
        deadband_rad=math.radians(args.deadband_deg),
        lost_after_s=args.lost_after,
        **client_options(args),
        run_id=args.run_id,
        recordings=args.recordings,
        viewer=args.viewer or None,
    )


@dataclass
class Inputs:
    """Everything read from files before connecting."""

    core: PerceptionCore
    source: FrameSource
    spec: SourceSpec
    world: SimWorld | None


def prepare(config: PerceptionConfig) -> Inputs:
    """Read the files and build the pipeline and the (unopened) source; raises
    :class:`PerceptionError` or :class:`UnknownObject` naming the bad input."""
    pipeline_config = PipelineConfig(
        read_calibration(config.camera),
        read_reference_map(config.markers),
        parse_extrinsics(config.extrinsics),
    )
    core = PerceptionCore(
        PerceptionPipeline(pipeline_config),
        config.deadband_m,
        config.deadband_rad,
        config.lost_after_s,
    )
    spec = parse_source(config.source)
    if not spec.world:
        period_s = 1.0 / config.rate_hz if config.rate_hz > 0 else 1.0 / 30.0
        return Inputs(core, file_source(spec, period_s), spec, None)
    start = read_world(config.world)
    try:
        world = SimWorld(pipeline_config.references, start.poses)
    except UnknownObject as exc:
        raise UnknownObject(f"{config.world}: {exc}") from None
    source = SimWorldCamera(
        world,
        pipeline_config.camera,
        pipeline_config.pose_base_camera,
        start.noise,
        start.blur_px,
        start.seed,
    )
    return Inputs(core, source, spec, world)


def run(config: PerceptionConfig, stop: threading.Event) -> None:
    """Read the inputs and open the source (a bad file or a missing camera is refused before
    connecting), then serve until ``stop`` is set."""
    inputs = prepare(config)
    inputs.source.open()
    try:
        serve_inputs(config, stop, inputs.core, inputs.source, inputs.spec, inputs.world)
    finally:
        inputs.source.close()


def main(argv: list[str] | None = None) -> int:
    """Run the service until SIGINT or SIGTERM; returns the exit status."""
    return serve("perception", parse_args(argv), run, log, (PerceptionError, UnknownObject))


if __name__ == "__main__":
    raise SystemExit(main())
