"""The engine's logic, without Zenoh: a loaded demonstration, the current scene, the simulation.

The adapter (service.py) feeds it bytes and asks it for messages; everything it refuses is
counted by kind in :attr:`EngineCore.errors` (and so in every ``EngineStatus``) instead of being
raised, because one bad message on the network must never stop the engine:

- ``decode``: a scene payload that is not a valid ``SceneUpdate``;
- ``no_demonstration``: a scene arrived before any demonstration was loaded;
- ``unknown_reference``: a scene names a reference the demonstration does not know (refused,
  the previous scene stays);
- ``invalid_scene``: the engine cannot apply the scene for another reason;
- ``missing_reference``: a scene lacks some of the demonstration's references (applied; those
  keep their demonstrated poses);
- ``bad_request``, ``unknown_demo``, ``invalid_demo``, ``demostore``: refused ``load`` requests,
  counted by the adapter through :meth:`EngineCore.count`.

Modes: ``simulate`` steps the RK4 simulation (III-D) a little at a time, online; ``solve`` jumps
to the equilibrium with Newton's method after each scene change (linear law only), then rests.
"""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Literal

from shared.contract.codec import DecodeError, decode
from shared.contract.convert import demonstration_from_msg, reference_to_entry, scene_from_msg
from shared.contract.messages import AdaptedTrajectory, DemonstrationMsg, EngineStatus, SceneUpdate
from shared.engine.equilibrium import solve_equilibrium
from shared.engine.errors import EngineError, InvalidParameters, UnknownReference
from shared.engine.params import EngineParams
from shared.engine.simulation import ParticleSimulation

Mode = Literal["simulate", "solve"]
MODES: tuple[Mode, ...] = ("simulate", "solve")


@dataclass(frozen=True)
class SceneOutcome:
    """What became of one scene payload: applied or not, and what to tell the operator."""

    applied: bool
    seq: int | None = None
    warning: str | None = None  # applied, but something is odd (missing references)
    error: str | None = None  # refused; the previous scene stays


@dataclass
class _Loaded:
    """A loaded demonstration and the scene the simulation adapts it to."""

    msg: DemonstrationMsg
    sim: ParticleSimulation
    scene: SceneUpdate | None = None  # the last applied update, None: the demonstrated scene
    solve_pending: bool = False
    exhausted: bool = False  # max_steps ran out before convergence
    loaded_at: float = field(default_factory=time.time)


class EngineCore:
    """One demonstration adapted online to the newest scene; not thread-safe (lock around it)."""

    def __init__(self, params: EngineParams | None = None, mode: Mode = "simulate") -> None:
        self.params = params or EngineParams()
        if mode not in MODES:
            raise InvalidParameters(f"mode must be one of {', '.join(MODES)}, got {mode!r}")
        if mode == "solve" and self.params.law != "linear":
            raise InvalidParameters("mode 'solve' needs law 'linear'; use 'simulate'")
        self.mode = mode
        self.errors: Counter[str] = Counter()
        self.scenes_received = 0
        self.scenes_applied = 0
        self.revision = 0  # bumped on every change a subscriber should hear about
        self._loaded: _Loaded | None = None

    # -- inputs ------------------------------------------------------------------------------

    def count(self, kind: str) -> None:
        """Count one refused input of ``kind`` (see the module docstring)."""
        self.errors[kind] += 1
        self.revision += 1

    def load(self, demo: DemonstrationMsg) -> None:
        """Adapt ``demo`` from now on, starting from its demonstrated scene.

        Raises :class:`~shared.engine.errors.EngineError` (e.g. fewer than 2 samples); the
        previous demonstration then stays loaded.
        """
        sim = ParticleSimulation(demonstration_from_msg(demo), self.params)
        self._loaded = _Loaded(demo, sim)
        self.revision += 1

    def handle_scene(self, payload: bytes, skipped: int = 0) -> SceneOutcome:
        """Decode and apply a scene update; the simulation continues from its current state.

        ``skipped`` counts the older updates this one superseded before the engine got to them
        (latest wins); they count as received, never as applied.
        """
        self.scenes_received += 1 + skipped
        try:
            msg = decode(payload, SceneUpdate)
        except DecodeError as exc:
            return self._refuse("decode", str(exc))
        loaded = self._loaded
        if loaded is None:
            return self._refuse("no_demonstration", "no demonstration loaded; scene ignored")
        try:
            loaded.sim.set_scene(scene_from_msg(msg))
        except UnknownReference as exc:
            return self._refuse("unknown_reference", f"scene {msg.seq}: {exc}")
        except EngineError as exc:
            return self._refuse("invalid_scene", f"scene {msg.seq}: {exc}")
        loaded.scene = msg
        loaded.solve_pending = self.mode == "solve"
        loaded.exhausted = False
        self.scenes_applied += 1
        self.revision += 1
        missing = loaded.sim.missing_references
        if missing:
            self.errors["missing_reference"] += 1
            return SceneOutcome(
                True,
                msg.seq,
                warning=f"scene {msg.seq}: no {', '.join(map(repr, missing))}; "
                "keeping the demonstrated poses",
            )
        return SceneOutcome(True, msg.seq)

    def _refuse(self, kind: str, message: str) -> SceneOutcome:
        self.count(kind)
        return SceneOutcome(False, error=message)

    # -- work --------------------------------------------------------------------------------

    @property
    def needs_work(self) -> bool:
        """Whether :meth:`advance` would do anything (a scene applied and not converged yet)."""
        lo = self._loaded
        return lo is not None and lo.scene is not None and not lo.exhausted and not self.converged

    @property
    def converged(self) -> bool:
        """Whether the simulation rests in the current scene."""
        return self._loaded is not None and self._loaded.sim.converged

    def advance(
        self, budget_s: float, on_step: Callable[[ParticleSimulation, bool], None] | None = None
    ) -> int:
        """Work towards the equilibrium for about ``budget_s`` [s] of CPU; return the steps taken.

        Always takes at least one step when there is work, so progress never stalls on a slow
        machine. Stops early at convergence or when ``params.max_steps`` ran out. ``on_step(sim,
        last)`` is called after every RK4 step (the recording: one row per iteration), ``last``
        True when the scene's work ends with it (converged or out of steps); the direct solve of
        ``solve`` mode is not a step.
        """
        lo = self._loaded
        if lo is None or not self.needs_work:
            return 0
        if lo.solve_pending:
            lo.solve_pending = False
            solve_equilibrium(lo.sim)  # not converged: the simulation below continues from it
        deadline = time.perf_counter() + budget_s
        steps = 0
        # converged is evaluated once per step: it recomputes the kinetic energy each time.
        converged = lo.sim.converged
        while not converged:
            lo.sim.step()
            steps += 1
            converged = lo.sim.converged
            lo.exhausted = not converged and lo.sim.steps_since_change >= self.params.max_steps
            if on_step is not None:
                on_step(lo.sim, converged or lo.exhausted)
            if lo.exhausted or time.perf_counter() >= deadline:
                break
        self.revision += 1
        return steps

    # -- outputs -----------------------------------------------------------------------------

    @property
    def simulation(self) -> ParticleSimulation | None:
        """The simulation of the loaded demonstration (for the recording), or None."""
        return None if self._loaded is None else self._loaded.sim

    @property
    def scene(self) -> SceneUpdate | None:
        """The last applied scene update, None before any (or when idle)."""
        return None if self._loaded is None else self._loaded.scene

    @property
    def demo_name(self) -> str | None:
        """Name of the loaded demonstration, or None."""
        return None if self._loaded is None else self._loaded.msg.name

    @property
    def exhausted(self) -> bool:
        """Whether the step budget ran out before convergence in the current scene."""
        return self._loaded is not None and self._loaded.exhausted

    def state(self) -> str:
        """``idle``, ``ready``, ``adapting`` or ``converged`` (EngineStatus.STATES)."""
        if self._loaded is None:
            return "idle"
        if self._loaded.scene is None:
            return "ready"
        return "converged" if self.converged else "adapting"

    def status(self, now: float) -> EngineStatus:
        """The heartbeat at Unix time ``now`` [s]."""
        lo = self._loaded
        return EngineStatus(
            state=self.state(),
            iteration=0 if lo is None else lo.sim.steps_since_change,
            energy=0.0 if lo is None else lo.sim.energy,
            converged=self.converged,
            source_time=now,
            demo_name=self.demo_name,
            errors=dict(self.errors),
            scene_seq=None if lo is None or lo.scene is None else lo.scene.seq,
            scenes_received=self.scenes_received,
            scenes_applied=self.scenes_applied,
        )

    def trajectory(self, now: float) -> AdaptedTrajectory | None:
        """The current adapted trajectory, published at ``now`` [s]; None before any scene."""
        lo = self._loaded
        if lo is None or lo.scene is None:
            return None
        sim = lo.sim
        residual = sim.residual
        return AdaptedTrajectory(
            demo_name=lo.msg.name,
            times=sim.demonstration.times,
            poses=sim.poses(),
            iteration=sim.steps_since_change,
            energy=sim.energy,
            residual=residual if residual < float("inf") else 0.0,
            converged=sim.converged,
            scene_seq=lo.scene.seq,
            source_time=lo.scene.source_time,
            publish_time=now,
            gripper=sim.demonstration.gripper,
        )

    def current_scene(self) -> SceneUpdate | None:
        """The scene adapted to now, with every reference of the demonstration (missing ones at
        their demonstrated poses); seq 0 for the demonstrated scene. None when idle."""
        lo = self._loaded
        if lo is None:
            return None
        refs = tuple(reference_to_entry(r) for r in lo.sim.references)
        if lo.scene is None:
            return SceneUpdate(references=refs, source_time=lo.loaded_at, seq=0)
        return replace(lo.scene, references=refs)
