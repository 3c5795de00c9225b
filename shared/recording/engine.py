"""What the adaptation engine records: trajectories, particles, frames, links, energy, events.

Cost (docs/recording.md, ``python -m shared.recording.overhead``): every iteration records only
what a replay needs step by step, the adapted trajectory and the two scalars, batched into columns
(:mod:`shared.recording.batch`); the heavy parts (particles, orientation frames, link segments)
go out every ``heavy_every``-th iteration, and references only when they change.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import rerun as rr
from numpy.typing import NDArray

from shared.engine import Demonstration, ParticleSimulation, Reference
from shared.engine.links import REFERENCE
from shared.engine.pose import quat_rotate

from . import paths
from .batch import ColumnBatch, scalar_columns, strip_columns
from .recorder import Recorder

F32 = NDArray[np.float32]

GREEN = (40, 180, 60)  # demonstration
RED = (220, 40, 40)  # adapted trajectory
BLUE = (60, 120, 230)  # reference links
ORANGE = (250, 150, 30)  # active obstacle links
GREY = (160, 160, 160)  # reference bounding spheres
AXIS_COLORS = np.array([(230, 40, 40), (40, 200, 40), (40, 80, 230)], dtype=np.uint8)  # x y z


class EngineLogger:
    """Logs a :class:`ParticleSimulation` to a :class:`Recorder`, iteration by iteration.

    The adapted trajectory, energy and residual are sent in batches of ``batch`` iterations
    (:mod:`shared.recording.batch`); :meth:`flush` sends what is pending, and so do
    :meth:`log_event` and closing the recorder.

    Args:
        recorder: where to log; with a disabled recorder every method returns at once.
        heavy_every: log particles, frames and links every this many iterations (≥ 1).
        batch: iterations per batch of the per-iteration rows (1: no batching).
        max_frames: at most this many orientation frames along the trajectory.
        axis_length: length of the drawn tool axes [m].
        particle_radius: drawn radius of a particle [m].
    """

    def __init__(
        self,
        recorder: Recorder,
        *,
        heavy_every: int = 10,
        batch: int = 10,
        max_frames: int = 16,
        axis_length: float = 0.03,
        particle_radius: float = 0.002,
    ) -> None:
        if heavy_every < 1 or max_frames < 1:
            raise ValueError("heavy_every and max_frames must be ≥ 1")
        self.recorder = recorder
        self.heavy_every = heavy_every
        self.max_frames = max_frames
        self.axis_length = axis_length
        self.particle_radius = particle_radius
        self._adapted = ColumnBatch(recorder, paths.ENGINE_ADAPTED, strip_columns, batch)
        self._energy = ColumnBatch(recorder, paths.ENGINE_ENERGY, scalar_columns, batch)
        self._residual = ColumnBatch(recorder, paths.ENGINE_RESIDUAL, scalar_columns, batch)
        self._logged_refs: dict[str, Reference] = {}
        self._heavy_done = False
        if recorder.enabled:
            recorder.before_close(self.flush)
            # Colours once, static: converting them costs as much as the strip itself.
            for path, colour in (
                (paths.ENGINE_REFERENCE_LINKS, BLUE),
                (paths.ENGINE_OBSTACLE_LINKS, ORANGE),
            ):
                recorder.log(path, rr.LineStrips3D.from_fields(colors=[colour]), static=True)
            recorder.log(
                paths.ENGINE_ADAPTED,
                rr.LineStrips3D.from_fields(colors=[RED], labels=["adapted"], show_labels=True),
                static=True,
            )
            recorder.log(
                paths.ENGINE_PARTICLES,
                rr.Points3D.from_fields(colors=[RED], radii=[particle_radius]),
                static=True,
            )

    def log_demonstration(self, demo: Demonstration) -> None:
        """The demonstrated trajectory as a static green line strip, labelled at its first
        sample: a strip's own label sits at the middle of its extent, where the adapted
        trajectory's does when the two paths are alike, and the two labels covered each other."""
        if not self.recorder.enabled:
            return
        positions = demo.poses[:, :3].astype(np.float32)
        self.recorder.log(
            paths.ENGINE_DEMONSTRATION, rr.LineStrips3D([positions], colors=[GREEN]), static=True
        )
        self.recorder.log(
            paths.ENGINE_DEMONSTRATION_LABEL,
            rr.Points3D(
                positions[:1],
                colors=[GREEN],
                radii=[0.004],
                labels=["demonstration"],
                show_labels=True,
            ),
            static=True,
        )

    def log_iteration(
        self,
        iteration: int,
        source_time: float,
        sim: ParticleSimulation,
        *,
        obstacles: Sequence[Reference] = (),
        heavy: bool | None = None,
    ) -> None:
        """Log the state of ``sim`` after step ``iteration``, stamped ``source_time`` [s, epoch].

        ``iteration`` should grow over the whole run (``sim.total_steps``), not restart at a
        scene change, or rows of different adaptations land on the same timeline position.
        ``obstacles`` are the scene's extra obstacles (the simulation does not expose them).
        ``heavy`` forces (True) or suppresses (False) the heavy parts; by default they go out on
        the first call, after an event, and every ``heavy_every``-th iteration.
        """
        if not self.recorder.enabled:
            return
        # astype copies: the batch keeps the array while the simulation moves on.
        self._adapted.add(iteration, source_time, sim.state.p.astype(np.float32))
        self._energy.add(iteration, source_time, np.array([sim.energy]))
        if np.isfinite(sim.residual):  # inf before the first step after a scene change
            self._residual.add(iteration, source_time, np.array([sim.residual]))
        if heavy is None:
            heavy = not self._heavy_done or iteration % self.heavy_every == 0
        changed = self._changed_references(sim.references, obstacles)
        if heavy or changed:
            self.recorder.set_time(iteration=iteration, source_time=source_time)
            self._log_references(changed)
        if heavy:
            self._heavy_done = True
            self._log_heavy(sim, obstacles)

    def flush(self) -> None:
        """Send the batched rows now (before reading the file, or at a pause of the engine)."""
        for batch in (self._adapted, self._energy, self._residual):
            batch.flush()

    def log_event(self, text: str, iteration: int, source_time: float, level: str = "INFO") -> None:
        """An adaptation event (scene change, converged, …) on the event log.

        Pending rows are sent first, and the next :meth:`log_iteration` logs the heavy parts
        too, so that the state around the event is complete in the recording.
        """
        if not self.recorder.enabled:
            return
        self.flush()
        self._heavy_done = False
        self.recorder.set_time(iteration=iteration, source_time=source_time)
        self.recorder.log(paths.ENGINE_EVENTS, rr.TextLog(text, level=level))

    # -- parts ------------------------------------------------------------------------------

    def _changed_references(
        self, refs: Sequence[Reference], obstacles: Sequence[Reference]
    ) -> list[tuple[str, Reference]]:
        """References and obstacles not yet logged as they are now.

        Identity suffices: the engine keeps a scene's (frozen) Reference objects until the next
        scene, so a new object is a new scene, and the check costs nothing per iteration.
        """
        entries = [(paths.reference(r.id), r) for r in refs]
        entries += [(paths.obstacle(o.id), o) for o in obstacles]
        return [(p, r) for p, r in entries if self._logged_refs.get(p) is not r]

    def _log_references(self, changed: list[tuple[str, Reference]]) -> None:
        for path, ref in changed:
            self._logged_refs[path] = ref
            # The entity's transform is the reference pose: the sphere sits at its origin and
            # the axes show the orientation that the re-projected links depend on.
            self.recorder.log(
                path,
                rr.Transform3D(
                    translation=ref.pose[:3], quaternion=rr.Quaternion(xyzw=ref.pose[3:])
                ),
                rr.TransformAxes3D(axis_length=2.0 * self.axis_length),
                rr.Ellipsoids3D(half_sizes=[[ref.radius] * 3], colors=[GREY]),
            )

    def _log_heavy(self, sim: ParticleSimulation, obstacles: Sequence[Reference]) -> None:
        p = sim.state.p
        rec = self.recorder
        rec.log(paths.ENGINE_PARTICLES, rr.Points3D(p.astype(np.float32)))
        origins, vectors = self.frame_arrows(sim)
        rec.log(
            paths.ENGINE_FRAMES,
            rr.Arrows3D(
                origins=origins,
                vectors=vectors,
                colors=np.tile(AXIS_COLORS, (origins.shape[0] // 3, 1)),
            ),
        )
        rec.log(paths.ENGINE_REFERENCE_LINKS, rr.LineStrips3D(reference_segments(sim)))
        rec.log(paths.ENGINE_OBSTACLE_LINKS, rr.LineStrips3D(obstacle_segments(sim, obstacles)))

    def frame_arrows(self, sim: ParticleSimulation) -> tuple[F32, F32]:
        """Origins and vectors (3m, 3) of the x, y, z tool axes at every k-th sample [m]."""
        n = sim.state.p.shape[0]
        stride = max(1, -(-n // self.max_frames))  # ceil: at most max_frames frames
        idx = np.arange(0, n, stride)
        p, q = sim.state.p[idx], sim.state.q[idx]
        axes = [quat_rotate(q, np.broadcast_to(e, p.shape)) for e in np.eye(3)]
        vectors = np.stack(axes, axis=1).reshape(-1, 3) * self.axis_length
        origins = np.repeat(p, 3, axis=0)
        return origins.astype(np.float32), vectors.astype(np.float32)


def reference_segments(sim: ParticleSimulation) -> F32:
    """(L, 2, 3) segments from each sample to the reference it is linked to [m].

    Links to the robot start pose are left out: its pose is not a reference of the scene.
    """
    links = sim.links
    refs = sim.references
    slot = links.source - links.n
    mask = (links.kind == REFERENCE) & (slot < len(refs))
    if not mask.any():
        return np.zeros((0, 2, 3), dtype=np.float32)
    centres = np.array([r.pose[:3] for r in refs])
    starts = sim.state.p[links.receiver[mask]]
    return np.stack((starts, centres[slot[mask]]), axis=1).astype(np.float32)


def obstacle_segments(sim: ParticleSimulation, obstacles: Sequence[Reference] = ()) -> F32:
    """(K, 2, 3) segments from each sample to the obstacles that push it right now [m].

    The same rule as the engine (III-B, III-C): a demonstration reference acts on the samples it
    may act on (``links.obstacle_candidate``), an extra obstacle on every sample, while closer
    than twice the bounding radius.
    """
    refs = list(sim.references) + list(obstacles)
    if not refs:
        return np.zeros((0, 2, 3), dtype=np.float32)
    p = sim.state.p
    centres = np.array([r.pose[:3] for r in refs])
    radii = np.array([r.radius for r in refs])
    candidate = np.concatenate(
        (sim.links.obstacle_candidate, np.ones((p.shape[0], len(obstacles)), dtype=bool)), axis=1
    )
    d2 = np.sum((p[:, None, :] - centres[None, :, :]) ** 2, axis=-1)
    sample, obstacle = np.nonzero(candidate & (d2 < (2.0 * radii) ** 2))
    return np.stack((p[sample], centres[obstacle]), axis=1).astype(np.float32)
