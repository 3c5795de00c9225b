"""Camera intrinsics from images of a calibration board (``cv2.calibrateCamera``).

Two boards: a plain chessboard, given as in OpenCV's calibration sample by its **inner corners**
(a board of 10×7 squares has 9×6 inner corners), which must be wholly visible in a view; and a
ChArUco board (:mod:`.charuco`), whose corners are identified one by one, so that partly visible
views count too. Chessboard corners are refined with ``cornerSubPix``; each view's board pose is
solved along with the intrinsics. At least :data:`MIN_VIEWS` views must show the board; tilt it
(±30–45°) across views, or the focal length is poorly determined.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from .camera import CameraModel
from .charuco import MIN_CORNERS, CharucoSpec, find_charuco
from .errors import PerceptionError
from .frames import Array

MIN_VIEWS = 3
_SUBPIX_CRITERIA = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 50, 1e-4)


@dataclass(frozen=True)
class CalibrationResult:
    """The camera model, its RMS reprojection error [px], and which views were used."""

    camera: CameraModel
    rms_px: float
    used: tuple[str, ...]
    rejected: tuple[str, ...]


def board_points(inner: tuple[int, int], square: float) -> Array:
    """The inner corners of the board in its own frame [m], row by row, (cols·rows, 3)."""
    cols, rows = inner
    grid = np.zeros((rows * cols, 3), np.float64)
    grid[:, :2] = np.mgrid[0:cols, 0:rows].T.reshape(-1, 2) * square
    return grid


def find_corners(image: NDArray[np.uint8], inner: tuple[int, int]) -> Array | None:
    """The board's inner corners [px], (cols·rows, 2), or None when the whole board is not found."""
    gray = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
    flags = cv2.CALIB_CB_ADAPTIVE_THRESH + cv2.CALIB_CB_NORMALIZE_IMAGE
    found, corners = cv2.findChessboardCorners(gray, inner, None, flags)
    if not found:
        return None
    refined = cv2.cornerSubPix(gray, corners, (5, 5), (-1, -1), _SUBPIX_CRITERIA)
    return np.asarray(refined, dtype=np.float64).reshape(-1, 2)


#: ``(name, image)`` views, all of one size.
Views = Sequence[tuple[str, NDArray[np.uint8]]]
#: Finds the board in an image: board points [m] (k, 3) and image points [px] (k, 2), or None.
Finder = Callable[[NDArray[np.uint8]], tuple[Array, Array] | None]


def calibrate_chessboard(views: Views, inner: tuple[int, int], square: float) -> CalibrationResult:
    """Calibrate from views of a board of ``inner`` corners, ``square`` [m] apart.

    Raises :class:`PerceptionError` when images differ in size or fewer than :data:`MIN_VIEWS`
    show the whole board.
    """

    def finder(image: NDArray[np.uint8]) -> tuple[Array, Array] | None:
        corners = find_corners(image, inner)
        return None if corners is None else (board_points(inner, square), corners)

    hint = (
        f"the {inner[0]}x{inner[1]} inner corners were found in {{used}} of {{total}} images; "
        f"at least {MIN_VIEWS} are needed (is COLSxROWS the count of inner corners?)"
    )
    return _calibrate(views, finder, hint)


def calibrate_charuco(views: Views, spec: CharucoSpec) -> CalibrationResult:
    """Calibrate from views of the ChArUco board ``spec``; a view needs :data:`MIN_CORNERS`.

    Raises :class:`PerceptionError` when images differ in size or fewer than :data:`MIN_VIEWS`
    show enough of the board.
    """
    board = spec.board()
    hint = (
        f"a {spec.cols}x{spec.rows} ChArUco board ({spec.dictionary}) was found in {{used}} of "
        f"{{total}} images (at least {MIN_CORNERS} corners each); at least {MIN_VIEWS} are "
        "needed (is COLSxROWS the count of squares, the dictionary right, the board printed by "
        "OpenCV < 4.6, which needs --legacy-pattern?)"
    )
    return _calibrate(views, lambda image: find_charuco(image, board), hint)


def _calibrate(views: Views, finder: Finder, hint: str) -> CalibrationResult:
    """The calibration from the views where ``finder`` found the board (``hint`` when too few)."""
    if not views:
        raise PerceptionError("calibrate", None, "no images given")
    height, width = views[0][1].shape[:2]
    object_points, image_points, used, rejected = [], [], [], []
    for name, image in views:
        if image.shape[:2] != (height, width):
            raise PerceptionError(name, None, f"size differs from {views[0][0]} ({width}x{height})")
        found = finder(image)
        if found is None:
            rejected.append(name)
            continue
        board, pixels = found
        object_points.append(board.astype(np.float32))
        image_points.append(pixels.astype(np.float32).reshape(-1, 1, 2))
        used.append(name)
    if len(used) < MIN_VIEWS:
        where = views[0][0] if len(views) == 1 else "calibrate"
        raise PerceptionError(where, None, hint.format(used=len(used), total=len(views)))
    rms, matrix, distortion, _r, _t = cv2.calibrateCamera(
        object_points, image_points, (width, height), None, None
    )
    camera = CameraModel(np.asarray(matrix), np.asarray(distortion), width, height)
    return CalibrationResult(camera, float(rms), tuple(used), tuple(rejected))
