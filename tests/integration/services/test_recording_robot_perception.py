"""The robot and perception services record into the run: the real hub and each service with a
run id, some motion or frames, Ctrl-C, then ``robot.rrd`` / ``perception.rrd`` read back with
rerun's own reader (docs/recording.md)."""

from __future__ import annotations

import signal
import time
import warnings
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
import zenoh
from recording_readback import entity_paths, recording_ids, rows, strip_points
from rerun.chunk import RrdReader
from service_procs import START_TIMEOUT_S, Service, client_session, free_port, start, wait_until

from services.perception.__main__ import prepare
from services.perception.config import PerceptionConfig
from services.perception.recording import PerceptionRecording
from services.robot.recording import RATE_HZ, RobotRecording
from shared.cli.main import main as pbd
from shared.contract.codec import decode, encode
from shared.contract.messages import AdaptedTrajectory, ReferencePoses, RobotState
from shared.contract.session import has_subscribers, wait_for_token
from shared.contract.topics import Topics
from shared.perception.camera import read_calibration
from shared.perception.extrinsics import parse_extrinsics
from shared.recording import (
    BUNDLED_URDF,
    Recorder,
    new_run_id,
    open_recording,
    paths,
    project_points,
    recording_id,
)
from shared.recording.camera import visible_runs
from shared.robot import DriverState
from shared.robot.driver import Motion

TOPICS = Topics()
DEPLOY = Path(__file__).resolve().parents[3] / "deploy" / "perception"
F32_TOL = 1e-3  # [m] or [px]: float32 values of a few hundred pixels / a metre


@pytest.fixture
def hub_endpoint(tmp_path: Path) -> Iterator[str]:
    """A hub subprocess on a free port; its endpoint."""
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    hub = start("services.hub", ["--listen", endpoint], tmp_path / "hub.log")
    try:
        wait_until(lambda: "hub ready" in hub.log_text(), START_TIMEOUT_S, "the hub")
        yield endpoint
    finally:
        hub.kill()


def _stop(service: Service) -> None:
    """Ctrl-C: the service closes its recording on the way out, within 3 s, status 0."""
    service.stop(signal.SIGINT, timeout_s=3.0)
    assert service.proc.returncode == 0, service.log_text()


def _line(start_pose: np.ndarray, offset: tuple[float, float, float]) -> AdaptedTrajectory:
    """A converged 1 s min-jerk trajectory moving the tool by ``offset`` [m]."""
    u = np.linspace(0.0, 1.0, 51)
    poses = np.tile(start_pose, (u.size, 1))
    poses[:, :3] += np.outer(10 * u**3 - 15 * u**4 + 6 * u**5, offset)
    now = time.time()
    return AdaptedTrajectory("line", u.copy(), poses, 10, 0.0, 0.0, True, 1, now, now)


def _source_times(path: Path, entity: str) -> list[float]:
    """The distinct ``source_time`` stamps [s, Unix time] of the rows of ``entity``, sorted."""
    stamps: set[int] = set()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # no footer: rerun warns about the whole-file scan
        for chunk in RrdReader(path).stream():
            batch = chunk.to_record_batch()
            if chunk.entity_path.lstrip("/") == entity and "source_time" in batch.schema.names:
                column = batch.column("source_time").cast("int64")  # [ns]
                stamps.update(int(t) for t in column.to_pylist() if t is not None)
    return [t * 1e-9 for t in sorted(stamps)]


def _publish(session: zenoh.Session, key: str, payload: bytes) -> None:
    with session.declare_publisher(key) as pub:
        wait_until(lambda: has_subscribers(pub), START_TIMEOUT_S, f"a subscriber of {key}")
        pub.put(payload)


def _latest(session: zenoh.Session, key: str) -> list[zenoh.Sample]:
    """A list that a subscriber of ``key`` appends every sample to (closed with the session)."""
    got: list[zenoh.Sample] = []
    session.declare_subscriber(key, got.append)
    return got


def test_the_robot_records_its_model_joints_and_executed_tool_path(
    tmp_path: Path, hub_endpoint: str, capsys: pytest.CaptureFixture[str]
) -> None:
    run_id = new_run_id()
    recordings = tmp_path / "recordings"
    args = ["--connect", hub_endpoint, "--run-id", run_id, "--recordings", str(recordings)]
    robot = start("services.robot", args, tmp_path / "robot.log")
    try:
        with client_session(hub_endpoint) as session:
            wait_for_token(session, TOPICS.alive("robot"), START_TIMEOUT_S)
            states = _latest(session, TOPICS.robot_state())
            wait_until(lambda: bool(states), 5.0, "a robot state")
            start_pose = decode(states[-1].payload.to_bytes(), RobotState).tool_pose
            traj = _line(start_pose, (0.05, 0.08, -0.05))

            def answer(query_: zenoh.Query) -> None:  # the engine's queryable, for pbd
                with query_:
                    query_.reply(TOPICS.adapted_trajectory(), encode(traj))

            with session.declare_queryable(TOPICS.adapted_trajectory(), answer):
                _publish(session, TOPICS.adapted_trajectory(), encode(traj))
                begun = time.monotonic()
                # Blocks until the arm finished the line (and fails the test otherwise).
                assert pbd(["robot", "execute", "--connect", hub_endpoint]) == 0, (
                    capsys.readouterr()
                )
            elapsed = time.monotonic() - begun
        _stop(robot)
    finally:
        robot.kill()

    path = recordings / run_id / "robot.rrd"
    assert path.is_file(), robot.log_text()
    assert recording_ids(path) == {recording_id(run_id)}
    entities = entity_paths(path)
    # The URDF's geometry (rerun's import) and its fixed transforms.
    assert any(e.startswith(f"{paths.ROBOT}/lwr7/visual_geometries/") for e in entities), entities
    assert "tf_static" in entities
    # Joint transforms: 7 per logged state, bounded by the recording rate (not the 100 Hz loop).
    joints = rows(path, paths.ROBOT_JOINTS, "Transform3D:translation")
    assert len(joints.values) % 7 == 0
    stamps = _source_times(path, paths.ROBOT_JOINTS)
    assert len(stamps) == len(joints.values) // 7  # one stamp per logged state
    assert len(stamps) >= RATE_HZ * elapsed / 2, (len(stamps), elapsed)  # kept up, roughly
    # At most RATE_HZ (30 Hz) of the 100 Hz loop: no two states closer than ~one period
    # (the loop's states are 10 ms apart; 20 ms allows for the recording thread's jitter).
    gaps = np.diff(stamps)
    assert float(np.min(gaps)) > 0.02, np.sort(gaps)[:5]
    assert (len(stamps) - 1) / (stamps[-1] - stamps[0]) <= RATE_HZ * 1.05
    # The tool path ends where the executed line ends.
    tool = rows(path, paths.ROBOT_TOOL_PATH, "LineStrips3D:strips")
    assert tool.values, "no tool path"
    last = strip_points(tool.values[-1])
    np.testing.assert_allclose(last[-1], traj.poses[-1, :3], atol=2e-3)  # ≤ 1 mm step + IK
    assert float(np.linalg.norm(last[-1] - last[0])) > 0.1  # the whole ~11 cm line is there


def test_perception_records_the_camera_frames_markers_and_the_adapted_trajectory(
    tmp_path: Path, hub_endpoint: str
) -> None:
    run_id = new_run_id()
    recordings = tmp_path / "recordings"
    args = ["--connect", hub_endpoint, "--run-id", run_id, "--recordings", str(recordings)]
    perception = start("services.perception", args, tmp_path / "perception.log")
    # Above the table in front of the robot: in the camera's view (deploy/perception/).
    u = np.linspace(0.0, 1.0, 40)
    poses = np.zeros((u.size, 7))
    poses[:, 0], poses[:, 1], poses[:, 2], poses[:, 4] = 0.45, -0.2 + 0.4 * u, 0.2, 1.0
    now = time.time()
    traj = AdaptedTrajectory("pick_place", u.copy(), poses, 5, 0.0, 0.0, True, 1, now, now)
    try:
        with client_session(hub_endpoint) as session:
            wait_for_token(session, TOPICS.alive("perception"), START_TIMEOUT_S)
            _publish(session, TOPICS.adapted_trajectory(), encode(traj))
            frames = _latest(session, TOPICS.reference_poses())
            # Frames processed after the trajectory arrived: it is projected with the next one.
            wait_until(lambda: len(frames) >= 10, 10.0, "ten processed frames")
            seq = decode(frames[-1].payload.to_bytes(), ReferencePoses).seq
        _stop(perception)
    finally:
        perception.kill()

    path = recordings / run_id / "perception.rrd"
    assert path.is_file(), perception.log_text()
    assert recording_ids(path) == {recording_id(run_id)}
    assert {paths.CAMERA, paths.CAMERA_IMAGE, paths.CAMERA_MARKERS} <= entity_paths(path)
    camera = read_calibration(DEPLOY / "camera.yml")
    pose = parse_extrinsics(str(DEPLOY / "extrinsics.yml"))
    pinhole = rows(path, paths.CAMERA_IMAGE, "Pinhole:image_from_camera")
    assert len(pinhole.values) == 1  # once: the calibration does not change in a run
    # Rerun stores the 3×3 matrix column-major.
    k = np.array(pinhole.values[0], dtype=np.float64).reshape(3, 3).T
    np.testing.assert_allclose(k, camera.matrix, atol=F32_TOL)
    extrinsics = rows(path, paths.CAMERA, "Transform3D:translation")
    np.testing.assert_allclose(extrinsics.array(0).reshape(3), pose[:3], atol=1e-6)
    # Images: at least one, at most one per 0.2 s (5 Hz) of the ≥ seq frames at 15 Hz.
    images = rows(path, paths.CAMERA_IMAGE, "EncodedImage:blob")
    assert 1 <= len(images.values) <= seq / 15.0 * 5.0 + 2, (len(images.values), seq)
    # Markers: the three markers of the simulated world (cup, tray, box), four corners each.
    markers = rows(path, paths.CAMERA_MARKERS, "Points2D:positions")
    assert len(markers.values) >= seq  # every processed frame
    corners = markers.array(-1).reshape(-1, 2)
    assert corners.shape == (12, 2), corners
    assert np.all((corners >= 0) & (corners < [camera.width, camera.height]))
    # The adapted trajectory projected once, exactly as perception's pixel maths gives.
    adapted = rows(path, paths.CAMERA_ADAPTED, "LineStrips2D:strips")
    assert len(adapted.values) == 1, perception.log_text()
    (want,) = visible_runs(*project_points(poses[:, :3], camera.matrix, pose))
    got = np.array(adapted.values[0][0], dtype=np.float64)  # type: ignore[index]
    np.testing.assert_allclose(got, want, atol=F32_TOL)


# -- a broken recording is switched off; the service goes on (in process, no Zenoh) -----------


def _fail(*_args: object, **_kwargs: object) -> None:
    raise OSError(28, "No space left on device")


def _broken(tmp_path: Path, service: str) -> Recorder:
    """A real recorder whose ``log`` raises, as a full disk would."""
    recorder = open_recording(service, new_run_id(), tmp_path)
    recorder.log = _fail  # type: ignore[method-assign]
    return recorder


def test_a_failing_robot_recording_warns_once_and_stops(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    recorder = open_recording("robot", new_run_id(), tmp_path)
    recording = RobotRecording(recorder, BUNDLED_URDF, rate_hz=100.0)
    recording.start()  # the model is recorded; then the disk fills up
    assert recording.enabled
    recorder.log = _fail  # type: ignore[method-assign]
    state = DriverState(
        np.zeros(7), np.array([0.45, 0, 0.35, 0, 1, 0, 0]), None, 0.0, Motion.IDLE, None, None
    )
    begun = time.monotonic()
    recording.offer(state, time.time())  # the state loop's call: returns at once
    assert time.monotonic() - begun < 0.01
    wait_until(lambda: not recording.enabled, 5.0, "the recording to switch itself off")
    recording.offer(state, time.time())  # still harmless
    recording.close()
    warnings_ = [r for r in caplog.records if "recording failed" in r.getMessage()]
    assert len(warnings_) == 1, caplog.text
    assert "No space left on device" in warnings_[0].getMessage()


def test_a_failing_perception_recording_warns_once_and_stops(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    inputs = prepare(PerceptionConfig())
    inputs.source.open()
    try:
        recording = PerceptionRecording(
            _broken(tmp_path, "perception"), inputs.core.pipeline.config
        )
        recording.start()
        assert not recording.enabled  # the calibration's log failed: off from the start
        frame = inputs.source.read()
        assert frame is not None
        outcome = inputs.core.handle_frame(frame, time.time())
        assert outcome.result is not None
        recording.frame(frame.image, outcome.result, time.time())  # a no-op, no exception
        recording.close()
    finally:
        inputs.source.close()
    assert sum("recording failed" in r.getMessage() for r in caplog.records) == 1, caplog.text
