"""The bending terms and the reference reach measured from the closest approach (beyond the paper):
the same model in the NumPy reference, the compiled step and the direct solver."""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from shared.engine import EngineParams, ParticleSimulation, Reference, Scene, adapt
from shared.engine.equilibrium import _Problem, solve_equilibrium
from shared.engine.examples import moved_target_scene, pick_and_place
from shared.engine.integrator import State
from shared.engine.links import build_links, demonstrated_bends
from shared.engine.model import Demonstration
from shared.engine.pose import pose_compose, quat_angle, quat_exp, quat_mul
from shared.engine.stiffness import bending_band

#: Bending on, at a gain whose RK4 reference converges in a few thousand steps at n = 40-60.
BENT = EngineParams(k_bend=1e3, psi_from="closest", psi_power=2.0, k_ref=10.0)


@cache
def _demo(n: int) -> Demonstration:
    return pick_and_place(n)


def _scenes(demo: Demonstration) -> dict[str, Scene]:
    moved = moved_target_scene(demo, 0.15, 90.0)
    refs = list(moved.references.values())
    start = demo.poses[0].copy()
    start[:3] += [0.05, -0.05, 0.03]
    start[3:] = (Rotation.from_euler("xy", [30.0, 20.0], degrees=True)
                 * Rotation.from_quat(start[3:])).as_quat()  # fmt: skip
    ball = Reference("ball", np.array([0.50, -0.15, 0.36, 0.0, 0.0, 0.0, 1.0]), 0.03)
    return {
        "moved+start": Scene.of(refs, start),
        "moved+obstacle": Scene.of(refs, demo.poses[0], obstacles=[ball]),
    }


def test_the_bends_are_the_demonstrated_second_differences_in_each_samples_frame() -> None:
    demo = _demo(20)
    bend = demonstrated_bends(demo.poses)
    p = demo.poses[:, :3]
    world = Rotation.from_quat(demo.poses[1:-1, 3:]).apply(bend[1:-1])
    np.testing.assert_allclose(world, 0.5 * (p[:-2] + p[2:]) - p[1:-1], atol=1e-15)
    assert np.all(bend[[0, -1]] == 0.0)


def test_the_bending_band_is_k_times_d2_transposed_d2() -> None:
    n, k = 7, 3.0
    d2 = np.zeros((n - 2, n))
    for c in range(1, n - 1):
        d2[c - 1, c - 1 : c + 2] = [0.5, -1.0, 0.5]
    band = bending_band(n, k)
    dense = np.diag(band[2]) + np.diag(band[1, 1:], 1) + np.diag(band[0, 2:], 2)
    dense = dense + np.triu(dense, 1).T
    np.testing.assert_allclose(dense, k * d2.T @ d2, atol=1e-15)


@pytest.mark.parametrize("method", ["solve", "simulate"])
def test_playback_stays_exact_with_bending(method: str) -> None:
    demo = _demo(60)
    params = BENT.with_(k_bend=1e5)
    out = adapt(demo, Scene.of_demonstration(demo), params, method=method)  # type: ignore[arg-type]
    assert out.stats.converged
    assert np.max(np.abs(out.demonstration.poses[:, :3] - demo.poses[:, :3])) <= 1e-12
    assert np.max(quat_angle(out.demonstration.poses[:, 3:], demo.poses[:, 3:])) <= 1e-9


def test_a_rigidly_moved_scene_moves_the_bent_trajectory_rigidly() -> None:
    """The bends turn with the particles, so a rigid motion of everything costs no energy."""
    demo = _demo(80)
    turn = Rotation.from_euler("zyx", [35.0, 10.0, -5.0], degrees=True)
    G = np.concatenate(([0.08, -0.05, 0.03], turn.as_quat()))
    refs = [Reference(r.id, pose_compose(G, r.pose), r.radius) for r in demo.references]
    scene = Scene.of(refs, pose_compose(G, demo.poses[0]))
    out = adapt(demo, scene, BENT.with_(k_bend=1e5), method="solve")
    expected = pose_compose(G, demo.poses)
    assert out.stats.converged
    assert np.max(np.linalg.norm(out.demonstration.poses[:, :3] - expected[:, :3], axis=1)) < 1e-8


@pytest.mark.parametrize("kind", ["moved+start", "moved+obstacle"])
def test_solve_finds_the_rk4_rest_state_with_bending(kind: str) -> None:
    demo = _demo(40)  # the RK4 reference's ~3,500 steps are the cost
    scene = _scenes(demo)[kind]
    sim = ParticleSimulation(demo, BENT.with_(tol=1e-8, eps=1e-16, max_steps=200_000))
    sim.set_scene(scene)
    assert sim.run(), "the RK4 reference did not converge"
    solved = ParticleSimulation(demo, BENT)
    solved.set_scene(scene)
    report = solve_equilibrium(solved)
    assert report.converged
    assert np.max(np.linalg.norm(solved.state.p - sim.state.p, axis=1)) <= 1e-4
    assert np.degrees(np.max(quat_angle(solved.state.q, sim.state.q))) <= 0.1
    # The bending really acted: without it the rest state is elsewhere.
    plain = adapt(demo, scene, BENT.with_(k_bend=0.0), method="solve").demonstration.poses
    assert np.max(np.linalg.norm(plain[:, :3] - solved.state.p, axis=1)) > 1e-3


def test_the_compiled_step_has_the_bending_forces_of_the_reference() -> None:
    demo = _demo(120)
    scene = _scenes(demo)["moved+obstacle"]
    sims = {
        k: ParticleSimulation(demo, BENT.with_(k_bend=1e5, kernel=k)) for k in ("numpy", "numba")
    }
    for sim in sims.values():
        sim.set_scene(scene)
        for _ in range(40):
            sim.step()
    ref, fst = sims["numpy"], sims["numba"]
    assert fst._fast is not None
    assert np.max(np.abs(ref.state.p - fst.state.p)) <= 1e-9
    assert np.max(np.abs(ref.state.v - fst.state.v)) <= 1e-9
    assert np.max(np.linalg.norm(ref.state.p - demo.poses[:, :3], axis=1)) > 1e-4


def test_the_position_hessian_with_bending_is_the_derivative_of_the_force() -> None:
    demo = _demo(10)
    ball = Reference(
        "ball", np.concatenate((demo.poses[3, :3] + [0.0, 0.0, 0.02], [0, 0, 0, 1])), 0.03
    )
    moved = _scenes(demo)["moved+start"]
    sim = ParticleSimulation(demo, BENT.with_(k_bend=50.0))
    sim.set_scene(Scene.of(list(moved.references.values()), moved.robot_start, [ball]))
    prob = _Problem(sim)
    rng = np.random.default_rng(5)
    q = quat_mul(quat_exp(rng.normal(0.0, 0.3, (10, 3))), sim.state.q)
    p = sim.state.p + rng.normal(0.0, 0.005, (10, 3))
    b = prob.position_rhs(q)

    def force(x: np.ndarray) -> np.ndarray:
        return b - prob.a_times(x) + prob.obstacle_force(x)

    jac = prob.obstacle_jacobian(p)
    assert jac is not None
    ab = prob.position_hessian(jac)
    band = ab.shape[0] // 2
    assert band == 8
    full = np.zeros((30, 30))
    for i in range(30):
        for j in range(max(0, i - band), min(30, i + band + 1)):
            full[i, j] = ab[band + i - j, j]
    h = 1e-6
    fd = np.zeros((30, 30))
    for k in range(30):
        d = np.zeros(30)
        d[k] = h
        fd[:, k] = -(force(p + d.reshape(10, 3)) - force(p - d.reshape(10, 3))).reshape(-1) / (
            2 * h
        )
    assert np.max(np.abs(full - fd)) < 1e-6 * np.max(np.abs(full))
    # The solver's forces are the simulation's forces, bending included.
    F_sim, _ = sim.forces(State(p=p, q=q, v=0 * p, w=0 * p))
    assert np.max(np.abs(F_sim - force(p))) < 1e-12


def test_psi_from_the_closest_approach_weighs_the_nearest_sample_one() -> None:
    demo = _demo(150)
    links = build_links(demo, None, start_link=False, psi_from="closest")
    printed = build_links(demo, None, start_link=False)
    for slot, ref in enumerate(demo.references):
        dist = np.linalg.norm(demo.poses[:, :3] - ref.pose[:3], axis=1)
        held, weights = links.reference_links(slot)
        if dist.min() >= links.d_max:
            # Never worked near it (the box): unlinked as printed.
            assert held.size == 0 and printed.reference_links(slot)[0].size == 0
            continue
        assert weights.max() == pytest.approx(1.0)
        assert held[np.argmax(weights)] == int(np.argmin(dist))
        assert held.size >= printed.reference_links(slot)[0].size


@pytest.mark.parametrize("kind", ["moved+start", "moved+obstacle"])
@pytest.mark.parametrize("k_bend", [1e3, 1e5])
def test_the_compiled_solve_has_the_bending_terms_of_the_reference(
    kind: str, k_bend: float
) -> None:
    """The compiled solve's pentadiagonal position system is the NumPy solve's, to 1e-9."""
    demo = _demo(300)
    scene = _scenes(demo)[kind]
    found = {}
    for kernel in ("numba", "numpy"):
        sim = ParticleSimulation(demo, BENT.with_(k_bend=k_bend, kernel=kernel))
        assert (sim.kernel is not None) == (kernel == "numba")
        sim.set_scene(scene)
        found[kernel] = (solve_equilibrium(sim), sim.state.p.copy(), sim.state.q.copy())
    (fast, p_fast, q_fast), (ref, p_ref, q_ref) = found["numba"], found["numpy"]
    assert fast.converged and ref.converged
    assert np.max(np.abs(p_fast - p_ref)) <= 1e-9
    assert np.max(quat_angle(q_fast, q_ref)) <= 1e-9
    plain = ParticleSimulation(demo, BENT.with_(k_bend=0.0))
    plain.set_scene(scene)
    solve_equilibrium(plain)
    assert np.max(np.linalg.norm(plain.state.p - p_fast, axis=1)) > 1e-4  # bending acted
