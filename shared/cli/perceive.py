"""``pbd perceive INPUT --camera CALIB --markers MAP``: reference poses seen in an image or video.

INPUT is an image, a folder of images, a video file or a camera index. Every frame goes through
the same :class:`shared.perception.PerceptionPipeline` a service runs (smoothing and outlier
rejection included); the output is the ``pbd.perception/1`` record of the last frame, one record
per frame with ``--every-frame`` (JSON Lines), or a ``pbd.scene/1`` document of the references
seen in the last frame with ``--scene`` (input for ``pbd adapt --scene``).
"""

from __future__ import annotations

import argparse
import json

from shared.formats import dumps_scene
from shared.perception.camera import read_calibration
from shared.perception.extrinsics import parse_extrinsics
from shared.perception.markermap import read_reference_map
from shared.perception.pipeline import PerceptionPipeline, PerceptionResult, PipelineConfig
from shared.perception.records import result_to_json, result_to_scene
from shared.perception.source_kinds import guess_kind, open_source
from shared.perception.sources import ImageFolder

from .console import UsageError, emit, warn
from .registry import Command
from .values import positive_int


def configure(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``pbd perceive``."""
    parser.add_argument(
        "input", metavar="INPUT", help="an image, a folder of images, a video, or a camera index"
    )
    parser.add_argument(
        "--camera", required=True, metavar="CALIB", help="OpenCV calibration YAML (intrinsics)"
    )
    parser.add_argument(
        "--markers", required=True, metavar="MAP", help="marker map YAML (docs/perception.md)"
    )
    parser.add_argument(
        "--extrinsics",
        metavar="POSE",
        help="camera pose in the robot base frame: 'x,y,z,qx,qy,qz,qw' or a YAML/JSON file "
        "(default: report poses in the camera frame)",
    )
    parser.add_argument(
        "--depth", metavar="DIR", help="with an image folder: depth images of the same names"
    )
    parser.add_argument("--frames", type=positive_int, metavar="N", help="stop after N frames")
    output = parser.add_mutually_exclusive_group()
    output.add_argument(
        "--every-frame", action="store_true", help="one JSON record per frame (JSON Lines)"
    )
    output.add_argument(
        "--scene", action="store_true", help="write a pbd.scene/1 document of what was seen"
    )
    parser.add_argument("-o", "--output", metavar="OUT", help="write to OUT (default: stdout)")


def _config(args: argparse.Namespace) -> PipelineConfig:
    camera = read_calibration(args.camera)
    references = read_reference_map(args.markers)
    return PipelineConfig(camera, references, parse_extrinsics(args.extrinsics))


def run(args: argparse.Namespace) -> int:
    """Read the configuration, run every frame through the pipeline, print the result."""
    config = _config(args)
    if args.depth is not None and guess_kind(args.input) != "images":
        raise UsageError(f"--depth: only with images or an image folder, not {args.input}")
    source = (
        ImageFolder(args.input, depth_dir=args.depth)
        if args.depth is not None
        else open_source(args.input)
    )
    if guess_kind(args.input) == "camera" and args.frames is None:
        raise UsageError("--frames: a camera streams forever; say how many frames to read")
    pipeline = PerceptionPipeline(config)
    lines: list[str] = []
    last: PerceptionResult | None = None
    with source:
        for frame in source:
            last = pipeline.process(frame)
            if args.every_frame:
                lines.append(json.dumps(result_to_json(last)))
            if args.frames is not None and frame.index + 1 >= args.frames:
                break
    if last is None:
        raise UsageError(f"{args.input}: no frames")
    for estimate in last.references:
        if not estimate.seen:
            warn(f"{last.source}: reference {estimate.reference_id!r} not seen")
    if args.scene:
        text = dumps_scene(result_to_scene(last))
    elif args.every_frame:
        text = "\n".join(lines) + "\n"
    else:
        text = json.dumps(result_to_json(last), indent=2) + "\n"
    emit(text, args.output)
    return 0


COMMAND = Command(
    name="perceive",
    configure=configure,
    run=run,
)
