"""Pose accuracy on rendered images with noise and blur, several markers, unknown markers, depth."""

from __future__ import annotations

import numpy as np
import pytest
from perception_fixtures import CAMERA, markers, overhead_camera, reference_map, table_pose

from shared.engine.pose import quat_angle
from shared.perception.markermap import MarkerSpec, ReferenceMap
from shared.perception.pipeline import PerceptionPipeline, PipelineConfig
from shared.perception.render import render, render_depth
from shared.perception.sources import Frame


def _frame(image: np.ndarray, depth: np.ndarray | None = None) -> Frame:
    return Frame(image, 0.0, 0, "test", depth)


@pytest.mark.parametrize("seed", range(6))
def test_one_marker_at_0_6_m_within_3_mm_and_1_degree(seed: int) -> None:
    rng = np.random.default_rng(seed)
    truth = table_pose(
        0.45 + rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), rng.uniform(-np.pi, np.pi)
    )
    # 15–35° off the vertical: straight above, tilt is barely observable (docs/perception.md).
    camera_pose = overhead_camera(0.6, tilt_deg=rng.uniform(15.0, 35.0), target=truth[:3])
    image = render(CAMERA, camera_pose, markers({3: truth}), blur_px=0.8, noise=3.0, rng=rng)
    pipeline = PerceptionPipeline(PipelineConfig(CAMERA, reference_map([3]), camera_pose))

    (estimate,) = pipeline.process(_frame(image)).references

    assert estimate.seen and estimate.pose is not None
    assert np.linalg.norm(estimate.pose[:3] - truth[:3]) <= 0.003
    assert np.degrees(quat_angle(estimate.pose[3:], truth[3:])) <= 1.0


def test_several_markers_in_one_frame_each_located() -> None:
    truths = {i: table_pose(0.35 + 0.05 * i, -0.12 + 0.06 * i, 0.4 * i) for i in range(5)}
    camera_pose = overhead_camera(0.6, tilt_deg=20.0)
    rng = np.random.default_rng(7)
    image = render(CAMERA, camera_pose, markers(truths), blur_px=0.7, noise=2.0, rng=rng)
    pipeline = PerceptionPipeline(PipelineConfig(CAMERA, reference_map(range(5)), camera_pose))

    result = pipeline.process(_frame(image))

    assert [e.reference_id for e in result.references] == [f"obj{i}" for i in range(5)]
    for i, estimate in enumerate(result.references):
        assert estimate.seen and estimate.pose is not None, estimate.reference_id
        assert estimate.pose[6] >= 0.0  # one sign for one rotation: w ≥ 0
        assert np.linalg.norm(estimate.pose[:3] - truths[i][:3]) <= 0.003


def test_marker_missing_from_the_map_is_ignored() -> None:
    camera_pose = overhead_camera(0.6, tilt_deg=10.0)
    scene = markers({1: table_pose(0.42, -0.05, 0.0), 9: table_pose(0.48, 0.05, 0.0)})
    image = render(CAMERA, camera_pose, scene, blur_px=0.5)
    pipeline = PerceptionPipeline(PipelineConfig(CAMERA, reference_map([1]), camera_pose))

    result = pipeline.process(_frame(image))

    assert [e.reference_id for e in result.references] == ["obj1"]
    assert result.references[0].seen
    assert result.ignored_markers == (9,)


def test_offset_turns_the_marker_pose_into_the_object_pose() -> None:
    # A 9 cm cube with the marker on its top face: the object frame is 4.5 cm below the marker.
    truth_marker = table_pose(0.45, 0.02, 0.3, z=0.09)
    camera_pose = overhead_camera(0.6, tilt_deg=15.0, target=truth_marker[:3])
    offset = np.array([0.0, 0.0, -0.045, 0.0, 0.0, 0.0, 1.0])
    ref_map = ReferenceMap({4: MarkerSpec(4, "cube", 0.05, 0.08, offset)})
    image = render(CAMERA, camera_pose, markers({4: truth_marker}), blur_px=0.5)

    (estimate,) = (
        PerceptionPipeline(PipelineConfig(CAMERA, ref_map, camera_pose))
        .process(_frame(image))
        .references
    )

    assert estimate.pose is not None
    np.testing.assert_allclose(
        estimate.pose[:3], truth_marker[:3] + np.array([0.0, 0.0, -0.045]), atol=0.003
    )
    assert estimate.radius == 0.08


def test_depth_corrects_the_distance_along_the_viewing_ray() -> None:
    # The map says 5.5 cm but the printed marker is 5 cm: from the image alone it looks 10 %
    # farther away; the depth image knows better.
    truth = table_pose(0.45, 0.0, 0.2)
    camera_pose = overhead_camera(0.6, tilt_deg=25.0)
    scene = markers({2: truth}, size=0.05)
    image = render(CAMERA, camera_pose, scene, blur_px=0.5)
    depth = render_depth(CAMERA, camera_pose, scene)
    wrong_size = reference_map([2], size=0.055)
    pipeline = PerceptionPipeline(PipelineConfig(CAMERA, wrong_size, camera_pose))

    without = pipeline.process(_frame(image)).references[0].pose
    pipeline.reset()
    with_depth = pipeline.process(_frame(image, depth)).references[0].pose

    assert without is not None and with_depth is not None
    assert np.linalg.norm(without[:3] - truth[:3]) > 0.04
    assert np.linalg.norm(with_depth[:3] - truth[:3]) <= 0.003
