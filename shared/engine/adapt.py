"""One-call adaptation: a demonstration and a new scene in, the adapted demonstration out."""

from __future__ import annotations

from typing import Literal

from .equilibrium import solve_equilibrium
from .errors import InvalidParameters
from .model import AdaptationResult, AdaptationStats, Demonstration, Scene
from .params import EngineParams
from .simulation import ParticleSimulation

#: How to find the equilibrium: run the RK4 simulation (III-D), or solve for it directly
#: (:mod:`shared.engine.equilibrium`, linear law only).
Method = Literal["simulate", "solve"]
METHODS: tuple[Method, ...] = ("simulate", "solve")


def adapt(
    demo: Demonstration,
    scene: Scene,
    params: EngineParams | None = None,
    method: Method = "simulate",
) -> AdaptationResult:
    """Adapt ``demo`` to ``scene``: run the particle simulation to its stop criterion, or (with
    ``method="solve"``) compute the same rest state by Newton's method.

    The result's ``stats.converged`` is False when ``params.max_steps`` ran out first (simulate)
    or Newton's method did not reach a minimum within its budget (solve). For "solve",
    ``stats.iterations`` counts Newton iterations and ``stats.energy`` is 0 (the particles are at
    rest).
    """
    if method not in METHODS:
        raise InvalidParameters(f"method must be 'simulate' or 'solve', got {method!r}")
    sim = ParticleSimulation(demo, params)
    sim.set_scene(scene)
    if method == "simulate":
        sim.run()
        return sim.result()
    report = solve_equilibrium(sim)
    result = sim.result()
    stats = AdaptationStats(
        iterations=report.iterations,
        converged=report.converged,
        energy=0.0,
        residual=max(report.max_force, report.max_torque),
        seconds=report.seconds,
        min_clearance=result.stats.min_clearance,
    )
    return AdaptationResult(demonstration=result.demonstration, stats=stats)
