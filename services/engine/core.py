"""The engine's logic, without Zenoh: a loaded demonstration, the current scene, the simulation.

The adapter (service.py) feeds it bytes and asks it for messages; everything it refuses is
counted by kind in :attr:`EngineCore.errors` (and so in every ``EngineStatus``) instead of being
raised, because one bad message on the network must never stop the engine:

- ``decode``: a scene payload that is not a valid ``SceneUpdate``;
- ``no_demonstration``: a scene arrived before any demonstration was loaded;
- ``invalid_scene``: the engine cannot apply the scene for another reason;
- ``missing_reference``: a scene lacks some of the demonstration's references (applied; those
  keep their demonstrated poses);
- ``robot_state``: a ``robot/state`` payload that is not a valid ``RobotState`` (ignored);
- ``bad_request``, ``unknown_demo``, ``invalid_demo``, ``demostore``: refused ``load`` requests,
  counted by the adapter through :meth:`EngineCore.count`.

The robot start. A scene with ``robot_start`` is adapted from that pose. A scene without one is
adapted from the robot's newest tool pose (``robot/state``, :meth:`EngineCore.handle_robot_state`)
while the arm is at rest; while it moves, the start in use stays, because a pose in the middle of
the trajectory being executed is no start to re-plan from. When the resting arm stands more than
:data:`START_TOLERANCE_M` or :data:`START_TOLERANCE_RAD` from the start in use (it finished a
motion, or was guided), the current scene is applied again from the new pose. Without any robot
state the demonstrated start is kept, as before there was a robot.

Objects the demonstration does not know. A scene reference whose id is not one of the loaded
demonstration's is an *obstacle* (III-B: "every reference in the scene which was not linked to
the particle due to the demonstration"): it joins the scene's ``obstacles``, repels the
trajectory, travels with the trajectory to the robot, and the scene is applied with a note
saying so. So a camera that sees a marked box the task never used makes the task avoid it.

Modes: ``simulate`` steps the RK4 simulation (III-D) a little at a time, online; ``solve`` jumps
to the equilibrium with Newton's method after each scene change (linear law only), then rests.
"""

from __future__ import annotations

import logging
import math
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np

from shared.contract.codec import DecodeError, M, decode
from shared.contract.convert import demonstration_from_msg, reference_to_entry, scene_from_msg
from shared.contract.fields import Array
from shared.contract.lineage import LineageStamper
from shared.contract.messages import (
    AdaptedTrajectory,
    DemonstrationMsg,
    EngineStatus,
    ReferenceState,
    RobotState,
    SceneUpdate,
)
from shared.engine.equilibrium import SolveReport, solve_equilibrium
from shared.engine.errors import EngineError, InvalidDemonstration, InvalidParameters
from shared.engine.params import EngineParams
from shared.engine.pose import quat_angle
from shared.engine.simulation import ParticleSimulation

from .divergence import Checkpoint, checkpoint, finite, restore
from .references import Span, linked_spans, reference_states
from .workspace import Workspace

log = logging.getLogger("services.engine")

Mode = Literal["simulate", "solve"]
MODES: tuple[Mode, ...] = ("simulate", "solve")

#: A resting arm farther than this from the start in use moves the start (the trajectory
#: re-adapts); closer, IK accuracy and measurement noise would restart the adaptation for nothing.
START_TOLERANCE_M = 1e-3  # [m]
START_TOLERANCE_RAD = math.radians(0.5)  # [rad]


@dataclass(frozen=True)
class SceneOutcome:
    """What became of one scene payload: applied or not, and what to tell the operator."""

    applied: bool
    seq: int | None = None
    warning: str | None = None  # applied, but something is odd (missing references)
    error: str | None = None  # refused; the previous scene stays
    kind: str | None = None  # the refusal's kind, as counted in ``errors``
    note: str | None = None  # applied, and worth a line in the log (objects taken as obstacles)


@dataclass
class _Loaded:
    """A loaded demonstration and the scene the simulation adapts it to."""

    msg: DemonstrationMsg
    sim: ParticleSimulation
    scene: SceneUpdate | None = None  # the last applied update, None: the demonstrated scene
    start: Array | None = None  # the robot start in use (scene's or robot's), None: demonstrated
    solve_pending: bool = False
    solved: SolveReport | None = None  # the direct solve of ``scene`` (solve mode), None: none
    exhausted: bool = False  # max_steps ran out before convergence
    loaded_at: float = field(default_factory=time.time)
    spans: dict[str, Span] = field(default_factory=dict)  # the references it rests on
    refused: SceneUpdate | None = None  # the newest scene refused since ``scene`` (stale)
    # [s] ``scene`` is a previous process's, applied again on resuming (its source time): its
    # references are stale until a fresh scene is applied. None: confirmed.
    unconfirmed: float | None = None
    checkpoint: Checkpoint | None = None  # before ``scene``: where a divergence goes back to

    @property
    def reference_ids(self) -> frozenset[str]:
        """The ids of the demonstration's references."""
        return frozenset(r.id for r in self.msg.references)


class EngineCore:
    """One demonstration adapted online to the newest scene; not thread-safe (lock around it)."""

    def __init__(
        self,
        params: EngineParams | None = None,
        mode: Mode = "simulate",
        workspace: Workspace | None = None,
    ) -> None:
        self.params = params or EngineParams()
        self.workspace = workspace or Workspace()  # every pose adapted to lies in it
        if mode not in MODES:
            raise InvalidParameters(f"mode must be one of {', '.join(MODES)}, got {mode!r}")
        if mode == "solve" and self.params.law != "linear":
            raise InvalidParameters("mode 'solve' needs law 'linear'; use 'simulate'")
        self.mode = mode
        self.errors: Counter[str] = Counter()
        self.scenes_received = 0
        self.scenes_applied = 0
        self.revision = 0  # bumped on every change a subscriber should hear about
        self.restarts = 0  # scenes applied again because the resting arm moved the start
        self._loaded: _Loaded | None = None
        self._early: SceneUpdate | None = None  # the newest scene that came before any load
        # Only the newest robot measurement matters (latest wins): its tool pose and motion.
        self._robot_pose: Array | None = None
        self._robot_moving = False
        # Every trajectory names this engine session, its number and its converged parent, so
        # the robot joins a running motion only to trajectories of the same lineage.
        self.lineage = LineageStamper()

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
        ws = self.workspace
        outside = ws.path_violation(f"demonstration {demo.name!r}", demo.poses)
        outside = outside or ws.objects_violation(demo.references, "reference")
        if outside is not None:
            raise InvalidDemonstration(outside)
        sim = ParticleSimulation(demonstration_from_msg(demo), self.params)
        if self.mode == "solve" and sim.kernel is not None:
            sim.kernel.solve_work()  # made now, not on the first scene's way to its answer
        self._loaded = _Loaded(demo, sim, spans=linked_spans(sim))
        self.revision += 1

    def handle_scene(self, payload: bytes, skipped: int = 0) -> SceneOutcome:
        """Decode and apply a scene update (:meth:`apply_scene` of :func:`decode_or_error`)."""
        return self.apply_scene(decode_or_error(payload, SceneUpdate), skipped)

    def apply_scene(self, msg: SceneUpdate | DecodeError, skipped: int = 0) -> SceneOutcome:
        """Apply a decoded scene update (or count its decode error); the simulation continues
        from its current state. The service decodes on its worker, off the lock.

        ``skipped`` counts the older updates this one superseded before the engine got to them
        (latest wins); they count as received, never as applied.
        """
        self.scenes_received += 1 + skipped
        if isinstance(msg, DecodeError):
            return self._refuse("decode", str(msg))
        loaded = self._loaded
        if loaded is None:
            self._early = msg  # a resumption applies it (resume_scene)
            return self._refuse("no_demonstration", "no demonstration loaded; scene ignored")
        # Refused on any of the paths below, it makes the references it names stale.
        loaded.refused = msg
        both = {r.id for r in msg.references} & {o.id for o in msg.obstacles}
        if both:
            return self._refuse(
                "invalid_scene",
                f"scene {msg.seq}: {', '.join(map(repr, sorted(both)))} both a reference and an "
                "obstacle",
            )
        outside = self.workspace.scene_violation(msg)
        if outside is not None:
            return self._refuse("workspace", f"scene {msg.seq}: {outside}")
        msg, strangers = _unknown_as_obstacles(msg, loaded.reference_ids)
        note = (
            f"scene {msg.seq}: {', '.join(map(repr, strangers))} not in the demonstration "
            f"{loaded.msg.name!r}: obstacles"
            if strangers
            else None
        )
        try:
            self._apply(loaded, msg, self._start_for(loaded, msg))
        except EngineError as exc:
            return self._refuse("invalid_scene", f"scene {msg.seq}: {exc}")
        loaded.refused = loaded.unconfirmed = None
        self.scenes_applied += 1
        missing = loaded.sim.missing_references
        if missing:
            self.errors["missing_reference"] += 1
            return SceneOutcome(
                True,
                msg.seq,
                warning=f"scene {msg.seq}: no {', '.join(map(repr, missing))}; "
                "keeping the demonstrated poses",
                note=note,
            )
        return SceneOutcome(True, msg.seq, note=note)

    def resume_scene(self, msg: SceneUpdate, refused: SceneUpdate | None) -> SceneOutcome:
        """Adapt the demonstration just loaded again to ``msg``, the scene a previous engine
        process adapted to (``refused``: the newest scene it refused since, or None).

        A scene that came meanwhile wins: one applied since the load is kept, and the newest that
        came before the load (refused then as ``no_demonstration``: a source re-sending to the
        new process) is applied instead. Else ``msg`` is applied, with its references ``stale``
        until a fresh scene is (nobody vouched for them since that process died), those lost in
        it staying ``lost`` and those ``refused`` named staying ``stale`` as they were.
        """
        lo = self._loaded
        early, self._early = self._early, None
        if lo is None or lo.scene is not None:
            return SceneOutcome(False)
        if early is not None:
            outcome = self.apply_scene(early)
            if outcome.applied:
                return outcome
            refused = lo.refused  # the newer refusal
        outcome = self.apply_scene(msg)
        if outcome.applied:
            lo.refused, lo.unconfirmed = refused, msg.source_time
            self.revision += 1
        return outcome

    @property
    def refused(self) -> SceneUpdate | None:
        """The newest scene refused since the applied one (its references are stale), or None."""
        return None if self._loaded is None else self._loaded.refused

    def handle_robot_state(self, payload: bytes) -> SceneOutcome | None:
        """Decode and apply a robot state (:meth:`apply_robot_state`)."""
        return self.apply_robot_state(decode_or_error(payload, RobotState))

    def apply_robot_state(self, state: RobotState | DecodeError) -> SceneOutcome | None:
        """Keep the robot's newest tool pose; if the arm rests away from the start in use and the
        scene has no ``robot_start``, apply the scene again from that pose (the outcome).

        None when nothing changed (the common case at the robot's 100 Hz).
        """
        if isinstance(state, DecodeError):
            return self._refuse("robot_state", f"robot/state: {state}")
        outside = self.workspace.outside("tool_pose", state.tool_pose[:3])
        if outside is not None:  # no start to adapt from
            return self._refuse("robot_state", f"robot/state: {outside}")
        self._robot_pose, self._robot_moving = state.tool_pose, state.moving
        lo = self._loaded
        if state.moving or lo is None or lo.scene is None or lo.scene.robot_start is not None:
            return None
        in_use = self.start_in_use
        if in_use is None or not start_moved(in_use, state.tool_pose):
            return None
        try:
            self._apply(lo, lo.scene, state.tool_pose)
        except EngineError as exc:  # it applied before; only a new start could be refused
            return self._refuse("invalid_scene", f"scene {lo.scene.seq} from the robot: {exc}")
        self.restarts += 1
        return SceneOutcome(True, lo.scene.seq)

    def _start_for(self, lo: _Loaded, msg: SceneUpdate) -> Array | None:
        """The robot start to adapt ``msg`` from (None: the demonstrated start)."""
        if msg.robot_start is not None:
            return msg.robot_start  # the sender knows best
        if self._robot_pose is None:
            return None  # no robot heard of: the demonstrated start, as without a robot
        if self._robot_moving:
            return lo.start  # a mid-motion pose is no start: keep the one being executed
        return self._robot_pose

    def _apply(self, lo: _Loaded, msg: SceneUpdate, start: Array | None) -> None:
        """Adapt to ``msg`` from ``start`` from now on; raises EngineError (nothing changed)."""
        scene = msg if start is msg.robot_start else replace(msg, robot_start=start)
        before = checkpoint(lo.sim, lo.scene, lo.start)
        lo.sim.set_scene(scene_from_msg(scene))
        lo.scene, lo.start, lo.checkpoint = msg, start, before
        lo.solve_pending = self.mode == "solve"
        lo.solved = None
        lo.exhausted = False
        self.revision += 1

    def _refuse(self, kind: str, message: str) -> SceneOutcome:
        self.count(kind)
        return SceneOutcome(False, error=message, kind=kind)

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
            # Not converged: the simulation below continues from it.
            lo.solved = solve_equilibrium(lo.sim)
            if not finite(lo.sim):
                self._diverged(lo)
                return 0
        deadline = time.perf_counter() + budget_s
        steps = 0
        # converged is evaluated once per step: it recomputes the kinetic energy each time.
        converged = lo.sim.converged
        while not converged:
            lo.sim.step()
            steps += 1
            if not finite(lo.sim):
                self._diverged(lo)
                break
            converged = lo.sim.converged
            lo.exhausted = not converged and lo.sim.steps_since_change >= self.params.max_steps
            if on_step is not None:
                on_step(lo.sim, converged or lo.exhausted)
            if lo.exhausted or time.perf_counter() >= deadline:
                break
        self.revision += 1
        return steps

    def _diverged(self, lo: _Loaded) -> None:
        """The scene drove the state non-finite: back to the previous scene and state."""
        bad, cp = lo.scene, lo.checkpoint
        assert bad is not None and cp is not None  # set together by _apply
        restore(lo.sim, cp)
        lo.scene, lo.start, lo.checkpoint, lo.refused = cp.scene, cp.start, None, bad
        lo.solve_pending = lo.exhausted = False
        self.count("non_finite")
        log.warning(
            "scene %d refused: it drove the simulation to NaN or infinity; the previous scene "
            "and state are kept",
            bad.seq,
        )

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
    def start_in_use(self) -> Array | None:
        """The start pose the simulation adapts from (the scene's, the robot's or the
        demonstrated one); None when idle or when the demonstration links no start."""
        lo = self._loaded
        slot = None if lo is None else lo.sim.links.start_slot
        if lo is None or slot is None:
            return None  # nothing linked to a start: no start to move
        return lo.start if lo.start is not None else lo.sim.links.slot_poses_demo[slot]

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
            references=self.reference_states(),
        )

    def trajectory(self, now: float) -> AdaptedTrajectory | None:
        """The current adapted trajectory, published at ``now`` [s]; None before any scene."""
        lo = self._loaded
        if lo is None or lo.scene is None:
            return None
        sim = lo.sim
        residual = sim.residual
        msg = AdaptedTrajectory(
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
            obstacles=lo.scene.obstacles,
            references=self.reference_states(),
            solve_iterations=None if lo.solved is None else lo.solved.iterations,
            solve_seconds=None if lo.solved is None else lo.solved.seconds,
        )
        return self.lineage.stamp(msg, (lo.msg.name, lo.msg.version, lo.loaded_at))

    def reference_states(self) -> tuple[ReferenceState, ...]:
        """The references the trajectory rests on and their states (references.py)."""
        lo = self._loaded
        if lo is None:
            return ()
        return reference_states(lo.spans, lo.scene, lo.refused, lo.unconfirmed)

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


def decode_or_error(payload: bytes, cls: type[M]) -> M | DecodeError:
    """The message in ``payload``, or the reason it is not one (to count, not to raise)."""
    try:
        return decode(payload, cls)
    except DecodeError as exc:
        return exc


def start_moved(start: Array, pose: Array) -> bool:
    """Whether ``pose`` is farther than the start tolerances (metres, radians) from ``start``."""
    far = float(np.linalg.norm(pose[:3] - start[:3])) > START_TOLERANCE_M
    return far or float(quat_angle(start[3:], pose[3:])) > START_TOLERANCE_RAD


def _unknown_as_obstacles(
    msg: SceneUpdate, known: frozenset[str]
) -> tuple[SceneUpdate, tuple[str, ...]]:
    """``msg`` with its references unknown to the demonstration moved to its obstacles, and
    their ids (module docstring, "Objects the demonstration does not know")."""
    strangers = tuple(r for r in msg.references if r.id not in known)
    if not strangers:
        return msg, ()
    kept = tuple(r for r in msg.references if r.id in known)
    return replace(msg, references=kept, obstacles=msg.obstacles + strangers), tuple(
        r.id for r in strangers
    )
