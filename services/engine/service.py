"""The engine's Zenoh adapter: a latest-wins scene slot, a simulation worker, a control worker.

Threads and why:
- the scene subscriber's callback only copies the payload into a :class:`LatestSlot`; decoding
  and applying happen on the worker, so a burst of updates costs the callback nothing and the
  worker always picks up the newest scene;
- the robot's measurements (``robot/state``, 100 Hz) go to a one-sample ring channel, without
  a Python callback (one per sample cost ~2 % of a core); the worker takes the newest one before
  each scene and at least every ``ROBOT_POLL_S`` while idle, and the core keeps its tool pose as
  the start (core.py);
- the **worker** applies scenes, steps the simulation in short chunks (``chunk_s``) and publishes
  the trajectory at most ``max_rate_hz`` times a second, always including the converged one;
- the **control** worker (control.py) answers ``load`` queries, which query the demostore, and
  resumes a restarted engine's demonstration and scene (memory.py);
- the ``scene``, ``trajectory`` and ``status`` queryables answer at once from the core, under
  the lock.
One lock guards the :class:`EngineCore` and the :class:`EngineRecording`; the worker holds it
for one chunk at a time, and the recording logs each step inside that chunk (recording.py).
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable

import zenoh

from shared.contract.codec import M, Message, encode
from shared.contract.messages import RobotState, SceneUpdate
from shared.contract.topics import Topics
from shared.engine.simulation import prepare_kernels
from shared.service.callbacks import contained
from shared.service.replies import Refused, declare_queryable
from shared.service.runtime import run_client
from shared.service.text import one_line
from shared.service.throttle import Throttle

from .config import EngineConfig
from .control import Engine, EngineControl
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


class EngineService:
    """Wires an :class:`EngineCore` to a session; :meth:`start`, then :meth:`shutdown`."""

    def __init__(
        self,
        core: EngineCore,
        session: zenoh.Session,
        config: EngineConfig,
        recording: EngineRecording | None = None,
        memory: EngineMemory | None = None,
    ) -> None:
        self.core = core
        self.memory = memory or EngineMemory(None)
        self.recording = recording or EngineRecording(None, per_step=False)
        self.session = session
        self.config = config
        self.topics = Topics(config.prefix)
        self.lock = threading.Lock()
        self.scenes: LatestSlot[bytes] = LatestSlot()
        self._robot_sub: zenoh.Subscriber[zenoh.Handler[zenoh.Sample]] | None = None  # by start()
        self._stop = threading.Event()
        self._throttle = Throttle(log)
        self._logged: tuple[int, float] | None = None  # the scene whose convergence was logged
        self._worker = threading.Thread(target=self._work, name="engine-worker")
        shared = Engine(self.core, self.lock, self.recording, self.memory, self._changed)
        self.control = EngineControl(session, self.topics, shared, config.query_timeout_s)
        self._traj_pub = session.declare_publisher(self.topics.adapted_trajectory())
        self._status_pub = session.declare_publisher(self.topics.engine_status())

    def start(self) -> None:
        """Declare the subscriber and queryables and start the workers; resume what the
        memory holds once the demostore is alive."""
        t = self.topics
        self.session.declare_subscriber(
            t.scene_update(), contained("scene", self._on_scene, self._throttle)
        )
        # Latest wins in Zenoh itself: only the newest measurement waits for the worker.
        self._robot_sub = self.session.declare_subscriber(
            t.robot_state(), zenoh.handlers.RingChannel(1)
        )
        # Late joiners: the current scene, and the current trajectory and status on the keys
        # they are published on.
        answers: list[tuple[str, Callable[[], Message | None]]] = [
            (t.engine_scene(), self.core.current_scene),
            (t.adapted_trajectory(), lambda: self.core.trajectory(time.time())),
            (t.engine_status(), lambda: self.core.status(time.time())),
        ]
        for key, build in answers:
            declare_queryable(self.session, key, self._answer(key, build))
        self._worker.start()
        self.control.start()

    def shutdown(self) -> None:
        """Stop the workers (the caller closes the session afterwards)."""
        self._stop.set()
        self.scenes.wake()
        self.control.shutdown()
        if self._worker.is_alive():
            self._worker.join()
        with self.lock:  # the control worker may still be finishing a load
            self.recording.close()
        self.memory.flush(force=True)

    # -- callbacks (Zenoh threads: return quickly) -------------------------------------------

    def _on_scene(self, sample: zenoh.Sample) -> None:
        self.scenes.put(sample.payload.to_bytes())

    def _answer(self, key: str, build: Callable[[], Message | None]) -> Callable[[bytes], bytes]:
        """A late joiner's answer: ``build()`` under the lock; one that fails to build is an
        error reply naming why (shared.service.answer), never silence."""

        def handle(_payload: bytes) -> bytes:
            with self.lock:
                msg = build()
                loaded = self.core.demo_name is not None
            if msg is None:
                what = "no scene yet" if loaded else "no demonstration loaded"
                raise Refused("not_found", f"{key}: {what}")
            return encode(msg)

        return handle

    # -- the simulation worker ---------------------------------------------------------------

    def _work(self) -> None:
        limiter = RateLimiter(self.config.max_rate_hz)
        published = -1  # core revision last published
        last_status = -float("inf")
        while not self._stop.is_set():
            try:
                self._take_robot_state()  # first: a scene taken below starts from the newest pose
                self._take_scene()
                self.memory.flush()  # the newest applied scene, at most WRITE_PERIOD_S late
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
            if revision != published and limiter.wait_s(now) == 0.0:
                self._publish()
                limiter.mark(now)
                published = revision
                last_status = now
            elif now - last_status >= self.config.heartbeat_s:
                self._publish(status_only=True)
                last_status = now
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
            if scene is not None:
                self.recording.scene_applied(scene, self.core.simulation)
        self._log_scene(outcome)
        if scene is not None:
            self.memory.applied(scene)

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
        status = self._build("status", self.core.status, now)
        if traj is not None:
            self._traj_pub.put(encode(traj))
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

    def _changed(self, outcome: SceneOutcome | None) -> None:
        """The control worker loaded a demonstration (None) or resumed a scene: say so, and
        publish the new status now."""
        if outcome is not None:
            self._log_scene(outcome)
        self.scenes.wake()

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


def run(config: EngineConfig, stop: threading.Event) -> None:
    """Serve the engine over Zenoh until ``stop`` is set."""
    core = EngineCore(config.params, config.mode, config.workspace)
    # Before readiness: the first run on a machine compiles the kernels (seconds), every later
    # one loads them from the disk cache; either way the first load compiles nothing.
    started = time.perf_counter()
    if prepare_kernels(config.params):
        log.info("compiled kernels ready in %.1f s", time.perf_counter() - started)

    def build(session: zenoh.Session) -> EngineService:
        recording = EngineRecording.open(
            config.run_id, config.recordings, config.viewer, per_step=config.mode == "simulate"
        )
        return EngineService(core, session, config, recording, EngineMemory(config.state))

    log.info("engine in %s mode", config.mode)
    run_client("engine", config, build, stop, log)
