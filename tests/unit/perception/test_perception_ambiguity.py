"""The planar ambiguity: a small, steeply tilted marker whose two IPPE poses fit about equally well.

A 2 cm marker 1 m away, seen 40° off its normal: the wrong solution is tilted ~80° the other way
and, with image noise, sometimes reprojects *better* than the true one. The prior must win then.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
from perception_fixtures import CAMERA, markers, overhead_camera, reference_map, table_pose

from shared.engine.pose import pose_compose, pose_inverse, quat_angle
from shared.perception.detect import MarkerDetector
from shared.perception.frames import Array, rotation_of
from shared.perception.pipeline import PerceptionPipeline, PipelineConfig
from shared.perception.render import render
from shared.perception.solve import PoseCandidate, choose, solve_candidates
from shared.perception.sources import Frame
from shared.perception.synthetic import SyntheticCamera

SIZE = 0.02  # [m]
SEEDS = range(12)


@cache
def _case(seed: int) -> tuple[np.ndarray, Array, Array]:
    """(image, pose_base_camera, true marker pose in the base frame) of one noisy view; rendered
    once per seed (~65 ms) for the three tests that look at it, read-only."""
    rng = np.random.default_rng(seed)
    truth = table_pose(0.45, 0.0, rng.uniform(0.0, 2.0 * np.pi))
    camera_pose = overhead_camera(1.0, tilt_deg=40.0)
    image = render(CAMERA, camera_pose, markers({5: truth}, SIZE), blur_px=0.8, noise=4.0, rng=rng)
    for array in (image, camera_pose, truth):
        array.flags.writeable = False
    return image, camera_pose, truth


def _candidates(seed: int) -> tuple[list[PoseCandidate], Array, Array]:
    image, camera_pose, truth = _case(seed)
    (detection,) = MarkerDetector().detect(image)
    truth_camera = pose_compose(pose_inverse(camera_pose), truth)
    return solve_candidates(detection.corners, SIZE, CAMERA), truth_camera, camera_pose


def _angle_deg(a: Array, b: Array) -> float:
    return float(np.degrees(quat_angle(a[3:], b[3:])))


def test_the_constructed_case_is_ambiguous_and_fools_the_reprojection_error() -> None:
    fooled = 0
    for seed in SEEDS:
        candidates, truth_camera, _ = _candidates(seed)
        assert len(candidates) == 2
        angles = [_angle_deg(c.pose_camera_marker, truth_camera) for c in candidates]
        assert max(angles) > 60.0  # the two solutions really are far apart
        fooled += angles[0] > angles[1]
    assert fooled >= 1  # at least one view where the better fit is the wrong pose


@pytest.mark.parametrize("seed", SEEDS)
def test_the_table_normal_picks_the_true_solution(seed: int) -> None:
    image, camera_pose, truth = _case(seed)
    pipeline = PerceptionPipeline(PipelineConfig(CAMERA, reference_map([5], SIZE), camera_pose))

    (estimate,) = pipeline.process(Frame(image, 0.0, 0, "test")).references

    assert estimate.pose is not None and estimate.observation is not None
    assert _angle_deg(estimate.pose, truth) < 15.0  # not the flipped one (~80° off)


def test_the_previous_pose_beats_the_normal_prior() -> None:
    for seed in SEEDS:
        candidates, truth_camera, _ = _candidates(seed)
        if candidates[1].error_px / candidates[0].error_px < 2.0:
            break
    else:
        pytest.fail("no ambiguous view among the seeds")
    wrong = max(candidates, key=lambda c: _angle_deg(c.pose_camera_marker, truth_camera))
    misleading_normal = rotation_of(wrong.pose_camera_marker)[:, 2]

    by_normal = choose(candidates, None, misleading_normal)
    by_previous = choose(candidates, truth_camera, misleading_normal)

    assert by_normal.ambiguous and by_normal.chosen_by == "normal"
    assert by_normal.pose_camera_marker is wrong.pose_camera_marker
    assert by_previous.chosen_by == "previous"
    assert _angle_deg(by_previous.pose_camera_marker, truth_camera) < 15.0


def test_a_clear_winner_is_taken_whatever_the_prior() -> None:
    # A 5 cm marker at 0.5 m, 30° off: the error ratio is large, the priors are not consulted.
    truth = table_pose(0.45, 0.0, 0.3)
    camera_pose = overhead_camera(0.5, tilt_deg=30.0)
    image = render(CAMERA, camera_pose, markers({5: truth}), blur_px=0.5)
    (detection,) = MarkerDetector().detect(image)
    candidates = solve_candidates(detection.corners, 0.05, CAMERA)
    upside_down = np.array([0.0, 0.0, 1.0])  # a prior pointing away from the camera

    chosen = choose(candidates, None, upside_down)

    assert not chosen.ambiguous and chosen.chosen_by == "reprojection"
    truth_camera = pose_compose(pose_inverse(camera_pose), truth)
    assert _angle_deg(chosen.pose_camera_marker, truth_camera) < 1.0


def test_pipeline_uses_the_previous_pose_in_later_frames() -> None:
    truth = table_pose(0.45, 0.0, 1.0)
    camera_pose = overhead_camera(1.0, tilt_deg=40.0)
    # Five frames (~80 ms each): with this seed frames 1-3 after the first are ambiguous.
    source = SyntheticCamera(
        CAMERA, camera_pose, markers({5: truth}, SIZE), frames=5, noise=4.0, blur_px=0.8, seed=2
    )
    pipeline = PerceptionPipeline(PipelineConfig(CAMERA, reference_map([5], SIZE), camera_pose))

    with source:
        observations = [pipeline.process(f).references[0].observation for f in source]

    assert all(o is not None for o in observations)
    ambiguous = [o for o in observations[1:] if o is not None and o.ambiguous]
    assert ambiguous, "no ambiguous frame: the case is not hard enough"
    for observation in ambiguous:
        assert observation.chosen_by == "previous"
        assert _angle_deg(observation.pose_base_object, truth) < 15.0
