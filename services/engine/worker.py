"""The engine's scene worker: applies scenes, advances the simulation, publishes at the rate limit.

- the scene subscriber's callback only puts the payload into :attr:`SceneWorker.scenes` (a
  :class:`~.latest.LatestSlot`); decoding and applying happen here, so a burst of updates costs
  the callback nothing and the worker always picks up the newest scene;
- the robot's measurements come from a one-sample ring channel: the worker takes the newest one
  before each scene and at least every :data:`ROBOT_POLL_S` while idle, and the core keeps its
  tool pose as the start (core.py);
- the simulation steps in short chunks (``chunk_s``) under the lock, the trajectory goes out at
  most ``max_rate_hz`` times a second, always including the converged one, and the status at
  least every ``heartbeat_s`` (a heartbeat, even when every step fails).
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable

import zenoh

from shared.contract.codec import M, encode
from shared.contract.messages import RobotState, SceneUpdate
from shared.service.text import one_line
from shared.service.throttle import Throttle

from .config import EngineConfig
from .core import EngineCore, SceneOutcome, decode_or_error
from .latest import LatestSlot, RateLimiter
from .memory import EngineMemory
from .recording import EngineRecording

log = logging.getLogger("services.engine")

#: [s] An idle worker looks at the robot's newest state this often: soon enough to re-adapt
#: when the arm comes to rest; waking at the robot's 100 Hz would cost ~5 % of a core for nothing.
ROBOT_POLL_S = 0.1
#: Longest stretch of relaxation recording between two looks for a new scene [s]: what it may
#: add to the answer to a scene that arrives meanwhile (solve mode, recording on).
RELAX_CHUNK_S = 0.005


class SceneWorker:
    """The worker thread; :meth:`start`, then :meth:`stop` and :meth:`join`.

    Args:
        core, lock, recording: the engine's state and the lock that guards core and recording.
        memory: the engine's state file (the newest applied scene).
        config: chunk, rate and heartbeat settings.
        trajectory_pub, status_pub: where the trajectory and the status go.
        throttle: the service's throttled warnings.
    """

    def __init__(
        self,
        core: EngineCore,
        lock: threading.Lock,
        recording: EngineRecording,
        memory: EngineMemory,
        config: EngineConfig,
        trajectory_pub: zenoh.Publisher,
        status_pub: zenoh.Publisher,
        throttle: Throttle,
    ) -> None:
        self.core, self.lock, self.recording, self.memory = core, lock, recording, memory
        self.config = config
        self.scenes: LatestSlot[bytes] = LatestSlot()
        self._robot_sub: zenoh.Subscriber[zenoh.Handler[zenoh.Sample]] | None = None  # by start()
        self._traj_pub, self._status_pub = trajectory_pub, status_pub
        self._throttle = throttle
        self._stop = threading.Event()
        self._logged: tuple[int, float] | None = None  # the scene whose convergence was logged
        # The scene taken this turn (applied, newest refused) and the simulation it went to, for
        # the state file once its answer is out: a write costs ~1–2 ms, which must not delay
        # the solve and the publication.
        self._taken: tuple[SceneUpdate | None, SceneUpdate | None, object] | None = None
        self._thread = threading.Thread(target=self._work, name="engine-worker")

    def start(self, robot_sub: zenoh.Subscriber[zenoh.Handler[zenoh.Sample]]) -> None:
        """Start the worker, taking the robot's measurements from ``robot_sub``."""
        self._robot_sub = robot_sub
        self._thread.start()

    def stop(self) -> None:
        """Ask the worker to stop (it finishes its chunk); :meth:`join` waits for it."""
        self._stop.set()
        self.scenes.wake()

    def join(self) -> None:
        """Wait for a stopped worker."""
        if self._thread.is_alive():
            self._thread.join()

    def changed(self, outcome: SceneOutcome | None) -> None:
        """The control worker loaded a demonstration (None) or resumed a scene: say so, and
        publish the new status now."""
        if outcome is not None:
            self._log_scene(outcome)
        self.scenes.wake()

    def _work(self) -> None:
        limiter = RateLimiter(self.config.max_rate_hz)
        published = -1  # core revision last published
        last_status = -float("inf")
        while not self._stop.is_set():
            try:
                self._take_robot_state()  # first: a scene taken below starts from the newest pose
                self._take_scene()
                with self.lock:
                    if self.core.needs_work:
                        self._advance()
            except Exception as exc:  # a bug: say so, count it; heartbeats and answers go on
                text = one_line(f"engine worker failed: {type(exc).__name__}: {exc}")
                self._throttle.warn("internal", text)
                log.debug("engine worker failed", exc_info=True)
                with self.lock:
                    self.core.count("internal")
                self._stop.wait(1.0)  # not a busy loop when the same step fails again
            with self.lock:
                busy = self.core.needs_work
                revision = self.core.revision
            now = time.monotonic()
            try:
                if revision != published and limiter.wait_s(now) == 0.0:
                    self._publish()
                    limiter.mark(now)
                    published = revision
                    last_status = now
                elif now - last_status >= self.config.heartbeat_s:
                    self._publish(status_only=True)
                    last_status = now
            except Exception as exc:  # e.g. a closing session: say so; the next change retries
                self._throttle.warn("publish", one_line(f"engine publication failed: {exc}"))
                log.debug("engine publication failed", exc_info=True)
                published, last_status = revision, now  # not a busy loop on the same failure
            self._remember_taken()
            if not busy and self.recording.relaxing:
                with self.lock:  # idle: record the relaxation of the solved scene, a chunk a time
                    sim = self.core.simulation
                    if sim is not None:
                        self.recording.relax(sim, RELAX_CHUNK_S)
                continue
            if not busy:
                pending = revision != published
                next_status = last_status + self.config.heartbeat_s - now
                wait_s = limiter.wait_s(now) if pending else max(next_status, 0.0)
                self.scenes.wait(min(wait_s, ROBOT_POLL_S))

    def _take_scene(self) -> None:
        """Decode the newest scene (off the lock: a hostile payload costs the worker, not the
        queryables), apply it, and remember it for a restart."""
        taken = self.scenes.take()
        if taken is None:
            return
        decoded = decode_or_error(taken[0], SceneUpdate)
        with self.lock:
            outcome = self.core.apply_scene(decoded, taken[1])
            scene = self.core.scene if outcome.applied else None
            refused = self.core.refused  # its references stale, across a restart too
            if scene is not None:
                self.recording.scene_applied(scene, self.core.simulation)
            self._taken = (scene, refused, self.core.simulation)
        self._log_scene(outcome)

    def _remember_taken(self) -> None:
        """Hand the scene taken this turn (applied, or the newest refused) to the state file,
        which writes the newest applied scene at most WRITE_PERIOD_S late."""
        taken, self._taken = self._taken, None
        try:
            if taken is not None:
                scene, refused, sim = taken
                # Noted under the lock, and only if no other demonstration was loaded since the
                # scene was taken: a load clears the file's scene (control.py), and an older
                # scene noted after that would be resumed with the new demonstration. Written
                # after the lock: a write (~1–2 ms) must not hold up the queryables.
                with self.lock:
                    if self.core.simulation is sim:
                        if scene is not None:
                            self.memory.applied(scene, write=False)
                        else:
                            self.memory.refused(refused, write=False)
            self.memory.flush()
        except Exception as exc:  # a bug: the answers go on; the next turn writes again
            self._throttle.warn("state", one_line(f"engine state not written: {exc}"))
            log.debug("engine state not written", exc_info=True)

    def _take_robot_state(self) -> None:
        """Hand the newest robot measurement to the core; log when it moves the start."""
        sample = None if self._robot_sub is None else self._robot_sub.try_recv()
        if sample is None:
            return
        decoded = decode_or_error(sample.payload.to_bytes(), RobotState)  # off the lock
        with self.lock:
            outcome = self.core.apply_robot_state(decoded)
            if outcome is not None and outcome.applied:
                self.recording.scene_applied(self.core.scene, self.core.simulation)
        if outcome is None:
            return
        if outcome.error is not None:
            self._throttle.warn("robot-state", f"robot state refused: {outcome.error}")
        else:
            log.info("the arm rests at a new start: scene %s adapts from it", outcome.seq)

    def _advance(self) -> None:
        """One chunk of simulation, recorded step by step (call under the lock)."""
        rec = self.recording
        on_step = rec.stepped if rec.enabled and rec.per_step else None
        self.core.advance(self.config.chunk_s, on_step)
        sim = self.core.simulation
        if rec.enabled and sim is not None:
            rec.advanced(sim, self.core.converged, self.core.exhausted)

    def _publish(self, status_only: bool = False) -> None:
        """Publish the trajectory (unless ``status_only``) and the status; one that cannot be
        built is a throttled warning, and the other still goes out."""
        now = time.time()
        traj = None if status_only else self._build("trajectory", self.core.trajectory, now)
        if traj is not None:  # first: the status (~0.2 ms to build) is not on the latency path
            self._traj_pub.put(encode(traj))
        status = self._build("status", self.core.status, now)
        if status is not None:
            self._status_pub.put(encode(status))
        if (
            traj is not None
            and traj.converged
            and self._logged != (traj.scene_seq, traj.source_time)
        ):
            self._logged = (traj.scene_seq, traj.source_time)  # once per scene
            log.info(
                "scene %d converged after %d steps, %.0f ms after it was observed",
                traj.scene_seq,
                traj.iteration,
                (now - traj.source_time) * 1000.0,
            )

    def _build(self, what: str, build: Callable[[float], M | None], now: float) -> M | None:
        try:
            with self.lock:
                return build(now)
        except Exception as exc:  # e.g. a non-finite energy the message refuses
            self._throttle.warn(f"build-{what}", one_line(f"cannot build the {what}: {exc}"))
            return None

    def _log_scene(self, outcome: SceneOutcome) -> None:
        if outcome.kind == "no_demonstration":
            # The normal state until something is loaded (make up's camera starts first).
            message = f"scene waits: {outcome.error} (pbd engine load NAME)"
            self._throttle.warn("scene-error", message, logging.INFO)
        elif outcome.error is not None:
            self._throttle.warn("scene-error", f"scene refused: {outcome.error}")
        elif outcome.warning is not None:
            self._throttle.warn("scene-warning", outcome.warning)
        if outcome.note is not None:
            self._throttle.warn("scene-note", outcome.note, logging.INFO)
