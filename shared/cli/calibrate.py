"""``pbd calibrate IMAGES... (--chessboard | --charuco) COLSxROWS --square M -o CALIB.yml``.

Camera intrinsics from images of a calibration board. With ``--chessboard``, COLSxROWS counts the
board's **inner** corners (a board of 10x7 squares is 9x6), as OpenCV's own calibration sample
does, and every view must show the whole board. With ``--charuco``, COLSxROWS counts the board's
**squares**, as OpenCV's ``CharucoBoard`` does, ``--marker`` gives the marker edge and
``--dictionary`` the ArUco dictionary; views that show only part of the board count too.
M is the edge of one square [m]. The result is an OpenCV calibration YAML that ``pbd perceive
--camera`` reads. A one-line JSON summary (RMS reprojection error [px], views used) goes to
stdout; images where the board was not found are reported as warnings.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from shared.perception.calibration import calibrate_charuco, calibrate_chessboard
from shared.perception.camera import write_calibration
from shared.perception.charuco import CharucoSpec
from shared.perception.detect import DEFAULT_DICTIONARY
from shared.perception.sources import IMAGE_SUFFIXES, read_image

from .console import UsageError, warn
from .registry import Command
from .values import length


def _pattern(text: str) -> tuple[int, int]:
    parts = text.lower().split("x")
    if len(parts) != 2 or not all(p.isdigit() and int(p) >= 2 for p in parts):
        raise argparse.ArgumentTypeError(f"must be COLSxROWS (e.g. 9x6), got {text!r}")
    return int(parts[0]), int(parts[1])


def configure(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``pbd calibrate``."""
    parser.add_argument("images", nargs="+", metavar="IMAGE", help="board images (or folders)")
    board = parser.add_mutually_exclusive_group(required=True)
    board.add_argument(
        "--chessboard", type=_pattern, metavar="COLSxROWS", help="a chessboard: its inner corners"
    )
    board.add_argument(
        "--charuco", type=_pattern, metavar="COLSxROWS", help="a ChArUco board: its squares"
    )
    parser.add_argument("--square", required=True, type=length, metavar="M", help="square edge [m]")
    parser.add_argument(
        "--marker", type=length, metavar="M", help="with --charuco: marker edge [m]"
    )
    parser.add_argument(
        "--dictionary",
        default=DEFAULT_DICTIONARY,
        metavar="NAME",
        help=f"with --charuco: the ArUco dictionary (default {DEFAULT_DICTIONARY})",
    )
    parser.add_argument(
        "--legacy-pattern",
        action="store_true",
        help="with --charuco: a board printed by OpenCV < 4.6 (even row counts differ)",
    )
    parser.add_argument("-o", "--output", required=True, metavar="CALIB", help="the YAML to write")


def _charuco(args: argparse.Namespace) -> CharucoSpec:
    if args.marker is None:
        raise UsageError("--charuco needs --marker M, the marker edge [m]")
    cols, rows = args.charuco
    try:
        return CharucoSpec(
            cols, rows, args.square, args.marker, args.dictionary, args.legacy_pattern
        )
    except ValueError as exc:
        raise UsageError(f"--charuco: {exc}") from None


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
    spec = _charuco(args) if args.charuco is not None else None
    if spec is None and (
        args.marker is not None or args.legacy_pattern or args.dictionary != DEFAULT_DICTIONARY
    ):
        raise UsageError("--marker, --dictionary and --legacy-pattern belong to --charuco")
    views = [(str(p), read_image(p)) for p in _image_paths(args.images)]
    if spec is None:
        result = calibrate_chessboard(views, args.chessboard, args.square)
        board = f"{args.chessboard[0]}x{args.chessboard[1]} chessboard"
    else:
        result = calibrate_charuco(views, spec)
        board = f"{spec.cols}x{spec.rows} ChArUco board"
    for name in result.rejected:
        warn(f"{name}: no {board} found; skipped")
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
