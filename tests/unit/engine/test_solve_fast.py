"""The compiled direct solve (shared/engine/solve_fast.py) finds the reference's equilibrium."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np
import pytest
from scenes import SOLVER_SCENES, solver_scene

from shared.engine import EngineParams, ParticleSimulation, Scene, solve_fast
from shared.engine.equilibrium import solve_equilibrium
from shared.engine.examples import pick_and_place
from shared.engine.links import SUCCESSOR, Links, build_links
from shared.engine.model import Demonstration
from shared.engine.pose import quat_angle, relative_pose


@pytest.mark.parametrize("kind", SOLVER_SCENES)
def test_compiled_and_numpy_solves_agree(kind: str) -> None:
    assert solve_fast.available()
    demo = pick_and_place(200)
    results = {}
    for kernel in ("numba", "numpy"):
        sim = ParticleSimulation(demo, EngineParams(kernel=kernel))
        assert (sim.kernel is not None) == (kernel == "numba")
        sim.set_scene(solver_scene(demo, kind))
        results[kernel] = (solve_equilibrium(sim), sim.state.p.copy(), sim.state.q.copy())
    (fast, p_fast, q_fast), (ref, p_ref, q_ref) = results["numba"], results["numpy"]
    assert fast.converged and ref.converged
    assert fast.max_force < 1e-10 and fast.max_torque < 1e-10
    assert abs(fast.iterations - ref.iterations) <= 1
    assert np.max(np.abs(p_fast - p_ref)) <= 1e-9
    assert np.max(quat_angle(q_fast, q_ref)) <= 1e-9


def test_compiled_playback_is_exact() -> None:
    demo = pick_and_place(300)
    sim = ParticleSimulation(demo)
    sim.set_scene(Scene.of_demonstration(demo))
    report = solve_equilibrium(sim)
    assert report.converged and report.iterations == 0
    assert sim.kernel is not None and solve_fast.link_reach(sim.kernel.model) == 1
    assert np.max(np.abs(sim.state.p - sim.demonstration.poses[:, :3])) <= 1e-12
    assert np.max(quat_angle(sim.state.q, sim.demonstration.poses[:, 3:])) <= 1e-12


def _with_skip_links(links: Links, poses: np.ndarray) -> Links:
    """``links`` plus successor links between samples two apart, both ways (a wider band)."""
    n = links.n
    chain = np.arange(n - 2, dtype=np.intp)
    receiver = np.concatenate((chain, chain + 2))
    source = np.concatenate((chain + 2, chain))
    return replace(
        links,
        receiver=np.concatenate((links.receiver, receiver)),
        source=np.concatenate((links.source, source)),
        offset=np.concatenate((links.offset, relative_pose(poses[source], poses[receiver]))),
        kind=np.concatenate((links.kind, np.full(receiver.size, SUCCESSOR, np.intp))),
        psi=np.concatenate((links.psi, np.ones(receiver.size))),
    )


def test_links_that_reach_further_widen_the_band(monkeypatch: pytest.MonkeyPatch) -> None:
    """Links between samples two apart: the compiled solve still finds the RK4 rest state."""
    demo = pick_and_place(60)

    def build(d: Demonstration, *args: Any) -> Links:
        return _with_skip_links(build_links(d, *args), d.poses)

    monkeypatch.setattr("shared.engine.simulation.build_links", build)
    scene = solver_scene(demo, "moved+start")
    solved = ParticleSimulation(demo)
    assert solved.kernel is not None and solve_fast.link_reach(solved.kernel.model) == 2
    solved.set_scene(scene)
    report = solve_equilibrium(solved)
    assert report.converged and report.max_force < 1e-10 and report.max_torque < 1e-10
    simulated = ParticleSimulation(demo, EngineParams(tol=1e-9, eps=1e-18, max_steps=200_000))
    simulated.set_scene(scene)
    assert simulated.run()
    assert np.max(np.abs(solved.state.p - simulated.state.p)) <= 1e-6
    assert np.max(quat_angle(solved.state.q, simulated.state.q)) <= 1e-6


@pytest.mark.parametrize("k_bend", [0.0, 1e3])
def test_a_kept_workspace_solves_as_fresh_arrays_do(k_bend: float) -> None:
    # The kernel keeps the solve's working arrays between solves (shared/engine/solve_work.py):
    # nothing a solve reads may come from before it. The kept arrays start as NaN, fresh ones
    # as zeros: a read of an unwritten entry shows either way.
    demo = pick_and_place(150)
    sim = ParticleSimulation(demo, EngineParams(k_bend=k_bend))
    assert sim.kernel is not None
    kernel = sim.kernel
    for array in kernel.solve_work():
        array.fill(np.nan)
    start_p, start_q = demo.poses[:, :3].copy(), demo.poses[:, 3:].copy()
    solutions = []
    for kind in ("moved+start", "obstacle", "moved+start"):
        sim.set_scene(solver_scene(demo, kind))
        scene = kernel.scene(sim.slot_poses, sim.obstacles)
        work = kernel.solve_work()
        kept = solve_fast.solve(kernel.model, scene, start_p, start_q, 50, 1e-10, work)
        fresh = solve_fast.solve(kernel.model, scene, start_p, start_q, 50, 1e-10)
        assert kept.rotation_ok and kept.position_ok
        for got, want in zip(kept[:4], fresh[:4], strict=True):
            assert got.tobytes() == want.tobytes()
        solutions.append(kept)
    assert kernel.solve_work() is kernel.solve_work()
    assert solutions[0].p.tobytes() == solutions[2].p.tobytes()


def test_a_workspace_of_another_size_is_refused() -> None:
    demo = pick_and_place(40)
    sim = ParticleSimulation(demo)
    assert sim.kernel is not None
    sim.set_scene(Scene.of_demonstration(demo))
    scene = sim.kernel.scene(sim.slot_poses, sim.obstacles)
    p, q = demo.poses[:, :3], demo.poses[:, 3:]
    links = sim.kernel.model.source.size
    empty = solve_fast.SolveWork.empty
    for wrong in (empty(39, 1, links), empty(40, 2, links), empty(40, 1, links - 1)):
        with pytest.raises(ValueError, match="working arrays do not fit"):
            solve_fast.solve(sim.kernel.model, scene, p, q, 50, 1e-10, wrong)
