"""A scene that drives the simulation non-finite is taken back: the previous scene and state return.

The workspace (workspace.py) keeps absurd poses out, but a finite scene inside it may still make
the integrator overflow (stiff obstacles, a step size off its stability limit). Before the engine
applies a scene it keeps a :class:`Checkpoint` (the scene, start and particle state it leaves);
after every step it checks the state is finite. If not, :func:`restore` puts the simulation back
at the checkpoint, so the last good trajectory stays published, the heartbeat can still be built
(an ``EngineStatus`` refuses an infinite energy) and the engine keeps serving, where before the
worker failed and restarted on every chunk (~200 times in 4 minutes) until a new ``load``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from shared.contract.convert import scene_from_msg
from shared.contract.fields import Array
from shared.contract.messages import SceneUpdate
from shared.engine.integrator import State
from shared.engine.model import Scene
from shared.engine.simulation import ParticleSimulation


@dataclass(frozen=True)
class Checkpoint:
    """What the simulation adapted to, and where its particles were, before a scene change.

    ``state`` is the simulation's own :class:`State` object: steps replace it, never change it
    in place, so holding it costs no copy.
    """

    scene: SceneUpdate | None  # None: the demonstrated scene
    start: Array | None  # the robot start in use, None: demonstrated
    state: State


def checkpoint(
    sim: ParticleSimulation, scene: SceneUpdate | None, start: Array | None
) -> Checkpoint:
    """The checkpoint of ``sim`` adapting to ``scene`` from ``start`` now."""
    return Checkpoint(scene, start, sim.state)


def finite(sim: ParticleSimulation) -> bool:
    """Whether the particles' poses, velocities and kinetic energy are all finite numbers."""
    s = sim.state
    if not all(bool(np.isfinite(a).all()) for a in (s.p, s.q, s.v, s.w)):
        return False
    with np.errstate(over="ignore"):  # finite velocities whose squares overflow: said below
        return bool(np.isfinite(sim.energy))


def restore(sim: ParticleSimulation, cp: Checkpoint) -> None:
    """Put ``sim`` back at ``cp``: its scene and start again, its particles where they were."""
    if cp.scene is None:
        scene = Scene() if cp.start is None else Scene(robot_start=cp.start)
    else:
        msg = (
            cp.scene
            if cp.start is cp.scene.robot_start
            else replace(cp.scene, robot_start=cp.start)
        )
        scene = scene_from_msg(msg)
    sim.set_scene(scene)
    sim.state = cp.state  # after set_scene: the next step recomputes the forces from it
