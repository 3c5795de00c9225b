"""Generate the sample camera inputs of ``pbd perceive`` and ``pbd calibrate`` (README).

- ``camera/table.png``: the simulated world of ``make up`` (deploy/perception/world.yml: the cup,
  the tray and the box with their markers on top) as its camera sees it
  (deploy/perception/camera.yml, extrinsics.yml), 1280×720. ``pbd perceive camera/table.png
  --camera deploy/perception/camera.yml --markers deploy/perception/markers.yml --extrinsics
  deploy/perception/extrinsics.yml`` finds the three objects where world.yml puts them.
- ``camera/chessboard/view<k>.png``: eight views of a chessboard of 10×7 squares of 25 mm (9×6
  inner corners) by a 640×480 camera with f = 520 px, tilted up to 35°. ``pbd calibrate
  camera/chessboard/*.png --chessboard 9x6 --square 0.025`` recovers that focal length.

Rendered by the same renderer the tests use (:mod:`shared.perception.render`), without noise (so
the PNGs stay small). ``python -m shared.examples.make_camera_examples`` rewrites them; the
output is deterministic.
"""

from __future__ import annotations

import sys
from pathlib import Path

import cv2
import numpy as np
from scipy.spatial.transform import Rotation

from shared.engine.pose import pose_compose, pose_inverse
from shared.perception.camera import CameraModel, read_calibration
from shared.perception.detect import aruco_dictionary
from shared.perception.frames import look_at
from shared.perception.markermap import read_reference_map
from shared.perception.render import chessboard_plane, marker_plane, render
from shared.perception.yamlfile import read_yaml

HERE = Path(__file__).resolve().parent
DEPLOY = HERE.parents[1] / "deploy" / "perception"
#: The calibration sample's camera: 640×480 px, f = 520 px.
BOARD_CAMERA = CameraModel.pinhole(640, 480, 520.0)
BOARD_SQUARES = (10, 7)  # squares; the inner corners are 9×6
BOARD_SQUARE = 0.025  # [m]
BOARD_VIEWS = 8


def table_image() -> np.ndarray:
    """The deployed camera's view of the simulated world at start (BGR)."""
    camera = read_calibration(DEPLOY / "camera.yml")
    pose_base_camera = np.asarray(read_yaml(DEPLOY / "extrinsics.yml")["pose"], dtype=np.float64)
    world = read_yaml(DEPLOY / "world.yml")["references"]
    markers = read_reference_map(DEPLOY / "markers.yml")
    dictionary = aruco_dictionary(markers.dictionary)
    planes = []
    for spec in markers.markers.values():
        pose_base_object = np.asarray(world[spec.reference_id], dtype=np.float64)
        pose_base_marker = pose_compose(pose_base_object, pose_inverse(spec.offset))
        planes.append(marker_plane(dictionary, spec.marker_id, spec.size, pose_base_marker))
    return render(camera, pose_base_camera, planes, blur_px=0.5)


def board_images() -> list[np.ndarray]:
    """Views of the chessboard from about 0.5 m, tilted and shifted (BGR)."""
    rng = np.random.default_rng(15)
    images = []
    for _ in range(BOARD_VIEWS):
        tilt = Rotation.from_euler("xyz", rng.uniform(-35, 35, 3), degrees=True).as_quat()
        board = chessboard_plane(*BOARD_SQUARES, BOARD_SQUARE, np.concatenate(([0.0] * 3, tilt)))
        eye = [rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), rng.uniform(0.5, 0.6)]
        view = look_at(eye, [0.0, 0.0, 0.0], up=(0.0, 1.0, 0.0))
        images.append(render(BOARD_CAMERA, view, [board], blur_px=0.6))
    return images


def write_all(folder: Path) -> list[Path]:
    """Write the samples under ``folder`` (grey PNGs); returns their paths."""
    written = [folder / "table.png"]
    boards = folder / "chessboard"
    boards.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(written[0]), cv2.cvtColor(table_image(), cv2.COLOR_BGR2GRAY))
    for k, image in enumerate(board_images()):
        path = boards / f"view{k}.png"
        cv2.imwrite(str(path), cv2.cvtColor(image, cv2.COLOR_BGR2GRAY))
        written.append(path)
    return written


if __name__ == "__main__":
    target = Path(sys.argv[1]) if len(sys.argv) > 1 else HERE / "camera"
    for path in write_all(target):
        print(path)
