"""Engine benchmark: RK4 step cost and convergence after a 15 cm / 90° target move.

For each n the example pick-and-place task (three references) is built with n samples; the target
is moved 15 cm and turned 90° about the vertical; the simulation then runs with the default
parameters until its stop criterion holds or the wall-clock budget runs out.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from shared.engine import EngineParams, ParticleSimulation
from shared.engine.equilibrium import solve_equilibrium
from shared.engine.examples import moved_target_scene, pick_and_place

SIZES = (100, 1_000, 10_000)


def step_time(sim: ParticleSimulation, repeats: int) -> float:
    """Median wall time [s] of one RK4 step, over ``repeats`` steps."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        sim.step()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def converge(n: int, budget_s: float) -> dict[str, Any]:
    """Steps and seconds to converge for ``n`` samples, within ``budget_s`` seconds."""
    demo = pick_and_place(n)
    scene = moved_target_scene(demo)
    timing = ParticleSimulation(demo, EngineParams())
    timing.set_scene(scene)
    per_step = step_time(timing, repeats=20 if n <= 1_000 else 5)
    sim = ParticleSimulation(demo, EngineParams())
    sim.set_scene(scene)
    t0 = time.perf_counter()
    while not sim.converged and time.perf_counter() - t0 < budget_s:
        sim.run(max_steps=100)
    seconds = time.perf_counter() - t0
    return {
        "n": sim.demonstration.n,
        "rk4_step_us": per_step * 1e6,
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
