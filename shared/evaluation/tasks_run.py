"""Running the engine for Experiment 2: relaxation with snapshots and optional Rerun logging.

The RK4 simulation (Section III-D) is stepped here rather than through ``ParticleSimulation.run``
so that the trajectory can be copied at chosen iterations (the step-wise figures of Figs. 5 and 6)
and every ``every``-th iteration sent to an :class:`EngineLogger` (a replayable ``.rrd``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from shared.engine.adapt import Method
from shared.engine.equilibrium import solve_equilibrium
from shared.engine.model import Demonstration, Reference, Scene
from shared.engine.simulation import ParticleSimulation
from shared.recording.engine import EngineLogger

Array = NDArray[np.float64]


@dataclass
class Relaxation:
    """What one relaxation did.

    Attributes:
        iterations: RK4 steps (or Newton iterations with ``solve``) since the scene change.
        converged: the stop criterion (III-D) was met within the budget.
        seconds: wall-clock time [s].
        snapshots: iteration → positions (n, 3) [m] copied after that step (0: before any).
        min_clearance: smallest distance [m] of any sample from the surface of the ``watch``ed
            obstacle over all iterations (None when nothing was watched).
    """

    iterations: int
    converged: bool
    seconds: float
    snapshots: dict[int, Array] = field(default_factory=dict)
    min_clearance: float | None = None


def relax(
    sim: ParticleSimulation,
    scene: Scene,
    *,
    method: Method = "simulate",
    snapshots: tuple[int, ...] = (),
    logger: EngineLogger | None = None,
    every: int = 10,
    label: str = "scene change",
    watch: Reference | None = None,
) -> Relaxation:
    """Set ``scene`` on ``sim`` (online: the current state is kept) and relax to rest.

    ``method="solve"`` uses the direct Newton solver (same rest state, no intermediate states:
    ``snapshots`` and ``logger`` are then ignored). With ``simulate`` the positions after every
    iteration in ``snapshots`` are kept, every ``every``-th iteration is logged, and the clearance
    from the obstacle ``watch`` is checked after every step.
    """
    sim.set_scene(scene)
    t0 = time.perf_counter()
    if method == "solve":
        report = solve_equilibrium(sim)
        return Relaxation(report.iterations, report.converged, time.perf_counter() - t0)
    wanted = set(snapshots)
    kept: dict[int, Array] = {0: sim.state.p.copy()} if 0 in wanted else {}
    lowest = np.inf if watch is None else clearance(sim.state.p, watch)
    if logger is not None:
        logger.log_event(f"{label}: relaxing", sim.total_steps, time.time())
        logger.log_iteration(sim.total_steps, time.time(), sim, obstacles=scene.obstacles)
    for _ in range(sim.params.max_steps):
        if sim.converged:
            break
        sim.step()
        k = sim.steps_since_change
        if watch is not None:
            lowest = min(lowest, clearance(sim.state.p, watch))
        if k in wanted:
            kept[k] = sim.state.p.copy()
        if logger is not None and k % every == 0:
            logger.log_iteration(sim.total_steps, time.time(), sim, obstacles=scene.obstacles)
    seconds = time.perf_counter() - t0
    if logger is not None:
        # The last state always goes out, whatever ``every`` is: the replay ends at rest.
        logger.log_iteration(
            sim.total_steps, time.time(), sim, obstacles=scene.obstacles, heavy=True
        )
        state = "converged" if sim.converged else "step budget exhausted"
        logger.log_event(
            f"{label}: {state} after {sim.steps_since_change} iterations",
            sim.total_steps,
            time.time(),
        )
    return Relaxation(
        sim.steps_since_change,
        sim.converged,
        seconds,
        kept,
        None if watch is None else float(lowest),
    )


def in_frame(ref: Reference, positions: Array) -> Array:
    """``positions`` (n, 3) [m] expressed in the frame of ``ref``."""
    return np.asarray(Rotation.from_quat(ref.pose[3:]).inv().apply(positions - ref.pose[:3]))


def frame_errors(
    demo: Demonstration, adapted: Array, scene_ref: Reference, span: tuple[int, int]
) -> tuple[float, float]:
    """Largest position error [m] and orientation error [deg] of samples ``span`` of the adapted
    poses (n, 7) against the demonstrated ones, both in their reference's frame: zero when the
    part moved rigidly with the reference."""
    a, b = span
    demo_ref = demo.reference(scene_ref.id)
    dp = in_frame(scene_ref, adapted[a:b, :3]) - in_frame(demo_ref, demo.poses[a:b, :3])
    # Orientation relative to the reference: R_ref⁻¹ R_sample, compared between the two scenes.
    rel_new = Rotation.from_quat(scene_ref.pose[3:]).inv() * Rotation.from_quat(adapted[a:b, 3:])
    rel_demo = Rotation.from_quat(demo_ref.pose[3:]).inv() * Rotation.from_quat(demo.poses[a:b, 3:])
    angle = (rel_demo.inv() * rel_new).magnitude()
    return float(np.linalg.norm(dp, axis=1).max()), float(np.degrees(angle.max()))


def clearance(positions: Array, obstacle: Reference) -> float:
    """Smallest distance [m] from a sample to the obstacle's surface (negative: inside)."""
    d = np.linalg.norm(positions - obstacle.pose[:3], axis=1)
    return float(d.min() - obstacle.radius)


def off_plane(positions: Array) -> float:
    """Largest distance [m] of the samples from the vertical plane through the first and the
    last: 0 for a bow that goes straight (in top view) from one end to the other."""
    chord = positions[-1, :2] - positions[0, :2]
    normal = np.array([-chord[1], chord[0]]) / np.linalg.norm(chord)
    return float(np.abs((positions[:, :2] - positions[0, :2]) @ normal).max())
