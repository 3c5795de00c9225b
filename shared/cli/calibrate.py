"""``pbd calibrate IMAGES... --chessboard COLSxROWS --square M -o CALIB.yml``: camera intrinsics.

COLSxROWS counts the board's **inner** corners (a board of 10x7 squares is 9x6), as OpenCV's own
calibration sample does; M is the edge of one square [m]. The result is an OpenCV calibration YAML
that ``pbd perceive --camera`` reads. A one-line JSON summary (RMS reprojection error [px], views
used) goes to stdout; images where the board was not found are reported as warnings.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from shared.perception.calibration import calibrate_chessboard
from shared.perception.camera import write_calibration
from shared.perception.sources import IMAGE_SUFFIXES, read_image

from .console import warn
from .registry import Command


def _pattern(text: str) -> tuple[int, int]:
    parts = text.lower().split("x")
    if len(parts) != 2 or not all(p.isdigit() and int(p) >= 2 for p in parts):
        raise argparse.ArgumentTypeError(
            f"must be COLSxROWS of inner corners (e.g. 9x6), got {text!r}"
        )
    return int(parts[0]), int(parts[1])


def _square(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value) or value <= 0.0:
        raise argparse.ArgumentTypeError(f"must be a square edge > 0 m, got {text!r}")
    return value


def configure(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``pbd calibrate``."""
    parser.add_argument("images", nargs="+", metavar="IMAGE", help="chessboard images (or folders)")
    parser.add_argument(
        "--chessboard", required=True, type=_pattern, metavar="COLSxROWS", help="inner corners"
    )
    parser.add_argument(
        "--square", required=True, type=_square, metavar="M", help="square edge [m]"
    )
    parser.add_argument("-o", "--output", required=True, metavar="CALIB", help="the YAML to write")


def _image_paths(names: list[str]) -> list[Path]:
    paths: list[Path] = []
    for name in names:
        path = Path(name)
        if path.is_dir():
            paths.extend(sorted(p for p in path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES))
        else:
            paths.append(path)  # a missing file is reported by read_image
    return paths


def run(args: argparse.Namespace) -> int:
    """Read the images, calibrate, write the YAML, print the summary."""
    views = [(str(p), read_image(p)) for p in _image_paths(args.images)]
    result = calibrate_chessboard(views, args.chessboard, args.square)
    for name in result.rejected:
        warn(f"{name}: no {args.chessboard[0]}x{args.chessboard[1]} chessboard found; skipped")
    write_calibration(args.output, result.camera, result.rms_px)
    summary = {
        "output": args.output,
        "rms_px": round(result.rms_px, 4),
        "views": len(result.used),
        "rejected": list(result.rejected),
    }
    print(json.dumps(summary))
    return 0


COMMAND = Command(
    name="calibrate",
    configure=configure,
    run=run,
)
