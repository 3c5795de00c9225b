"""What the engine service records to Rerun, and the rule that recording never stops the engine.

:class:`EngineRecording` turns the engine's events into :class:`~shared.recording.EngineLogger`
calls (docs/recording.md):

- on load: the demonstration (static) and a ``demonstration loaded`` event;
- on every applied scene: a ``scene <seq> applied`` event, stamped with the scene's source time;
- ``simulate`` mode: every RK4 step, on the ``iteration`` timeline (``sim.total_steps``) and on
  ``source_time``, stamped when the engine computed it (the engine is the source of the
  trajectory): on the timeline the viewer opens on, shared with the robot and the camera, a
  scene change is then followed by its relaxation, step by step, and the energy falls as a curve;
- ``solve`` mode: the answer is the direct solve, published at once; the recording then replays
  the paper's relaxation towards it, off the answer's path: a second simulation starts from the
  state before the scene change and takes RK4 steps while the engine is idle, a row per step,
  and the scene's last row is the solved equilibrium itself. A new scene cuts a relaxation short
  (its equilibrium row is still logged);
- ``converged`` (or ``step budget ran out``) once per scene.

Cost. The RK4 step takes ~0.5 ms at n = 1,000 with the compiled kernel, so the logger's
defaults (heavy parts every 10th iteration, batches of 10) would slow the loop by ~50 %. Here the
per-iteration rows go out in batches of :data:`BATCH` and the heavy parts (particles, frames,
links) at most every :data:`HEAVY_PERIOD_S` of wall clock, plus after every event and at the
scene's last step, so their cost is bounded per second, not per step. Pending rows are sent
about every :data:`FLUSH_PERIOD_S` (checked after each chunk of work), so a live viewer lags by
about that, however fast the steps.

Iterations must grow over the whole run, but ``sim.total_steps`` restarts with a new
demonstration and does not move in ``solve`` mode (the solver takes no steps), so each row gets
``max(sim.total_steps, previous + 1)``. In simulate mode that *is* ``sim.total_steps``.

Any exception from rerun (a full disk, a bug) is logged once as a warning and recording stops;
the engine goes on serving: every event goes through the one
:class:`~shared.recording.guard.GuardedRecording` of the services. Every method is called under
the service's lock, so the logger, which is not thread-safe, sees one caller at a time.
"""

from __future__ import annotations

import functools
import logging
import time
from collections.abc import Callable
from pathlib import Path
from typing import ParamSpec

from shared.contract.convert import reference_from_entry
from shared.contract.messages import DemonstrationMsg, SceneUpdate
from shared.engine.model import Reference, Scene
from shared.engine.simulation import ParticleSimulation
from shared.recording import EngineLogger, Recorder
from shared.recording.guard import GuardedRecording

log = logging.getLogger("services.engine.recording")

P = ParamSpec("P")

#: The service's file in the run folder: ``<recordings>/<run-id>/engine.rrd``.
SERVICE = "engine"
#: Iterations per batch of the per-iteration rows (trajectory, energy, residual).
BATCH = 200
#: Shortest wall-clock time between two logs of the heavy parts [s].
HEAVY_PERIOD_S = 0.1
#: Longest wall-clock time rows wait in a batch while the engine works [s].
FLUSH_PERIOD_S = 0.1
#: Most RK4 steps of a relaxation recorded in ``solve`` mode (then its equilibrium row ends it).
RELAX_MAX_STEPS = 20_000


class _Relaxation:
    """A relaxation to record in ``solve`` mode: the particle state before the scene changed, the
    simulation replaying it (made when the engine is first idle), and whether the solve is done."""

    def __init__(self, sim: ParticleSimulation) -> None:
        self.p = sim.state.p.copy()  # [m]
        self.q = sim.state.q.copy()
        self.shadow: ParticleSimulation | None = None
        self.solved = False


def _guarded(method: Callable[P, None]) -> Callable[P, None]:
    """Run ``method`` through the recording's guard: only while recording works, and the first
    exception switches recording off."""

    def wrapper(*args: P.args, **kwargs: P.kwargs) -> None:
        self = args[0]
        assert isinstance(self, EngineRecording)
        self.guard.run(functools.partial(method, *args, **kwargs))

    wrapper.__doc__ = method.__doc__
    return wrapper


class EngineRecording:
    """The engine's recording in one run; a no-op without a logger (``RERUN=off``, no run id,
    or after a failure).

    Args:
        logger: the engine logger of the run's recorder, or None to record nothing.
        per_step: True in ``simulate`` mode (a row per step), False in ``solve`` mode (a row
            per converged solve).
    """

    def __init__(self, logger: EngineLogger | None, per_step: bool) -> None:
        self.logger = logger if logger is not None and logger.recorder.enabled else None
        self.guard = GuardedRecording(None if self.logger is None else self.logger.recorder, log)
        self.per_step = per_step
        self._last = -1  # the last iteration given a row
        self._scene: SceneUpdate | None = None
        self._obstacles: tuple[Reference, ...] = ()  # kept: the logger compares by identity
        self._finished = False  # converged (or exhausted) was recorded for the current scene
        self._heavy_due = True  # the next row logs the heavy parts (first row, after an event)
        self._heavy_at = -float("inf")  # time.monotonic() of the last heavy parts [s]
        self._flushed_at = time.monotonic()  # [s]
        self._relaxation: _Relaxation | None = None  # solve mode: the relaxation to record

    @classmethod
    def open(
        cls, run_id: str | None, root: Path, viewer: str | None, per_step: bool
    ) -> EngineRecording:
        """Open ``<root>/<run_id>/engine.rrd`` (and the live ``viewer``, if one listens there).

        No ``run_id`` records nothing. A recording that cannot be opened is logged as a warning
        and gives a no-op recording: the engine runs without one.
        """
        recorder = GuardedRecording.open_for(SERVICE, run_id, root, viewer, log)
        return cls(None if recorder is None else EngineLogger(recorder, batch=BATCH), per_step)

    @property
    def enabled(self) -> bool:
        """Whether anything is still being recorded."""
        return self.guard.enabled

    @property
    def recorder(self) -> Recorder | None:
        """The underlying recorder, None when not recording."""
        return self.guard.recorder

    # -- events of the engine ----------------------------------------------------------------

    @_guarded
    def demonstration_loaded(self, demo: DemonstrationMsg, sim: ParticleSimulation | None) -> None:
        """A demonstration was loaded into ``sim``: log it (static) and the event."""
        assert self.logger is not None
        if sim is None:
            return
        self.logger.log_demonstration(sim.demonstration)
        self._scene, self._obstacles, self._finished = None, (), False
        text = f"demonstration {demo.name!r} v{demo.version} loaded ({demo.times.size} samples)"
        self.logger.log_event(text, self._peek(sim), time.time())
        self._heavy_due = True

    @_guarded
    def scene_applied(self, scene: SceneUpdate | None, sim: ParticleSimulation | None) -> None:
        """The engine now adapts to ``scene``: the event, stamped with its source time."""
        assert self.logger is not None
        if scene is None or sim is None:
            return
        if self._relaxation is not None and self._relaxation.solved:
            # Cut short by this scene: the state is still the previous scene's equilibrium.
            self._row(sim, heavy=True)
        self._scene = scene
        self._obstacles = tuple(reference_from_entry(o) for o in scene.obstacles)
        self._finished = False
        self.logger.log_event(f"scene {scene.seq} applied", self._peek(sim), scene.source_time)
        self._heavy_due = True
        self._relaxation = None if self.per_step else _Relaxation(sim)

    @_guarded
    def stepped(self, sim: ParticleSimulation, last: bool = False) -> None:
        """One RK4 step was taken (``simulate`` mode: a row; ``solve`` mode: nothing); ``last``:
        the scene's work ends with it."""
        if self.per_step:
            self._row(sim, heavy=last)

    @_guarded
    def advanced(self, sim: ParticleSimulation, converged: bool, exhausted: bool) -> None:
        """A chunk of work ended: record the end of the scene once (the equilibrium row in
        ``solve`` mode, then the event)."""
        assert self.logger is not None
        if not (converged or exhausted):
            if time.monotonic() - self._flushed_at >= FLUSH_PERIOD_S:
                self._flush()
            return
        if self._finished:
            return
        self._finished = True
        if not self.per_step:
            if self._relaxation is not None:
                self._relaxation.solved = True  # rows follow while the engine is idle
            else:
                self._row(sim, heavy=True)
        seq = None if self._scene is None else self._scene.seq
        if converged:
            text = f"scene {seq} converged after {sim.steps_since_change} steps"
            self.logger.log_event(text, self._last, time.time())
        else:
            text = f"scene {seq}: step budget ran out after {sim.steps_since_change} steps"
            self.logger.log_event(text, self._last, time.time(), level="WARN")

    @property
    def relaxing(self) -> bool:
        """Whether a solved scene's relaxation is still to be recorded (``solve`` mode)."""
        return self.enabled and self._relaxation is not None and self._relaxation.solved

    @_guarded
    def relax(self, sim: ParticleSimulation, budget_s: float) -> None:
        """Record about ``budget_s`` [s] of the relaxation towards ``sim``'s solved equilibrium;
        once it has converged (or taken :data:`RELAX_MAX_STEPS`), log the equilibrium itself."""
        relaxation = self._relaxation
        if relaxation is None or not relaxation.solved:
            return
        shadow = relaxation.shadow
        if shadow is None:
            shadow = relaxation.shadow = self._shadow(sim, relaxation)
        deadline = time.perf_counter() + budget_s
        while not shadow.converged and shadow.steps_since_change < RELAX_MAX_STEPS:
            shadow.step()
            self._row(shadow, heavy=False)
            if time.perf_counter() > deadline:
                return
        assert self.logger is not None
        self._row(sim, heavy=True)  # the scene ends on the exact answer that was published
        seq = None if self._scene is None else self._scene.seq
        text = f"scene {seq}: relaxation recorded, {shadow.steps_since_change} RK4 steps"
        self.logger.log_event(text, self._last, time.time())
        log.info("%s", text)
        self._relaxation = None
        self._flush()

    def _shadow(self, sim: ParticleSimulation, relaxation: _Relaxation) -> ParticleSimulation:
        """A simulation of ``sim``'s scene at the state before the change (the paper's online
        relaxation), for the recording only."""
        start = sim.links.start_slot
        robot_start = None if start is None else sim.slot_poses[start]
        shadow = ParticleSimulation(sim.demonstration, sim.params)
        shadow.set_scene(Scene.of(sim.references, robot_start, self._obstacles))
        shadow.set_rest_state(relaxation.p, relaxation.q)
        return shadow

    @_guarded
    def flush(self) -> None:
        """Send the rows still batched (the engine is about to rest)."""
        self._flush()

    def close(self) -> None:
        """Send what is pending and close the file (at shutdown)."""
        self.guard.close()

    # -- internals ---------------------------------------------------------------------------

    def _peek(self, sim: ParticleSimulation) -> int:
        # Events sit at the newest iteration so far, so that they show beside the last row.
        return max(sim.total_steps, self._last, 0)

    def _flush(self) -> None:
        assert self.logger is not None
        self.logger.flush()
        self._flushed_at = time.monotonic()

    def _row(self, sim: ParticleSimulation, heavy: bool) -> None:
        """One row at the next iteration; ``heavy`` forces the heavy parts (the scene's last row:
        the one a replay stops at)."""
        assert self.logger is not None
        self._last = max(sim.total_steps, self._last + 1)
        source_time = time.time()  # [s] when computed: the engine is the trajectory's source
        now = time.monotonic()
        heavy = heavy or self._heavy_due or now - self._heavy_at >= HEAVY_PERIOD_S
        if heavy:
            self._heavy_due, self._heavy_at = False, now
        self.logger.log_iteration(
            self._last, source_time, sim, obstacles=self._obstacles, heavy=heavy
        )
