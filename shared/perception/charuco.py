"""ChArUco boards for calibration: a chessboard with ArUco markers in its white squares.

Unlike a plain chessboard, every corner of a ChArUco board is identified by the markers around
it, so a view counts even when part of the board is outside the image or covered: calibration
images can then reach into the image corners, where lens distortion is strongest and a
whole-board chessboard rarely fits. Detection is OpenCV 5's ``cv2.aruco.CharucoDetector``;
``CharucoBoard.matchImagePoints`` pairs each found corner with its position on the board.

The board is given as OpenCV gives it: ``cols × rows`` **squares** (not inner corners), the
square edge and the marker edge [m], and the dictionary. OpenCV 4.6 changed where the first
marker sits on boards with an even number of rows; a board printed by an older version needs
``legacy=True``.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from .detect import DEFAULT_DICTIONARY, aruco_dictionary
from .frames import Array

#: Fewest identified corners for a view to be used: fewer constrain the intrinsics poorly.
MIN_CORNERS = 6


@dataclass(frozen=True)
class CharucoSpec:
    """A ChArUco board: ``cols × rows`` squares of edge ``square`` [m], markers of edge ``marker``.

    Raises ValueError for a board OpenCV cannot build (fewer than 2 × 2 squares, markers not
    smaller than the squares, an unknown dictionary, too few markers in it).
    """

    cols: int
    rows: int
    square: float
    marker: float
    dictionary: str = DEFAULT_DICTIONARY
    legacy: bool = False

    def __post_init__(self) -> None:
        if self.cols < 2 or self.rows < 2:
            raise ValueError(
                f"a ChArUco board needs at least 2x2 squares, got {self.cols}x{self.rows}"
            )
        if not 0.0 < self.marker < self.square:
            raise ValueError(
                f"the marker edge ({self.marker} m) must be > 0 and smaller than the square edge "
                f"({self.square} m)"
            )
        needed = (self.cols * self.rows) // 2
        size = len(aruco_dictionary(self.dictionary).bytesList)
        if size < needed:
            raise ValueError(
                f"{self.dictionary} has {size} markers; a {self.cols}x{self.rows} board "
                f"needs {needed}"
            )

    def board(self) -> cv2.aruco.CharucoBoard:
        """The OpenCV board object."""
        board = cv2.aruco.CharucoBoard(
            (self.cols, self.rows), self.square, self.marker, aruco_dictionary(self.dictionary)
        )
        board.setLegacyPattern(self.legacy)
        return board

    @property
    def inner_corners(self) -> int:
        """Number of chessboard corners the board identifies, (cols − 1)·(rows − 1)."""
        return (self.cols - 1) * (self.rows - 1)


def find_charuco(
    image: NDArray[np.uint8], board: cv2.aruco.CharucoBoard
) -> tuple[Array, Array] | None:
    """The identified corners of ``board`` in ``image``: board points [m] (k, 3) and image points
    [px] (k, 2), or None when fewer than :data:`MIN_CORNERS` are found or they lie on one line."""
    gray = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
    corners, ids, _markers, _marker_ids = cv2.aruco.CharucoDetector(board).detectBoard(gray)
    if ids is None or len(ids) < MIN_CORNERS:
        return None
    if board.checkCharucoCornersCollinear(ids):
        return None
    # The stubs type the corners as a sequence of arrays; OpenCV takes the (k, 1, 2) array the
    # detector returned, as its own samples pass it.
    object_points, image_points = board.matchImagePoints(corners, ids)  # type: ignore[call-overload]
    return (
        np.asarray(object_points, np.float64).reshape(-1, 3),
        np.asarray(image_points, np.float64).reshape(-1, 2),
    )
