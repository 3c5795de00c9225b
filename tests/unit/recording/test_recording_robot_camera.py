"""Robot and camera recordings, read back; the projection helper against OpenCV."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
from recording_readback import entity_paths, rows, strip_points
from scipy.spatial.transform import Rotation

from shared.recording import (
    CameraLogger,
    Recorder,
    RobotLogger,
    new_run_id,
    open_recording,
    paths,
    project_points,
)
from shared.recording.camera import visible_runs

T = 1.8e9  # [s since the epoch]
K = np.array([[900.0, 0.0, 640.0], [0.0, 880.0, 360.0], [0.0, 0.0, 1.0]])
# A camera 1 m above the table at x = 0.5, looking straight down (its z along −z of the base).
POSE_BASE_CAMERA = np.concatenate(
    ([0.5, 0.0, 1.0], Rotation.from_euler("x", 180.0, degrees=True).as_quat())
)


def test_robot_model_joints_and_tool_path(tmp_path: Path) -> None:
    run = new_run_id()
    tcp = [[0.4, 0.0, 0.5], [0.4, 0.0, 0.5], [0.41, 0.0, 0.5], [0.42, 0.01, 0.5]]
    with open_recording("robot", run, tmp_path) as rec:
        robot = RobotLogger(rec)
        robot.log_model()
        for k, p in enumerate(tcp):
            robot.log_joint_state(np.full(7, 0.1 * k), T + 0.01 * k, tcp_position=p)
    path = tmp_path / run / "robot.rrd"
    found = entity_paths(path)
    assert any(e.startswith("robot/lwr7/visual_geometries/") for e in found), sorted(found)
    joints = rows(path, paths.ROBOT_JOINTS, "Transform3D:child_frame")
    assert len(joints.values) == 7 * len(tcp)
    children = {str(v[0]) for v in joints.values if isinstance(v, list)}
    assert children == {j.child_link for j in robot.joints}
    # The second point repeats the first (the tool stood still): it is not drawn twice.
    strip = strip_points(rows(path, paths.ROBOT_TOOL_PATH, "LineStrips3D:strips").values[-1])
    np.testing.assert_allclose(strip, np.array(tcp)[[0, 2, 3]], atol=1e-6)


def test_joint_positions_by_name() -> None:
    robot = RobotLogger(Recorder("robot", "test", None, None))
    assert len(robot.joint_names) == 7
    with pytest.raises(ValueError, match="lack"):
        robot.log_joint_state({"lwr_a1": 0.0}, T)
    with pytest.raises(ValueError, match="3 joint positions"):
        robot.log_joint_state([0.0, 0.0, 0.0], T)


def test_projection_matches_opencv() -> None:
    rng = np.random.default_rng(7)
    points = np.column_stack(
        (rng.uniform(0.2, 0.8, 50), rng.uniform(-0.3, 0.3, 50), rng.uniform(0.0, 0.4, 50))
    )
    uv, front = project_points(points, K, POSE_BASE_CAMERA)
    assert front.all()
    # OpenCV wants the base-to-camera transform: the inverse of the camera pose.
    R_base_camera = Rotation.from_quat(POSE_BASE_CAMERA[3:]).as_matrix()
    rvec, _ = cv2.Rodrigues(R_base_camera.T)
    tvec = -R_base_camera.T @ POSE_BASE_CAMERA[:3]
    expected, _ = cv2.projectPoints(points, rvec, tvec, K, None)
    np.testing.assert_allclose(uv, expected.reshape(-1, 2), atol=1e-6)


def test_points_behind_the_camera_split_the_strip() -> None:
    z = np.array([0.0, 0.1, 2.0, 2.5, 0.1, 0.2, 0.3])  # [m]: the 3rd and 4th are above the camera
    points = np.column_stack((np.full(7, 0.5), np.linspace(-0.1, 0.1, 7), z))
    uv, front = project_points(points, K, POSE_BASE_CAMERA)
    assert front.tolist() == [True, True, False, False, True, True, True]
    assert np.isnan(uv[2:4]).all()
    runs = visible_runs(uv, front)
    assert [len(r) for r in runs] == [2, 3]


def test_camera_recording(tmp_path: Path) -> None:
    run = new_run_id()
    corners = np.array([[[100, 100], [150, 100], [150, 150], [100, 150]]], dtype=np.float64)
    adapted = np.column_stack((np.linspace(0.3, 0.7, 20), np.zeros(20), np.full(20, 0.1)))
    with open_recording("camera", run, tmp_path) as rec:
        camera = CameraLogger(rec)
        with pytest.raises(RuntimeError, match="log_calibration"):
            camera.log_trajectories(T, adapted=adapted)
        camera.log_calibration(K, (1280, 720), POSE_BASE_CAMERA, T)
        camera.log_image(np.zeros((720, 1280, 3), dtype=np.uint8), T)
        camera.log_markers(corners, [7], T)
        camera.log_trajectories(
            T, demonstration=adapted + np.array([0.0, 0.1, 0.0]), adapted=adapted
        )
    path = tmp_path / run / "camera.rrd"
    found = entity_paths(path)
    for entity in (paths.CAMERA, paths.CAMERA_IMAGE, paths.CAMERA_DEMONSTRATION):
        assert entity in found
    assert rows(path, paths.CAMERA_IMAGE, "Pinhole:image_from_camera").values
    assert rows(path, paths.CAMERA_IMAGE, "Image:buffer").values
    markers = rows(path, paths.CAMERA_MARKERS, "Points2D:positions").array(-1)
    np.testing.assert_allclose(markers, corners.reshape(-1, 2))
    strip = strip_points(rows(path, paths.CAMERA_ADAPTED, "LineStrips2D:strips").values[-1])
    np.testing.assert_allclose(strip, project_points(adapted, K, POSE_BASE_CAMERA)[0], atol=1e-3)
