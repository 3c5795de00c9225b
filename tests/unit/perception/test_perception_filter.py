"""Smoothing, outlier rejection and 'not seen' reporting, on the filter and through the pipeline."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pytest
from perception_fixtures import CAMERA, markers, overhead_camera, reference_map, table_pose

from shared.perception.pipeline import PerceptionPipeline, PipelineConfig
from shared.perception.render import Plane
from shared.perception.smoothing import FilterConfig, PoseFilter, blend
from shared.perception.synthetic import SyntheticCamera

START = table_pose(0.45, 0.0, 0.0)


def _moved(dx: float) -> np.ndarray:
    pose = START.copy()
    pose[0] += dx
    return pose


def test_blend_halfway_is_the_midpoint_and_half_the_rotation() -> None:
    a, b = table_pose(0.0, 0.0, 0.0), table_pose(0.2, 0.0, 1.0)
    mid = blend(a, b, 0.5)
    np.testing.assert_allclose(mid, table_pose(0.1, 0.0, 0.5), atol=1e-12)


def test_smoothing_weight_follows_the_time_constant() -> None:
    pose_filter = PoseFilter(FilterConfig(time_constant_s=0.1))
    pose_filter.update(START, 0.0)
    pose_filter.update(_moved(0.01), 0.1)  # dt = τ → α = 1 − 1/e
    assert pose_filter.pose is not None
    assert pose_filter.pose[0] - START[0] == pytest.approx(0.01 * (1.0 - np.exp(-1.0)))


def test_without_smoothing_each_measurement_is_taken() -> None:
    pose_filter = PoseFilter(FilterConfig(time_constant_s=0.0))
    pose_filter.update(START, 0.0)
    pose_filter.update(_moved(0.01), 0.033)
    assert pose_filter.pose is not None
    np.testing.assert_allclose(pose_filter.pose, _moved(0.01))


def test_a_jump_needs_confirmation_by_the_next_frames() -> None:
    pose_filter = PoseFilter(FilterConfig(time_constant_s=0.0, jump_m=0.03, confirm_frames=3))
    assert pose_filter.update(START, 0.0) == "accepted"
    assert pose_filter.update(_moved(0.10), 0.1) == "unconfirmed"
    assert pose_filter.update(_moved(0.101), 0.2) == "unconfirmed"
    assert pose_filter.pose is not None
    np.testing.assert_allclose(pose_filter.pose, START)  # still where it was
    assert pose_filter.stamp == 0.0
    assert pose_filter.update(_moved(0.102), 0.3) == "accepted"
    np.testing.assert_allclose(pose_filter.pose, _moved(0.102))  # no blending across a jump


def test_disagreeing_jumps_do_not_confirm_each_other() -> None:
    pose_filter = PoseFilter(FilterConfig(time_constant_s=0.0, jump_m=0.03, confirm_frames=2))
    pose_filter.update(START, 0.0)
    assert pose_filter.update(_moved(0.10), 0.1) == "unconfirmed"
    assert pose_filter.update(_moved(-0.10), 0.2) == "unconfirmed"  # another outlier
    assert pose_filter.update(_moved(0.0), 0.3) == "accepted"
    assert pose_filter.pose is not None
    np.testing.assert_allclose(pose_filter.pose, START, atol=1e-12)


def _scene(stamp: float) -> Sequence[Plane]:
    """Object 1 still; object 2 gone at frame 2; object 1 misplaced (10 cm) in frame 4 only."""
    frame = round(stamp * 30.0)
    poses = {1: _moved(0.12) if frame == 4 else START}
    if frame < 2:
        poses[2] = table_pose(0.40, 0.1, 0.5)
    return markers(poses)


def test_pipeline_reports_not_seen_and_rejects_a_one_frame_jump() -> None:
    camera_pose = overhead_camera(0.6, tilt_deg=15.0)
    source = SyntheticCamera(CAMERA, camera_pose, _scene, frames=6, noise=2.0, blur_px=0.6)
    config = PipelineConfig(CAMERA, reference_map([1, 2]), camera_pose, filter=FilterConfig())
    pipeline = PerceptionPipeline(config)

    with source:
        results = [pipeline.process(frame) for frame in source]

    statuses = [[e.status for e in r.references] for r in results]
    assert statuses == [
        ["seen", "seen"],
        ["seen", "seen"],
        ["seen", "not_seen"],
        ["seen", "not_seen"],
        ["unconfirmed", "not_seen"],
        ["seen", "not_seen"],
    ]
    gone = results[3].references[1]
    assert gone.pose is not None and gone.stamp == pytest.approx(1 / 30)  # kept, old stamp
    last_seen = results[1].references[1].pose
    assert last_seen is not None
    np.testing.assert_allclose(gone.pose, last_seen)
    jumped = results[4].references[0]
    assert jumped.pose is not None and jumped.observation is not None
    assert np.linalg.norm(jumped.pose[:3] - START[:3]) < 0.003  # the estimate did not move
    assert np.linalg.norm(jumped.observation.pose_base_object[:3] - START[:3]) > 0.1
    assert [r.stamp for r in results] == pytest.approx([i / 30 for i in range(6)])


def _moved_at_frame_3(stamp: float) -> Sequence[Plane]:
    """Object 1 at START, then 10 cm away from frame 3 on (placed there and left)."""
    return markers({1: _moved(0.10) if round(stamp * 30.0) >= 3 else START})


def test_a_moved_object_is_followed_at_the_second_frame_that_shows_it() -> None:
    # The default filter confirms a jump with one more agreeing frame: the engine hears of a
    # moved object one frame period after the frame it moved in (docs/perception.md, "Filter"),
    # while a single wrong frame (the test above) still moves nothing.
    camera_pose = overhead_camera(0.6, tilt_deg=15.0)
    source = SyntheticCamera(CAMERA, camera_pose, _moved_at_frame_3, frames=6, noise=2.0)
    pipeline = PerceptionPipeline(PipelineConfig(CAMERA, reference_map([1]), camera_pose))

    with source:
        results = [pipeline.process(frame).references[0] for frame in source]

    assert [e.status for e in results] == ["seen"] * 3 + ["unconfirmed", "seen", "seen"]
    followed = results[4].pose
    assert followed is not None
    assert np.linalg.norm(followed[:3] - _moved(0.10)[:3]) < 0.003
    assert results[4].stamp == pytest.approx(4 / 30)


def test_invalid_filter_settings_are_refused() -> None:
    with pytest.raises(ValueError, match="confirm_frames"):
        FilterConfig(confirm_frames=0)
