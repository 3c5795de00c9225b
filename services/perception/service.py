"""The perception service's Zenoh adapter: a frame worker, the engine watch, the world queryables.

Threads and why:
- the **worker** reads frames (a camera read blocks up to a frame period), runs the pipeline
  (~10–30 ms per 720p frame) and publishes, paced to ``rate_hz``; the main thread only waits for
  SIGINT/SIGTERM, because Zenoh ignores Ctrl-C while the main thread is blocked;
- the ``engine/status`` callback only sets a flag: an engine reporting ``ready`` (loaded, no
  scene yet) gets the current scene with the next frame;
- with ``--source synthetic`` the ``sim/world`` and ``sim/world/set`` queryables read and move
  the simulated objects (:class:`~.simworld.SimWorld` has its own lock), and the process also
  declares the ``simworld`` liveliness token, by which ``pbd scene move`` knows to move the
  simulated object instead of publishing a scene itself.
"""

from __future__ import annotations

import logging
import threading
import time

import zenoh

from shared.contract.codec import DecodeError, decode, encode
from shared.contract.messages import AdaptedTrajectory, EngineStatus, SceneUpdate
from shared.contract.session import has_subscribers
from shared.contract.topics import Topics
from shared.perception.errors import FrameError, SourceUnavailable
from shared.perception.sources import Frame, FrameSource
from shared.service.callbacks import contained
from shared.service.replies import Refused, declare_queryable
from shared.service.runtime import run_client
from shared.service.text import one_line
from shared.service.throttle import Throttle

from .config import PerceptionConfig
from .core import FrameOutcome, PerceptionCore
from .recording import PerceptionRecording
from .simworld import SimWorld, UnknownObject
from .sources import SourceSpec

log = logging.getLogger("services.perception")

#: File sources give up after this many bad frames in a row (a video that decodes nothing).
MAX_BAD_IN_A_ROW = 50


class EndOfStream(Exception):
    """The source has no more frames (a video or an image folder ended)."""


class PerceptionService:
    """Wires a :class:`PerceptionCore` and a frame source to a session."""

    def __init__(
        self,
        core: PerceptionCore,
        source: FrameSource,
        spec: SourceSpec,
        session: zenoh.Session,
        config: PerceptionConfig,
        world: SimWorld | None = None,
        recording: PerceptionRecording | None = None,
    ) -> None:
        self.core, self.source, self.spec = core, source, spec
        self.recording = recording
        self.session, self.config, self.world = session, config, world
        self.topics = Topics(config.prefix)
        self._stop = threading.Event()
        self._throttle = Throttle(log)
        self._opened_at = time.time()  # [s] Unix time of stamp 0 of a file source
        self._poses_pub = session.declare_publisher(self.topics.reference_poses())
        self._scene_pub = session.declare_publisher(self.topics.scene_update())
        # A daemon: a camera stuck in a driver call must not keep the process alive.
        self._worker = threading.Thread(target=self._work, name="perception-worker", daemon=True)

    def start(self) -> None:
        """Declare the subscriber and queryables and start the worker."""
        t, s, throttle = self.topics, self.session, self._throttle
        s.declare_subscriber(
            t.engine_status(), contained("engine/status", self._on_engine_status, throttle)
        )
        if self.recording is not None and self.recording.enabled:
            self.recording.start()
            # Only to draw the engine's answer into the recorded image.
            on_trajectory = contained("engine/trajectory", self._on_trajectory, throttle)
            s.declare_subscriber(t.adapted_trajectory(), on_trajectory)
        if self.world is not None:
            declare_queryable(s, t.sim_world(), self._world)
            declare_queryable(s, t.sim_world_set(), self._world_set)
        self._worker.start()

    def shutdown(self, timeout_s: float = 1.5) -> None:
        """Stop the worker (the caller closes the session afterwards)."""
        self._stop.set()
        self._worker.join(timeout_s)
        self.source.close()
        if self.recording is not None:
            self.recording.close()
        log.info("%s", self.core.summary())

    # -- callbacks (Zenoh threads: return quickly) -------------------------------------------

    def _on_engine_status(self, sample: zenoh.Sample) -> None:
        try:
            status = decode(sample.payload.to_bytes(), EngineStatus)
        except DecodeError:
            return
        if status.state == "ready":  # loaded, adapting to the demonstrated scene
            self.core.request_scene()

    def _on_trajectory(self, sample: zenoh.Sample) -> None:
        assert self.recording is not None
        try:
            self.recording.trajectory(decode(sample.payload.to_bytes(), AdaptedTrajectory))
        except DecodeError:
            return

    def _world(self, _payload: bytes) -> bytes:
        assert self.world is not None
        return encode(self.world.snapshot())

    def _world_set(self, payload: bytes) -> bytes:
        """Move the simulated objects; a bad request is refused, anything else answered as
        ``internal`` (shared.service.replies.answer): every query gets an answer."""
        assert self.world is not None
        key = self.topics.sim_world_set()
        try:
            world = self.world.place(decode(payload, SceneUpdate))
        except UnknownObject as exc:
            raise Refused("bad_request", f"{key}: {exc}") from None
        log.info("simulated world %d: %s", world.seq, one_line(_describe(world)))
        return encode(world)

    # -- the frame worker --------------------------------------------------------------------

    def _work(self) -> None:
        period_s = 1.0 / self.config.rate_hz if self.config.rate_hz > 0 else 0.0
        next_at = time.monotonic()
        last_summary = time.monotonic()
        bad_in_a_row = 0
        while not self._stop.is_set():
            try:
                frame = self._read()
                if frame is not None:
                    bad_in_a_row = 0 if self._handle(frame) else bad_in_a_row + 1
                else:
                    bad_in_a_row += 1
                    self._tick()
            except EndOfStream:
                log.info("%s: end of stream; no more poses. %s", self.spec, self.core.summary())
                return
            except Exception:  # a bug: say so, count it, keep serving
                self.core.count("internal")
                log.exception("perception worker failed on a frame")
            if not self.spec.live and bad_in_a_row >= MAX_BAD_IN_A_ROW:
                log.error("%s: %d bad frames in a row; giving up", self.spec, bad_in_a_row)
                return
            now = time.monotonic()
            if self.config.summary_s > 0 and now - last_summary >= self.config.summary_s:
                log.info("%s", self.core.summary())
                last_summary = now
            next_at = max(next_at + period_s, now)  # late: do not try to catch up in a burst
            self._stop.wait(next_at - now)

    def _read(self) -> Frame | None:
        """The next frame, None after a bad one; raises EndOfStream at the end."""
        try:
            frame = self.source.read()
        except FrameError as exc:
            count = self.core.count("bad_frame")
            self._throttle.warn("bad_frame", f"bad frame ({count} so far): {exc}")
            return None
        except SourceUnavailable as exc:
            count = self.core.count("source")
            self._throttle.warn("source", f"source failed ({count} so far): {exc}; reopening")
            self._reopen()
            return None
        if frame is None:
            raise EndOfStream
        return frame

    def _reopen(self) -> None:
        self.source.close()
        if self._stop.wait(self.config.reopen_s):
            return
        try:
            self.source.open()
            self._opened_at = time.time()
        except SourceUnavailable as exc:
            self._throttle.warn("reopen", f"cannot reopen: {exc}")

    def _handle(self, frame: Frame) -> bool:
        """Process and publish one frame; False if it was refused."""
        stamp = frame.stamp if self.spec.wall_clock else self._opened_at + frame.stamp
        outcome = self.core.handle_frame(frame, stamp)
        if outcome.error is not None:
            self._throttle.warn("bad_frame", outcome.error)
            self._tick()
            return False
        self._publish(outcome)
        if self.recording is not None and outcome.result is not None:
            self.recording.frame(frame.image, outcome.result, stamp)  # after publishing
        return True

    def _tick(self) -> None:
        """No usable frame: run the lost timer on the wall clock (a failed camera loses all)."""
        self._publish(self.core.tick(time.time()))

    def _publish(self, outcome: FrameOutcome) -> None:
        for note in outcome.notes:  # a reference lost or found again: worth a line each time
            log.warning("%s", note)
        if outcome.poses is not None:
            self._poses_pub.put(encode(outcome.poses))
        if outcome.scene is not None:
            self._scene_pub.put(encode(outcome.scene))
            if not has_subscribers(self._scene_pub):
                # Nobody heard it (no engine yet, or its subscriber not routed): say it again.
                self.core.request_scene()


def _describe(scene: SceneUpdate) -> str:
    return ", ".join(
        f"{r.id} at ({r.pose[0]:.3f}, {r.pose[1]:.3f}, {r.pose[2]:.3f})" for r in scene.references
    )


def run(
    config: PerceptionConfig,
    stop: threading.Event,
    core: PerceptionCore,
    source: FrameSource,
    spec: SourceSpec,
    world: SimWorld | None,
) -> None:
    """Serve perception over Zenoh until ``stop`` is set; ``source`` is already open. With a
    simulated world the process also declares the ``simworld`` token."""

    def build(session: zenoh.Session) -> PerceptionService:
        recording = PerceptionRecording.open(
            config.run_id, config.recordings, config.viewer, core.pipeline.config
        )
        return PerceptionService(core, source, spec, session, config, world, recording)

    def ready() -> str:
        return "" if world is None else f"; simulated world: {_describe(world.snapshot())}"

    log.info("perception: %s", spec)
    tokens = ("perception",) if world is None else ("perception", "simworld")
    run_client("perception", config, build, stop, log, tokens, ready)
