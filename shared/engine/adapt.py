"""One-call adaptation: a demonstration and a new scene in, the adapted demonstration out."""

from __future__ import annotations

from .model import AdaptationResult, Demonstration, Scene
from .params import EngineParams
from .simulation import ParticleSimulation


def adapt(
    demo: Demonstration, scene: Scene, params: EngineParams | None = None
) -> AdaptationResult:
    """Adapt ``demo`` to ``scene`` by running the particle simulation to its stop criterion.

    The result's ``stats.converged`` is False when ``params.max_steps`` ran out first.
    """
    sim = ParticleSimulation(demo, params)
    sim.set_scene(scene)
    sim.run()
    return sim.result()
