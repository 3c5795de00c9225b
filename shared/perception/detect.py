"""ArUco marker detection with sub-pixel corners (OpenCV 5 ``cv2.aruco.ArucoDetector``)."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from .camera import CameraModel
from .edges import refine_corners
from .frames import Array

DEFAULT_DICTIONARY = "DICT_4X4_50"


def aruco_dictionary(name: str) -> cv2.aruco.Dictionary:
    """The predefined dictionary called ``name`` (``DICT_4X4_50``, ``DICT_6X6_250``, …).

    Raises ValueError naming the valid choices.
    """
    value = getattr(cv2.aruco, name, None) if name.startswith("DICT_") else None
    if not isinstance(value, int):
        known = ", ".join(sorted(n for n in dir(cv2.aruco) if n.startswith("DICT_")))
        raise ValueError(f"unknown ArUco dictionary {name!r} (known: {known})")
    return cv2.aruco.getPredefinedDictionary(value)


@dataclass(frozen=True)
class DetectorConfig:
    """How markers are found.

    Attributes:
        dictionary: the ArUco dictionary name.
        subpixel: refine corners to sub-pixel accuracy (``CORNER_REFINE_SUBPIX``); without it the
            translation error was ~3× larger in our measurements.
        refine_window_px: half-size of the corner refinement window [px].
        edge_fit: then move each corner onto the intersection of lines fitted to the marker's
            edges (:mod:`shared.perception.edges`); removes ``cornerSubPix``'s inward bias.
    """

    dictionary: str = DEFAULT_DICTIONARY
    subpixel: bool = True
    refine_window_px: int = 5
    edge_fit: bool = True


@dataclass(frozen=True)
class MarkerDetection:
    """One marker found in an image: its id and corners TL, TR, BR, BL (as printed) [px], (4, 2)."""

    marker_id: int
    corners: Array


class MarkerDetector:
    """Finds the markers of one dictionary in BGR or greyscale images.

    ``camera`` is only used for its lens distortion by the edge fit (None: no distortion).
    """

    def __init__(
        self, config: DetectorConfig = DetectorConfig(), camera: CameraModel | None = None
    ) -> None:
        self.config = config
        self.camera = camera
        params = cv2.aruco.DetectorParameters()
        if config.subpixel:
            params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
            params.cornerRefinementWinSize = config.refine_window_px
        self._detector = cv2.aruco.ArucoDetector(aruco_dictionary(config.dictionary), params)

    def detect(self, image: NDArray[np.uint8]) -> list[MarkerDetection]:
        """The markers in ``image``, in increasing id order (repeated ids are all kept)."""
        gray = (
            image
            if image.ndim == 2
            else np.asarray(cv2.cvtColor(image, cv2.COLOR_BGR2GRAY), np.uint8)
        )
        if self.config.edge_fit and not gray.flags.writeable:
            gray = gray.copy()  # once per frame: the compiled edge fit takes writeable arrays
        corners, ids, _rejected = self._detector.detectMarkers(gray)
        if ids is None:
            return []
        found = []
        for c, i in zip(corners, ids.reshape(-1), strict=True):
            points = np.asarray(c, dtype=np.float64).reshape(4, 2)
            if self.config.edge_fit:
                points = refine_corners(gray, points, self.camera)
            found.append(MarkerDetection(int(i), points))
        return sorted(found, key=lambda d: d.marker_id)
