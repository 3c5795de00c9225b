"""The synthetic grasping series S1–S5 (IV-A, Experiment 1): determinism and invariants."""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
from numpy.typing import NDArray

from shared.engine.model import Demonstration
from shared.engine.pose import quat_angle, quat_conj, quat_log, quat_mul, quat_rotate
from shared.evaluation.synthetic import (
    OBSTACLE_RADIUS,
    SERIES,
    TARGET_RADIUS,
    GraspScene,
    demonstrate,
    draw_variation,
    generate_all,
    generate_series,
    nominal_scene,
    perturb,
    yaw_quaternion,
)

Array = NDArray[np.float64]

COUNT = 8  # demonstrations per series in these tests (the default, 20, is checked once)
END_TOLERANCE = 0.004  # [m] the grasp ends at the target within this (noise σ is 0.5 mm per axis)
Z = np.array([0.0, 0.0, 1.0])


@cache
def series(name: str) -> tuple[Demonstration, ...]:
    return tuple(generate_series(name, COUNT, seed=11))


def turn_back(p: Array) -> Array:
    """Undo S2's quarter turn about the vertical: (x, y, z) → (y, −x, z)."""
    return np.stack((p[..., 1], -p[..., 0], p[..., 2]), axis=-1)


def same_demonstration(a: Demonstration, b: Demonstration) -> bool:
    return (
        a.name == b.name
        and np.array_equal(a.times, b.times)
        and np.array_equal(a.poses, b.poses)
        and a.gripper is not None
        and b.gripper is not None
        and np.array_equal(a.gripper, b.gripper)
        and all(
            r.id == s.id and np.array_equal(r.pose, s.pose) and r.radius == s.radius
            for r, s in zip(a.references, b.references, strict=True)
        )
    )


# --- determinism and shape -------------------------------------------------------------------


def test_same_seed_same_demonstrations_and_series_are_independent() -> None:
    alone = generate_series("S3", 3, seed=5)
    again = generate_series("S3", 3, seed=5)
    together = generate_all(3, seed=5)["S3"]
    assert all(same_demonstration(a, b) for a, b in zip(alone, again, strict=True))
    assert all(same_demonstration(a, b) for a, b in zip(alone, together, strict=True))
    other = generate_series("S3", 3, seed=6)
    assert not np.array_equal(alone[0].poses[:, :3][:50], other[0].poses[:, :3][:50])


def test_default_is_twenty_named_demonstrations() -> None:
    demos = generate_series("S1")
    assert [d.name for d in demos] == [f"S1/{k:02d}" for k in range(1, 21)]
    assert sorted(generate_all(1)) == list(SERIES)


def test_unknown_series_is_an_error() -> None:
    with pytest.raises(ValueError, match="S6"):
        generate_series("S6")


@pytest.mark.parametrize("name", SERIES)
def test_every_demonstration_is_a_valid_grasp(name: str) -> None:
    for demo in series(name):
        assert 150 <= demo.n <= 450
        np.testing.assert_allclose(np.diff(demo.times), 0.01, atol=1e-12)  # 100 Hz
        q = demo.poses[:, 3:]
        np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
        assert np.all(np.sum(q[1:] * q[:-1], axis=1) > 0.99)  # continuous, no sign jumps
        # Human-like speeds: nothing faster than 1.5 m/s even with the sensor noise.
        assert np.max(np.linalg.norm(np.diff(demo.poses[:, :3], axis=0), axis=1)) < 0.015

        target = demo.reference("target")
        assert target.radius == TARGET_RADIUS
        ids = [r.id for r in demo.references]
        assert ids == (["target", "obstacle"] if name == "S5" else ["target"])

        # Open, then closed once at the target, and closed to the end.
        g = demo.gripper
        assert g is not None
        assert set(np.unique(g)) == {0.0, 1.0}
        assert g[0] == 0.0 and g[-1] == 1.0
        assert np.all(np.diff(g) >= 0.0)
        closed = g == 1.0
        assert np.count_nonzero(closed) >= 10
        distance = np.linalg.norm(demo.poses[:, :3] - target.pose[:3], axis=1)
        assert np.all(distance[closed] < END_TOLERANCE)
        assert distance[-1] < END_TOLERANCE

        # The grasp orientation: tool z-axis against the target's z-axis (a few degrees of noise).
        tool_z = quat_rotate(demo.poses[-1, 3:], Z)
        target_z = quat_rotate(target.pose[3:], Z)
        assert np.degrees(np.arccos(np.clip(-tool_z @ target_z, -1.0, 1.0))) < 2.0


@pytest.mark.parametrize("name", SERIES)
def test_the_start_pose_is_the_first_sample(name: str) -> None:
    start = nominal_scene(name, seed=11).start
    for demo in series(name):
        # Start offsets are at most 2 cm per axis and 5° of yaw, plus the sensor noise.
        assert np.all(np.abs(demo.poses[0, :3] - start[:3]) <= [0.022, 0.022, 0.012])
        assert np.degrees(quat_angle(demo.poses[0, 3:], start[3:])) < 6.5
        # The demonstrator holds still before moving: the first samples agree to noise level.
        assert np.linalg.norm(demo.poses[1, :3] - demo.poses[0, :3]) < 0.01


@pytest.mark.parametrize("name", ["S1", "S2", "S3", "S5"])
def test_the_target_is_approached_from_above(name: str) -> None:
    for demo in series(name):
        target = demo.reference("target").pose[:3]
        low = demo.poses[:, 2] < target[2] + 0.05
        horizontal = np.linalg.norm(demo.poses[low, :2] - target[:2], axis=1)
        assert np.all(horizontal < 0.005)
        assert np.all(demo.poses[:, 2] > target[2] - 0.003)


def test_sensor_noise_has_the_documented_size() -> None:
    rng = np.random.default_rng(0)
    variation = draw_variation(rng)
    scene = perturb(nominal_scene("S1"), variation)
    clean = demonstrate(scene, variation, "clean")
    noisy = demonstrate(scene, variation, "noisy", np.random.default_rng(1))
    assert np.std(noisy.poses[:, :3] - clean.poses[:, :3]) == pytest.approx(0.0005, rel=0.1)
    rotation = quat_log(quat_mul(noisy.poses[:, 3:], quat_conj(clean.poses[:, 3:])))
    assert np.degrees(np.std(rotation)) == pytest.approx(0.3, rel=0.1)


def test_demonstrations_differ_like_human_repetitions() -> None:
    demos = series("S1")
    assert len({d.n for d in demos}) > 1  # durations differ
    # The paths differ by centimetres in the middle, not by millimetres.
    middles = np.array([d.poses[d.n // 2, :3] for d in demos])
    assert np.max(np.ptp(middles, axis=0)) > 0.02


# --- the series relative to S1 -----------------------------------------------------------------


def test_s2_is_the_s1_scene_turned_a_quarter_about_the_vertical() -> None:
    s1, s2 = nominal_scene("S1"), nominal_scene("S2")
    quarter = yaw_quaternion(np.pi / 2.0)
    for a, b in ((s1.start, s2.start), (s1.target, s2.target)):
        np.testing.assert_allclose(turn_back(b[:3]), a[:3], atol=1e-15)
        assert quat_angle(b[3:], quat_mul(quarter, a[3:])) < 1e-12
        # Distances to the robot base are kept, so the turned scene is as reachable.
        assert np.linalg.norm(b[:3]) == pytest.approx(np.linalg.norm(a[:3]))
    for demo in series("S2"):
        # Turned back, every S2 demonstration is in S1's scene (within the placement variation).
        np.testing.assert_array_less(
            np.abs(turn_back(demo.reference("target").pose[:3]) - s1.target[:3]), 0.0151
        )
        np.testing.assert_array_less(
            np.abs(turn_back(demo.poses[0, :3]) - s1.start[:3]), [0.022, 0.022, 0.012]
        )


@pytest.mark.parametrize("name", ["S1", "S3", "S4", "S5"])
def test_turning_the_scene_turns_the_demonstration(name: str) -> None:
    rng = np.random.default_rng(4)
    variation = draw_variation(rng)
    scene = perturb(nominal_scene(name, seed=2), variation)
    angle = np.pi / 2.0
    plain = demonstrate(scene, variation, "x")
    turned = demonstrate(scene.rotated_about_vertical(angle), variation, "x")
    q = yaw_quaternion(angle)
    np.testing.assert_allclose(turned.poses[:, :3], quat_rotate(q, plain.poses[:, :3]), atol=1e-12)
    assert np.max(quat_angle(turned.poses[:, 3:], quat_mul(q, plain.poses[:, 3:]))) < 1e-6
    assert plain.gripper is not None and turned.gripper is not None
    assert np.array_equal(turned.gripper, plain.gripper)


def test_s3_turns_only_the_target_and_the_grasp_follows() -> None:
    s1, s3 = nominal_scene("S1"), nominal_scene("S3")
    np.testing.assert_array_equal(s3.start, s1.start)
    np.testing.assert_array_equal(s3.target[:3], s1.target[:3])
    assert np.degrees(quat_angle(s3.target[3:], s1.target[3:])) == pytest.approx(90.0)
    x = np.array([1.0, 0.0, 0.0])
    for name, expected in (("S1", [1.0, 0.0, 0.0]), ("S3", [0.0, 1.0, 0.0])):
        for demo in series(name):
            start_x = quat_rotate(demo.poses[0, 3:], x)
            end_x = quat_rotate(demo.poses[-1, 3:], x)
            # The tool starts with its x-axis along world x (±5° yaw) in both series and ends
            # along the target's x-axis: world x in S1, world y in S3 (±3° yaw, noise).
            assert np.degrees(np.arccos(start_x @ x)) < 6.5
            assert np.degrees(np.arccos(np.clip(end_x @ expected, -1.0, 1.0))) < 4.5


def test_s4_is_an_arbitrary_three_d_scene_within_reach() -> None:
    scene = nominal_scene("S4", seed=11)
    for pose in (scene.start, scene.target):
        assert 0.3 <= np.linalg.norm(pose[:3]) <= 0.8
    assert np.linalg.norm(scene.start[:3] - scene.target[:3]) >= 0.25
    # Neither is the upright table-top case of S1: the target is tilted, the tool not pointing down.
    target_tilt = np.degrees(np.arccos(quat_rotate(scene.target[3:], Z) @ Z))
    assert 0.0 < target_tilt <= 45.0
    assert scene.obstacle is None
    other = nominal_scene("S4", seed=12)
    assert not np.allclose(other.target, scene.target)
    for demo in series("S4"):
        target = demo.reference("target").pose
        # The approach runs along the tilted target's own z-axis, not the world vertical.
        axis = quat_rotate(target[3:], Z)
        height = (demo.poses[:, :3] - target[:3]) @ axis
        assert demo.gripper is not None
        closing = demo.gripper == 1.0
        assert np.all(np.abs(height[closing]) < END_TOLERANCE)
        near = np.linalg.norm(demo.poses[:, :3] - target[:3], axis=1) < 0.05
        off_axis = np.linalg.norm(
            demo.poses[near, :3] - target[:3] - height[near, None] * axis, axis=1
        )
        assert np.all(off_axis < 0.005)


def test_s5_goes_around_the_obstacle_on_the_way() -> None:
    s1, s5 = nominal_scene("S1"), nominal_scene("S5")
    assert s5.obstacle is not None
    np.testing.assert_array_equal(s5.start, s1.start)
    np.testing.assert_array_equal(s5.target, s1.target)
    # The obstacle is on the straight way from the start to above the target.
    a, b = s1.start[:3], s1.target[:3] + 0.09 * Z
    s = np.clip((s5.obstacle - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
    assert np.linalg.norm(a + s * (b - a) - s5.obstacle) < 1e-12
    for demo in series("S5"):
        obstacle = demo.reference("obstacle")
        assert obstacle.radius == OBSTACLE_RADIUS
        distance = np.linalg.norm(demo.poses[:, :3] - obstacle.pose[:3], axis=1)
        assert np.min(distance) > OBSTACLE_RADIUS + 0.015
        # It goes around, not over: near the obstacle the path is beside it, at its height.
        closest = int(np.argmin(distance))
        assert abs(demo.poses[closest, 2] - obstacle.pose[2]) < 0.03


def test_obstacle_scene_without_a_way_around_is_refused() -> None:
    rng = np.random.default_rng(0)
    variation = draw_variation(rng)
    start = np.array([0.4, 0.0, 0.3, 1.0, 0.0, 0.0, 0.0])
    target = np.array([0.6, 0.0, 0.03, 0.0, 0.0, 0.0, 1.0])
    # An obstacle centred on the start itself can never be cleared.
    scene = GraspScene(start, target, start[:3].copy())
    with pytest.raises(ValueError, match="detour"):
        demonstrate(scene, variation, "blocked")
