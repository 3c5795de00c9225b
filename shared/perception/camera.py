"""The pinhole camera model and OpenCV calibration files.

A calibration file is what ``cv2.FileStorage`` writes (YAML, ``%YAML:1.0``) with the nodes
``camera_matrix`` (3x3, pixels), ``distortion_coefficients`` (OpenCV order k1, k2, p1, p2[, k3…]),
``image_width`` and ``image_height`` (pixels). ``pbd calibrate`` writes one; the files of OpenCV's
own calibration sample read as well.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from .errors import PerceptionError

Array = NDArray[np.float64]

#: Node names of the calibration file (those of OpenCV's calibration sample).
CAMERA_MATRIX = "camera_matrix"
DISTORTION = "distortion_coefficients"
WIDTH = "image_width"
HEIGHT = "image_height"


@dataclass(frozen=True)
class CameraModel:
    """Intrinsics of one camera.

    Attributes:
        matrix: 3x3 camera matrix K [px]: fx, fy on the diagonal, principal point (cx, cy).
        distortion: OpenCV distortion coefficients (k1, k2, p1, p2[, k3, …]), dimensionless.
        width, height: image size [px] the calibration is valid for.
    """

    matrix: Array
    distortion: Array
    width: int
    height: int

    def __post_init__(self) -> None:
        matrix = np.array(self.matrix, dtype=np.float64)
        distortion = np.array(self.distortion, dtype=np.float64).reshape(-1)
        if matrix.shape != (3, 3) or not np.all(np.isfinite(matrix)):
            raise ValueError(f"camera matrix must be a finite 3x3 matrix, got {matrix.shape}")
        if matrix[0, 0] <= 0.0 or matrix[1, 1] <= 0.0:
            raise ValueError("camera matrix: focal lengths fx, fy must be > 0 px")
        if distortion.size not in (0, 4, 5, 8, 12, 14) or not np.all(np.isfinite(distortion)):
            raise ValueError(
                f"distortion: OpenCV takes 4, 5, 8, 12 or 14 finite numbers, got {distortion.size}"
            )
        if self.width <= 0 or self.height <= 0:
            raise ValueError(f"image size must be > 0 px, got {self.width}x{self.height}")
        object.__setattr__(self, "matrix", matrix)
        object.__setattr__(self, "distortion", distortion if distortion.size else np.zeros(5))

    @staticmethod
    def pinhole(width: int, height: int, focal_px: float) -> CameraModel:
        """A distortion-free camera with square pixels and the principal point at the centre."""
        cx, cy = (width - 1) / 2.0, (height - 1) / 2.0
        matrix = np.array([[focal_px, 0.0, cx], [0.0, focal_px, cy], [0.0, 0.0, 1.0]])
        return CameraModel(matrix, np.zeros(5), width, height)

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) [px]."""
        return (self.width, self.height)


def _matrix_node(storage: cv2.FileStorage, name: str, source: str) -> Array:
    node = storage.getNode(name)
    if node.empty():
        raise PerceptionError(source, name, "missing (an OpenCV calibration file has it)")
    try:
        matrix = node.mat()
    except cv2.error:  # a scalar or a mapping: OpenCV asserts instead of returning None
        matrix = None
    if matrix is None:
        raise PerceptionError(source, name, "is not an OpenCV matrix (!!opencv-matrix)")
    return np.asarray(matrix, dtype=np.float64)


def _int_node(storage: cv2.FileStorage, name: str, source: str) -> int:
    node = storage.getNode(name)
    if node.empty() or not node.isInt():
        raise PerceptionError(source, name, "missing or not a whole number of pixels")
    return int(node.real())


def _parse_error(source: str, exc: BaseException) -> PerceptionError:
    # OpenCV's message names its own source file and function; keep the line and the reason.
    text = str(exc.__cause__ or exc)
    found = re.search(r"\((\d+)\): ([^\n]*?)'?$", text.strip().splitlines()[0] if text else "")
    if found is None:
        return PerceptionError(source, "file", "not a readable OpenCV YAML/XML file")
    return PerceptionError(source, f"line {found.group(1)}", found.group(2).strip())


def read_calibration(path: str | Path) -> CameraModel:
    """Read the camera model from an OpenCV calibration YAML file."""
    source = str(path)
    if not Path(path).is_file():
        raise PerceptionError(source, "file", "no such file")
    try:
        storage = cv2.FileStorage(source, cv2.FILE_STORAGE_READ)
    except (cv2.error, SystemError) as exc:  # the binding wraps cv2.error in a SystemError
        raise _parse_error(source, exc) from exc
    try:
        if not storage.isOpened():
            raise PerceptionError(source, "file", "not a readable OpenCV YAML/XML file")
        matrix = _matrix_node(storage, CAMERA_MATRIX, source)
        distortion = _matrix_node(storage, DISTORTION, source)
        width = _int_node(storage, WIDTH, source)
        height = _int_node(storage, HEIGHT, source)
    finally:
        storage.release()
    try:
        return CameraModel(matrix, distortion, width, height)
    except ValueError as exc:
        raise PerceptionError(source, None, str(exc)) from exc


def write_calibration(path: str | Path, camera: CameraModel, rms_px: float | None = None) -> None:
    """Write ``camera`` as an OpenCV calibration YAML file (with the RMS error if given)."""
    storage = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
    if not storage.isOpened():
        raise PerceptionError(str(path), "file", "cannot be written")
    try:
        storage.write(WIDTH, camera.width)
        storage.write(HEIGHT, camera.height)
        storage.write(CAMERA_MATRIX, camera.matrix)
        storage.write(DISTORTION, camera.distortion.reshape(1, -1))
        if rms_px is not None:
            storage.write("avg_reprojection_error", float(rms_px))
    finally:
        storage.release()
