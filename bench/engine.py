"""Engine benchmark: RK4 step cost and convergence after a 15 cm / 90° target move.

For each n the example pick-and-place task (three references) is built with n samples; the target
is moved 15 cm and turned 90° about the vertical; the simulation then runs with the default
parameters until its stop criterion holds or the wall-clock budget runs out. The step cost is
measured for both kernels (``EngineParams.kernel``), interleaved so that both see the same load.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from shared.engine import EngineParams, ParticleSimulation
from shared.engine.equilibrium import solve_equilibrium
from shared.engine.examples import moved_target_scene, pick_and_place
from shared.engine.params import KERNELS

SIZES = (100, 1_000, 10_000)


def step_times(sims: dict[str, ParticleSimulation], repeats: int) -> dict[str, float]:
    """Median wall time [s] of one RK4 step of each simulation, over ``repeats`` steps taken in
    turn (after one untimed step each: the first step after a scene change does more work)."""
    times: dict[str, list[float]] = {name: [] for name in sims}
    for sim in sims.values():
        sim.step()
    for _ in range(repeats):
        for name, sim in sims.items():
            t0 = time.perf_counter()
            sim.step()
            times[name].append(time.perf_counter() - t0)
    return {name: float(np.median(t)) for name, t in times.items()}


def converge(n: int, budget_s: float) -> dict[str, Any]:
    """Steps and seconds to converge for ``n`` samples, within ``budget_s`` seconds."""
    demo = pick_and_place(n)
    scene = moved_target_scene(demo)
    timing: dict[str, ParticleSimulation] = {
        k: ParticleSimulation(demo, EngineParams(kernel=k)) for k in KERNELS
    }
    for t in timing.values():
        t.set_scene(scene)
    per_step = step_times(timing, repeats=100 if n <= 1_000 else 10)
    sim = ParticleSimulation(demo, EngineParams())
    sim.set_scene(scene)
    t0 = time.perf_counter()
    while not sim.converged and time.perf_counter() - t0 < budget_s:
        sim.run(max_steps=100)
    seconds = time.perf_counter() - t0
    return {
        "n": sim.demonstration.n,
        "rk4_step_us_numpy": per_step["numpy"] * 1e6,
        "rk4_step_us_numba": per_step["numba"] * 1e6,
        "converged": sim.converged,
        "steps": sim.steps_since_change,
        "seconds": seconds,
        "distance_to_equilibrium": sim.distance_to_equilibrium,
        "damping": sim.damping,
        "dt": sim.dt,
    }


def run(budget_s: float = 120.0) -> list[dict[str, Any]]:
    """One row per size in :data:`SIZES`."""
    return [converge(n, budget_s) for n in SIZES]


def solve(n: int, repeats: int = 5) -> dict[str, Any]:
    """The direct solver on the same move: median seconds over ``repeats`` fresh solves, and its
    distance from a long RK4 run where that is affordable (n ≤ 1,000)."""
    demo = pick_and_place(n)
    scene = moved_target_scene(demo)
    times, report = [], None
    for _ in range(repeats):
        sim = ParticleSimulation(demo, EngineParams())
        sim.set_scene(scene)
        t0 = time.perf_counter()
        report = solve_equilibrium(sim)
        times.append(time.perf_counter() - t0)
    assert report is not None
    return {
        "n": sim.demonstration.n,
        "solve_ms": float(np.median(times)) * 1e3,
        "iterations": report.iterations,
        "converged": report.converged,
        "max_force": report.max_force,
        "max_torque": report.max_torque,
    }


def run_solve() -> list[dict[str, Any]]:
    """One row per size in :data:`SIZES`."""
    return [solve(n) for n in SIZES]
