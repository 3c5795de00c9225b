"""The direct equilibrium solve finds the rest state of the RK4 simulation (Section III-D)."""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
from scenes import SOLVER_SCENES as SCENES
from scenes import solver_scene
from scipy.spatial.transform import Rotation

from shared.engine import (
    EngineParams,
    InvalidParameters,
    ParticleSimulation,
    Reference,
    Scene,
    adapt,
)
from shared.engine.equilibrium import (
    SolveReport,
    _band_from_blocks,
    _is_positive_semidefinite,
    _Problem,
    solve_equilibrium,
)
from shared.engine.examples import pick_and_place
from shared.engine.integrator import State
from shared.engine.model import Demonstration
from shared.engine.pose import pose_compose, quat_angle, quat_exp, quat_mul

#: The RK4 reference: run until the distance to equilibrium is below 10 nm.
REFERENCE_PARAMS = EngineParams(tol=1e-8, eps=1e-16, max_steps=200_000)


@cache
def _demo(n: int) -> Demonstration:
    return pick_and_place(n)


@cache
def _rk4(n: int, kind: str) -> tuple[np.ndarray, np.ndarray]:
    """Equilibrium poses of the RK4 simulation run to a tight tolerance (cached: the slow part)."""
    demo = _demo(n)
    sim = ParticleSimulation(demo, REFERENCE_PARAMS)
    sim.set_scene(solver_scene(demo, kind))
    assert sim.run(), "the RK4 reference did not converge"
    return sim.state.p.copy(), sim.state.q.copy()


def _solved(n: int, kind: str) -> tuple[ParticleSimulation, SolveReport]:
    demo = _demo(n)
    sim = ParticleSimulation(demo)
    sim.set_scene(solver_scene(demo, kind))
    return sim, solve_equilibrium(sim)


# The larger case at n = 250: its RK4 reference takes ~0.5 s (~1.2 s at n = 400); the band is
# the same at every n, the solve's iterations do not grow with it.
@pytest.mark.parametrize(
    ("n", "kind"), [(100, "moved"), (100, "moved+start"), (100, "moved+obstacle"), (250, "moved")]
)
def test_solve_finds_the_rk4_rest_state(n: int, kind: str) -> None:
    sim, report = _solved(n, kind)
    p_ref, q_ref = _rk4(n, kind)
    assert report.converged
    assert report.iterations <= 20
    assert report.max_force < 1e-9 and report.max_torque < 1e-9
    assert np.max(np.linalg.norm(sim.state.p - p_ref, axis=1)) <= 1e-4
    assert np.degrees(np.max(quat_angle(sim.state.q, q_ref))) <= 0.1


@pytest.mark.parametrize("kind", SCENES)
def test_the_simulation_rests_where_the_solve_left_it(kind: str) -> None:
    demo = _demo(100)
    sim = ParticleSimulation(demo)
    sim.set_scene(solver_scene(demo, kind))
    # Some simulation first: the solve starts from a moving state, with cached accelerations.
    sim.run(max_steps=3)
    assert np.any(sim.state.v != 0.0)
    report = solve_equilibrium(sim)
    assert report.converged
    assert np.all(sim.state.v == 0.0) and np.all(sim.state.w == 0.0)
    p, q = sim.state.p.copy(), sim.state.q.copy()
    # Continuing online: one RK4 step from the solved state does not move it (a particle at
    # rest moves ≈ dt²/2·residual, with dt ≈ 0.34 s and residual < tol = 1e-10).
    sim.step()
    assert sim.residual < 1e-9
    assert np.max(np.abs(sim.state.p - p)) < 1e-10
    assert np.max(quat_angle(sim.state.q, q)) < 1e-10


def test_the_obstacle_is_active_at_the_solved_rest_state() -> None:
    """Else the obstacle case would only test the link solve: the ball must still push."""
    sim, _ = _solved(100, "moved+obstacle")
    centre = np.array([0.50, -0.15, 0.36])
    assert np.min(np.linalg.norm(sim.state.p - centre, axis=1)) < 2.0 * 0.03
    clearance = sim.stats().min_clearance
    assert clearance is not None and clearance > 0.0


def test_playback_returns_the_demonstration() -> None:
    demo = _demo(100)
    result = adapt(demo, Scene.of_demonstration(demo), method="solve")
    out = result.demonstration.poses
    assert result.stats.converged
    assert np.max(np.abs(out[:, :3] - demo.poses[:, :3])) <= 1e-12
    assert np.max(quat_angle(out[:, 3:], demo.poses[:, 3:])) <= 1e-12


def test_a_rigidly_moved_scene_moves_the_trajectory_rigidly() -> None:
    """The exact answer is known: every link is satisfied by the moved demonstration."""
    demo = _demo(400)
    turn = Rotation.from_euler("zyx", [35.0, 10.0, -5.0], degrees=True)
    G = np.concatenate(([0.08, -0.05, 0.03], turn.as_quat()))
    refs = [Reference(r.id, pose_compose(G, r.pose), r.radius) for r in demo.references]
    result = adapt(demo, Scene.of(refs, pose_compose(G, demo.poses[0])), method="solve")
    expected = pose_compose(G, demo.poses)
    out = result.demonstration.poses
    assert result.stats.converged
    assert result.stats.iterations <= 20
    assert np.max(np.linalg.norm(out[:, :3] - expected[:, :3], axis=1)) <= 1e-9
    assert np.max(quat_angle(out[:, 3:], expected[:, 3:])) <= 1e-9


def test_adapt_solve_reports_newton_iterations_and_no_energy() -> None:
    demo = _demo(100)
    scene = solver_scene(demo, "moved+start")
    result = adapt(demo, scene, method="solve")
    sim, report = _solved(100, "moved+start")
    assert result.stats.converged
    assert result.stats.iterations == report.iterations > 0
    assert result.stats.energy == 0.0
    assert result.stats.residual < 1e-9
    np.testing.assert_array_equal(result.demonstration.poses, sim.poses())


def test_solve_continues_online_after_a_second_scene_change() -> None:
    demo = _demo(100)
    sim = ParticleSimulation(demo)
    sim.set_scene(solver_scene(demo, "moved"))
    assert solve_equilibrium(sim).converged
    sim.set_scene(solver_scene(demo, "moved+start"))
    report = solve_equilibrium(sim)
    fresh, _ = _solved(100, "moved+start")
    assert report.converged
    assert np.max(np.linalg.norm(sim.state.p - fresh.state.p, axis=1)) <= 1e-9
    assert np.max(quat_angle(sim.state.q, fresh.state.q)) <= 1e-9


def test_a_too_small_budget_is_reported_as_not_converged() -> None:
    demo = _demo(100)
    sim = ParticleSimulation(demo)
    sim.set_scene(solver_scene(demo, "moved+obstacle"))
    report = solve_equilibrium(sim, max_iterations=1)
    assert not report.converged
    assert max(report.max_force, report.max_torque) > 1e-10


def test_the_paper_law_and_unknown_methods_are_refused() -> None:
    demo = _demo(100)
    sim = ParticleSimulation(demo, EngineParams(law="paper"))
    sim.set_scene(solver_scene(demo, "moved"))
    with pytest.raises(InvalidParameters, match="linear"):
        solve_equilibrium(sim)
    with pytest.raises(InvalidParameters, match="method"):
        adapt(demo, solver_scene(demo, "moved"), method="relax")  # type: ignore[arg-type]


def _dense(ab: np.ndarray) -> np.ndarray:
    """The full matrix of LAPACK band storage with b sub- and super-diagonals (2b + 1 rows)."""
    size, band = ab.shape[1], ab.shape[0] // 2
    full = np.zeros((size, size))
    for i in range(size):
        for j in range(max(0, i - band), min(size, i + band + 1)):
            full[i, j] = ab[band + i - j, j]
    return full


def test_newton_matrices_are_the_derivatives_of_torque_and_force() -> None:
    """Central differences of τ(exp(δ)·q) and F(p) against the assembled band matrices, away
    from equilibrium (random orientations, samples inside the obstacle's reach)."""
    demo = _demo(12)
    ball = Reference(
        "ball", np.concatenate((demo.poses[3, :3] + [0.0, 0.0, 0.02], [0, 0, 0, 1])), 0.03
    )
    moved = solver_scene(demo, "moved+start")
    sim = ParticleSimulation(demo)
    sim.set_scene(Scene.of(list(moved.references.values()), moved.robot_start, [ball]))
    prob = _Problem(sim)
    rng = np.random.default_rng(7)
    q = quat_mul(quat_exp(rng.normal(0.0, 0.4, (12, 3))), sim.state.q)
    p = sim.state.p + rng.normal(0.0, 0.005, (12, 3))
    b = prob.position_rhs(q)

    def torque(x: np.ndarray) -> np.ndarray:
        return prob.torque(prob.rotation_errors(x))

    def force(x: np.ndarray) -> np.ndarray:
        return b - prob.a_times(x) + prob.obstacle_force(x)

    jac = prob.obstacle_jacobian(p)
    assert jac is not None
    hessians = (
        _dense(prob.rotation_hessian(prob.rotation_errors(q))),
        _dense(prob.position_hessian(jac)),
    )
    h = 1e-6
    fd = np.zeros((2, 36, 36))
    for k in range(36):
        d = np.zeros(36)
        d[k] = h
        d3 = d.reshape(12, 3)
        tau_plus, tau_minus = torque(quat_mul(quat_exp(d3), q)), torque(quat_mul(quat_exp(-d3), q))
        fd[0, :, k] = -(tau_plus - tau_minus).reshape(-1) / (2 * h)
        fd[1, :, k] = -(force(p + d3) - force(p - d3)).reshape(-1) / (2 * h)
    assert np.max(np.abs(hessians[0] - fd[0])) < 1e-8
    assert np.max(np.abs(hessians[1] - fd[1])) < 1e-6 * np.max(np.abs(hessians[1]))
    # The solver's forces are the simulation's forces.
    F_sim, tau_sim = sim.forces(State(p=p, q=q, v=0 * p, w=0 * p))
    assert np.max(np.abs(F_sim - force(p))) < 1e-14
    assert np.max(np.abs(tau_sim - torque(q))) < 1e-14


def test_band_storage_and_the_minimum_test() -> None:
    """The band layout is the block-tridiagonal matrix, and a saddle (one negative curvature, as
    on an obstacle's flank) is told from a minimum."""
    rng = np.random.default_rng(3)
    n = 4
    diag = rng.normal(size=(n, 3, 3))
    upper = rng.normal(size=(n - 1, 3, 3))
    lower = rng.normal(size=(n - 1, 3, 3))
    full = np.zeros((3 * n, 3 * n))
    for i in range(n):
        full[3 * i : 3 * i + 3, 3 * i : 3 * i + 3] = diag[i]
    for i in range(n - 1):
        full[3 * i : 3 * i + 3, 3 * i + 3 : 3 * i + 6] = upper[i]
        full[3 * i + 3 : 3 * i + 6, 3 * i : 3 * i + 3] = lower[i]
    np.testing.assert_array_equal(_dense(_band_from_blocks(diag, upper, lower)), full)
    chain = np.tile(2.5 * np.eye(3), (n, 1, 1))
    link = np.tile(-np.eye(3), (n - 1, 1, 1))
    assert _is_positive_semidefinite(_band_from_blocks(chain, link, link))
    chain[2] = np.diag([2.5, -1.0, 2.5])
    assert not _is_positive_semidefinite(_band_from_blocks(chain, link, link))
