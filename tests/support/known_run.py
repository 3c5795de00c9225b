"""A known run, recorded without a stack: the files ``make up`` would leave for a scene move.

``record_known_run(root, cup_xyz)`` writes ``<root>/<run-id>/engine.rrd`` (the example adapted
to the cup at ``cup_xyz``: the demonstration, every RK4 step of the relaxation and its events),
``perception.rrd`` (the deployed camera's calibration, a rendered frame of the markers, the
corners OpenCV detects in it and both trajectories projected) and ``robot.rrd`` (the arm's
model at rest), through the project's own loggers; the viewer then shows them as one run.
"""

from __future__ import annotations

import time
from pathlib import Path

import cv2
import numpy as np
from scenes import example, moved_scene

from shared.contract.convert import reference_from_entry
from shared.engine import ParticleSimulation
from shared.engine.model import Scene
from shared.perception.camera import read_calibration
from shared.perception.detect import aruco_dictionary
from shared.perception.render import marker_plane, render
from shared.perception.yamlfile import read_yaml
from shared.recording import CameraLogger, EngineLogger, RobotLogger, new_run_id, open_recording

REPO = Path(__file__).resolve().parents[2]
DEPLOY = REPO / "deploy" / "perception"
STEPS = 150  # RK4 steps recorded of the relaxation
MARKERS = {"cup": 7, "tray": 8}  # deploy/perception/markers.yml
MARKER_SIZE = 0.05  # [m]


def record_known_run(root: Path, cup_xyz: tuple[float, float, float]) -> Path:
    """Record the run; returns its folder."""
    run = new_run_id()
    demo = example()
    scene = moved_scene(demo, "cup", cup_xyz, 30.0, seq=1)
    sim = ParticleSimulation(demo)
    now = time.time()
    with open_recording("engine", run, root) as rec:
        logger = EngineLogger(rec)
        logger.log_demonstration(demo)
        sim.set_scene(Scene.of(tuple(reference_from_entry(r) for r in scene.references)))
        logger.log_event("scene 1 applied", 0, now)
        for k in range(STEPS):
            sim.step()
            logger.log_iteration(sim.total_steps, now + 0.01 * k, sim)
        logger.log_event("scene 1 converged", sim.total_steps, now + 0.01 * STEPS)
    _record_camera(root, run, scene.references, demo.poses[:, :3], sim.poses()[:, :3], now)
    with open_recording("robot", run, root) as rec:
        RobotLogger(rec).log_model()
        RobotLogger(rec).log_joint_state([0.0, 0.25, 0.0, -1.771, 0.0, 1.121, 0.0], now)
    return root / run


def _record_camera(
    root: Path, run: str, references: object, demo: np.ndarray, adapted: np.ndarray, now: float
) -> None:
    camera = read_calibration(DEPLOY / "camera.yml")
    pose = np.asarray(read_yaml(DEPLOY / "extrinsics.yml")["pose"], dtype=np.float64)
    dictionary = aruco_dictionary("DICT_4X4_50")
    planes = []
    for entry in references:  # type: ignore[attr-defined]
        marker_pose = np.array(entry.pose, dtype=np.float64)
        marker_pose[2] = 0.09 if entry.id == "cup" else 0.03  # the marker on top of the object
        planes.append(marker_plane(dictionary, MARKERS[entry.id], MARKER_SIZE, marker_pose))
    image = render(camera, pose, planes)
    corners, ids, _ = cv2.aruco.ArucoDetector(dictionary).detectMarkers(image)
    with open_recording("perception", run, root) as rec:
        logger = CameraLogger(rec)
        logger.log_calibration(camera.matrix, camera.size, pose, now)
        logger.log_image(image, now, jpeg_quality=80)
        if ids is not None:
            logger.log_markers(np.array(corners), ids, now)
        logger.log_trajectories(now, demonstration=demo, adapted=adapted)
