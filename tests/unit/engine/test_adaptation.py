"""The adaptation's defining properties (Sections II, III and IV-B of the paper)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from shared.engine import (
    EngineParams,
    InvalidParameters,
    ParticleSimulation,
    Reference,
    Scene,
    UnknownReference,
    adapt,
)
from shared.engine.equilibrium import solve_equilibrium
from shared.engine.examples import moved_target_scene, pick_and_place
from shared.engine.model import Demonstration
from shared.engine.pose import pose_compose, quat_angle, relative_pose

TIGHT = EngineParams(tol=1e-9, eps=1e-18)


@pytest.fixture(scope="module")
def demo() -> Demonstration:
    """The example task at a size that adapts in well under a second."""
    return pick_and_place(150)


def _near(demo: Demonstration, ref_id: str, radius: float) -> np.ndarray:
    ref = demo.reference(ref_id)
    return np.flatnonzero(np.linalg.norm(demo.poses[:, :3] - ref.pose[:3], axis=1) < radius)


def test_playback_reproduces_the_demonstration_exactly(demo: Demonstration) -> None:
    result = adapt(demo, Scene.of_demonstration(demo))
    out = result.demonstration.poses
    assert result.stats.converged
    assert np.max(np.abs(out[:, :3] - demo.poses[:, :3])) <= 1e-12
    assert np.max(quat_angle(out[:, 3:], demo.poses[:, 3:])) <= 1e-9


def test_rigid_motion_of_the_whole_scene_moves_the_trajectory_rigidly(
    demo: Demonstration,
) -> None:
    turn = Rotation.from_euler("zyx", [35.0, 10.0, -5.0], degrees=True)
    G = np.concatenate(([0.08, -0.05, 0.03], turn.as_quat()))
    refs = [Reference(r.id, pose_compose(G, r.pose), r.radius) for r in demo.references]
    scene = Scene.of(refs, pose_compose(G, demo.poses[0]))
    result = adapt(demo, scene, TIGHT)
    expected = pose_compose(G, demo.poses)
    out = result.demonstration.poses
    assert result.stats.converged
    assert np.max(np.linalg.norm(out[:, :3] - expected[:, :3], axis=1)) <= 1e-6
    assert np.max(quat_angle(out[:, 3:], expected[:, 3:])) <= 1e-5


def test_samples_follow_a_moved_target_and_stay_at_unmoved_references(
    demo: Demonstration,
) -> None:
    scene = moved_target_scene(demo, shift=0.15, yaw_deg=90.0)
    result = adapt(demo, scene)
    out = result.demonstration.poses
    at_target = _near(demo, "target", 0.025)
    at_tray = _near(demo, "tray", 0.025)
    assert at_target.size >= 3 and at_tray.size >= 3
    target_now = scene.references["target"].pose
    want = pose_compose(target_now, relative_pose(demo.reference("target").pose, demo.poses))
    err = np.linalg.norm(out[at_target, :3] - want[at_target, :3], axis=1)
    assert np.max(err) <= 1e-3
    assert np.degrees(np.max(quat_angle(out[at_target, 3:], want[at_target, 3:]))) <= 0.5
    assert np.max(np.linalg.norm(out[at_tray, :3] - demo.poses[at_tray, :3], axis=1)) <= 1e-3
    # The move really bent the trajectory: the target samples went 15 cm.
    moved = np.linalg.norm(out[at_target, :3] - demo.poses[at_target, :3], axis=1)
    assert np.min(moved) > 0.1


def test_the_first_sample_lies_on_a_changed_robot_start(demo: Demonstration) -> None:
    start = demo.poses[0].copy()
    start[:3] += [0.06, 0.08, -0.05]
    start[3:] = (
        Rotation.from_euler("z", 20, degrees=True) * Rotation.from_quat(start[3:])
    ).as_quat()
    out = adapt(demo, Scene.of(demo.references, start)).demonstration.poses
    assert np.linalg.norm(out[0, :3] - start[:3]) <= 1e-3
    assert np.degrees(quat_angle(out[0, 3:], start[3:])) <= 0.5


@pytest.mark.parametrize("d_start", [0.03, 0.1, None])
def test_the_start_is_linked_to_the_leading_samples_within_d_start(
    demo: Demonstration, d_start: float | None
) -> None:
    params = EngineParams(d_start=d_start)
    sim = ParticleSimulation(demo, params)
    slot = sim.links.start_slot
    assert slot is not None
    held, weights = sim.links.reference_links(slot)
    reach = sim.links.d_max if d_start is None else d_start
    dist = np.linalg.norm(demo.poses[:, :3] - demo.poses[0, :3], axis=1)
    first_outside = int(np.argmax(dist >= reach))
    assert first_outside > 1
    assert held.tolist() == list(range(first_outside))
    np.testing.assert_allclose(weights, (reach - dist[:first_outside]) / reach, rtol=0, atol=1e-15)


def test_a_moved_start_carries_only_the_samples_within_d_start_rigidly(
    demo: Demonstration,
) -> None:
    # The start moves 5 cm; samples near it move almost as far, the ones far along the
    # transfer much less: the displacement decays along the chain instead of moving d_max of
    # trajectory as one piece.
    start = demo.poses[0].copy()
    start[:3] += [0.0, 0.05, 0.0]
    scene = Scene.of(demo.references, start)
    dist = np.linalg.norm(demo.poses[:, :3] - demo.poses[0, :3], axis=1)
    moved = {}
    for d_start in (0.03, None):
        out = adapt(demo, scene, EngineParams(d_start=d_start)).demonstration.poses
        moved[d_start] = np.linalg.norm(out[:, :3] - demo.poses[:, :3], axis=1)
    near, mid = dist < 0.01, (dist > 0.05) & (dist < 0.15) & (np.arange(demo.n) < demo.n // 3)
    assert near.any() and mid.any()
    assert np.min(moved[0.03][near]) > 0.045
    assert np.mean(moved[0.03][mid]) < np.mean(moved[None][mid]) - 0.005


def test_no_converged_sample_lies_inside_an_obstacle_on_the_path(demo: Demonstration) -> None:
    on_path = demo.poses[demo.n // 5, :3] + np.array([0.01, 0.0, 0.0])
    obstacle = Reference("obstacle", np.concatenate((on_path, [0, 0, 0, 1])), 0.04)
    before = np.min(np.linalg.norm(demo.poses[:, :3] - on_path, axis=1))
    assert before < obstacle.radius  # the demonstration does pass through it
    result = adapt(demo, Scene.of(demo.references, demo.poses[0], [obstacle]))
    out = result.demonstration.poses
    assert result.stats.converged
    assert np.min(np.linalg.norm(out[:, :3] - on_path, axis=1)) > obstacle.radius
    assert result.stats.min_clearance is not None and result.stats.min_clearance > 0.0


def test_a_moved_demonstration_reference_repels_samples_it_is_not_linked_to(
    demo: Demonstration,
) -> None:
    # The box stands beside the path, linked to no sample; moved onto the approach, it becomes
    # an obstacle for every sample. The target, by contrast, never repels the samples it holds.
    # The rest state comes from the direct solver (0.2 s; the RK4 run to the same state takes
    # ~29,000 steps, 4 s): test_equilibrium holds the two equal.
    sim = ParticleSimulation(demo)
    approach = demo.poses[demo.n // 5, :3]
    box = demo.reference("box")
    assert sim.links.obstacle_candidate[:, 2].all()
    held, _ = sim.links.reference_links(0)
    assert held.size > 0 and not sim.links.obstacle_candidate[held, 0].any()
    moved = Reference("box", np.concatenate((approach, box.pose[3:])), box.radius)
    refs = [moved if r.id == "box" else r for r in demo.references]
    sim.set_scene(Scene.of(refs, demo.poses[0]))
    assert solve_equilibrium(sim).converged
    out = sim.poses()
    candidates = sim.links.obstacle_candidate[:, 2]
    gap = np.linalg.norm(out[candidates, :3] - approach, axis=1)
    assert np.min(gap) > box.radius


def test_gripper_and_extra_fields_travel_with_their_samples(demo: Demonstration) -> None:
    assert demo.gripper is not None
    extras = tuple({"phase": "grasp" if g else "free", "i": i} for i, g in enumerate(demo.gripper))
    tagged = Demonstration(demo.name, demo.times, demo.poses, demo.references, demo.gripper, extras)
    out = adapt(tagged, moved_target_scene(tagged)).demonstration
    assert out.gripper is not None and demo.gripper is not None
    assert np.array_equal(out.gripper, demo.gripper)
    assert out.extras == extras
    assert np.array_equal(out.times, demo.times)


def test_online_scene_changes_continue_from_the_current_state(demo: Demonstration) -> None:
    sim = ParticleSimulation(demo)
    sim.set_scene(moved_target_scene(demo, shift=0.10))
    for _ in range(50):
        sim.step()
    mid_flight = sim.poses()
    assert np.max(np.linalg.norm(sim.state.v, axis=1)) > 0.0
    final_scene = moved_target_scene(demo, shift=0.15)
    sim.set_scene(final_scene)
    np.testing.assert_array_equal(sim.poses(), mid_flight)  # nothing jumps
    assert not sim.converged  # E may be small, but nothing has settled yet
    assert sim.run()
    fresh = adapt(demo, final_scene)
    np.testing.assert_allclose(sim.poses()[:, :3], fresh.demonstration.poses[:, :3], atol=1e-4)


def test_the_stop_test_is_not_fooled_by_rest_right_after_a_change(demo: Demonstration) -> None:
    sim = ParticleSimulation(demo)
    sim.set_scene(moved_target_scene(demo))
    assert sim.energy == 0.0  # every particle is still at rest …
    assert not sim.converged  # … but that is not convergence
    sim.step()
    assert sim.energy > 0.0 and not sim.converged


def test_the_papers_cubic_law_pulls_the_target_samples_towards_the_target(
    demo: Demonstration,
) -> None:
    scene = moved_target_scene(demo, shift=0.15, yaw_deg=90.0)
    sim = ParticleSimulation(demo, EngineParams(law="paper"))
    sim.set_scene(scene)
    sim.run(max_steps=2000)
    at_target = _near(demo, "target", 0.025)
    want = pose_compose(
        scene.references["target"].pose, relative_pose(demo.reference("target").pose, demo.poses)
    )
    out = sim.poses()
    # Slow near its minimum (docs/algorithm.md), but from 150 mm to within 20 mm in 2000 steps.
    assert np.max(np.linalg.norm(out[at_target, :3] - want[at_target, :3], axis=1)) < 0.02
    assert np.degrees(np.max(quat_angle(out[at_target, 3:], want[at_target, 3:]))) < 5.0


def test_a_scene_reference_the_demonstration_does_not_know_is_refused(
    demo: Demonstration,
) -> None:
    sim = ParticleSimulation(demo)
    with pytest.raises(UnknownReference, match=r"'mug'.*known: box, target, tray"):
        sim.set_scene(Scene.of([Reference("mug", np.array([0.0, 0, 0, 0, 0, 0, 1]), 0.05)]))


def test_a_missing_scene_reference_keeps_its_demonstrated_pose(demo: Demonstration) -> None:
    scene = moved_target_scene(demo)
    partial = Scene({"target": scene.references["target"]}, scene.robot_start)
    sim = ParticleSimulation(demo)
    sim.set_scene(partial)
    assert set(sim.missing_references) == {"tray", "box"}
    assert sim.run()
    full = adapt(demo, scene).demonstration.poses
    np.testing.assert_allclose(sim.poses(), full, atol=1e-9)


def test_a_radius_zero_marker_does_not_loosen_the_step_an_obstacle_needs(
    demo: Demonstration,
) -> None:
    on_path = demo.poses[demo.n // 5, :3]
    obstacle = Reference("obstacle", np.concatenate((on_path, [0, 0, 0, 1])), 0.01)
    marker = Reference("marker", np.array([2.0, 2.0, 0.0, 0, 0, 0, 1]), 0.0)
    tagged = Demonstration(
        demo.name, demo.times, demo.poses, (*demo.references, marker), demo.gripper
    )
    dts = []
    for d in (demo, tagged):
        sim = ParticleSimulation(d)
        sim.set_scene(Scene.of(d.references, d.poses[0], [obstacle]))
        dts.append(sim.dt)
    assert dts[1] == pytest.approx(dts[0])


def test_a_trajectory_nothing_holds_is_refused(demo: Demonstration) -> None:
    far = Demonstration(
        demo.name,
        demo.times,
        demo.poses,
        (Reference("far", np.array([5.0, 5.0, 5.0, 0, 0, 0, 1]), 0.04),),
    )
    with pytest.raises(InvalidParameters, match="nothing holds the trajectory"):
        ParticleSimulation(far, EngineParams(start_link=False))
