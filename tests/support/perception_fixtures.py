"""Helpers of the perception tests: the test camera, rendered scenes, written config files."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np
import yaml
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from shared.perception.camera import CameraModel, write_calibration
from shared.perception.detect import aruco_dictionary
from shared.perception.frames import Array, look_at
from shared.perception.markermap import MarkerSpec, ReferenceMap
from shared.perception.render import Plane, marker_plane

DICTIONARY = aruco_dictionary("DICT_4X4_50")
#: The camera of the brief: 1280x720, f = 900 px.
CAMERA = CameraModel.pinhole(1280, 720, 900.0)
#: Where the markers lie in the tests [m]: on the table (z = 0) in front of the robot.
TABLE_CENTRE = np.array([0.45, 0.0, 0.0])


def table_pose(x: float, y: float, yaw: float, z: float = 0.0) -> Array:
    """A pose lying flat on the table (z up), turned by ``yaw`` [rad]."""
    quat = Rotation.from_euler("z", yaw).as_quat()
    return np.concatenate(([x, y, z], quat))


def overhead_camera(distance: float, tilt_deg: float, target: Array = TABLE_CENTRE) -> Array:
    """A camera ``distance`` [m] from ``target``, its axis ``tilt_deg`` from the vertical."""
    tilt = np.radians(tilt_deg)
    eye = target + distance * np.array([-np.sin(tilt), 0.0, np.cos(tilt)])
    return look_at(eye, target, up=(1.0, 0.0, 0.0))


def markers(poses: dict[int, Array], size: float = 0.05) -> list[Plane]:
    """Marker planes of edge ``size`` [m] at ``poses``, by marker id."""
    return [marker_plane(DICTIONARY, i, size, pose) for i, pose in poses.items()]


def reference_map(ids: Sequence[int], size: float = 0.05) -> ReferenceMap:
    """Marker ``i`` → reference ``obj<i>``, radius 4 cm, no offset."""
    return ReferenceMap({i: MarkerSpec(i, f"obj{i}", size, 0.04) for i in ids})


def write_map(path: Path, ids: Sequence[int], size: float = 0.05) -> Path:
    """A marker-map YAML for ``ids`` (references ``obj<i>``)."""
    doc = {
        "dictionary": "DICT_4X4_50",
        "markers": [
            {"marker": i, "reference": f"obj{i}", "size": size, "radius": 0.04} for i in ids
        ],
    }
    path.write_text(yaml.safe_dump(doc), encoding="utf-8")
    return path


def write_camera(path: Path, camera: CameraModel = CAMERA) -> Path:
    """An OpenCV calibration YAML of ``camera``."""
    write_calibration(path, camera)
    return path


def write_image(path: Path, image: NDArray[np.uint8]) -> Path:
    """An image file (PNG, lossless)."""
    assert cv2.imwrite(str(path), image)
    return path
