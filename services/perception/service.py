"""The perception service's Zenoh adapter: a frame worker, the engine watch, the world queryables.

Threads and why:
- the **frame worker** (frames.py) reads frames, runs the pipeline and publishes, paced to
  ``rate_hz``; the main thread only waits for SIGINT/SIGTERM, because Zenoh ignores Ctrl-C
  while the main thread is blocked;
- the ``engine/status`` callback only sets a flag: an engine reporting ``ready`` (loaded, no
  scene yet) gets the current scene with the next frame; so does an engine whose liveliness
  token (re)appears (a restarted engine resumes its scene without passing through ``ready``,
  and keeps the newest scene that came before its demonstration was loaded again);
- with ``--source synthetic`` the ``sim/world`` and ``sim/world/set`` queryables read and move
  the simulated objects (:class:`~.simworld.SimWorld` has its own lock), and the process also
  declares the ``simworld`` liveliness token, by which ``pbd scene move`` knows to move the
  simulated object instead of publishing a scene itself (worldqueries.py).
"""

from __future__ import annotations

import logging
import threading

import zenoh

from shared.contract.codec import DecodeError, decode
from shared.contract.messages import AdaptedTrajectory, EngineStatus
from shared.contract.topics import Topics
from shared.perception import edge_kernel
from shared.perception.sources import FrameSource
from shared.service.callbacks import contained
from shared.service.replies import declare_queryable
from shared.service.runtime import run_client
from shared.service.throttle import Throttle

from .config import PerceptionConfig
from .core import PerceptionCore
from .frames import FrameWorker
from .recording import PerceptionRecording
from .simworld import SimWorld
from .sources import SourceSpec
from .worldqueries import describe, world_handlers

log = logging.getLogger("services.perception")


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
        self._throttle = Throttle(log)
        poses_pub = session.declare_publisher(self.topics.reference_poses())
        scene_pub = session.declare_publisher(self.topics.scene_update())
        self.worker = FrameWorker(
            core, source, spec, config, recording, poses_pub, scene_pub, self._throttle
        )

    def start(self) -> None:
        """Declare the subscriber and queryables and start the worker."""
        t, s, throttle = self.topics, self.session, self._throttle
        s.declare_subscriber(
            t.engine_status(), contained("engine/status", self._on_engine_status, throttle)
        )
        # history=True: an engine already up hears the scene too (a restarted perception).
        s.liveliness().declare_subscriber(t.alive("engine"), self._on_engine_alive, history=True)
        if self.recording is not None and self.recording.enabled:
            self.recording.start()
            # Only to draw the engine's answer into the recorded image.
            on_trajectory = contained("engine/trajectory", self._on_trajectory, throttle)
            s.declare_subscriber(t.adapted_trajectory(), on_trajectory)
        if self.world is not None:
            for key, handle in world_handlers(self.world, t):
                declare_queryable(s, key, handle)
        self.worker.start()

    def shutdown(self, timeout_s: float = 1.5) -> None:
        """Stop the worker (the caller closes the session afterwards)."""
        self.worker.shutdown(timeout_s)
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

    def _on_engine_alive(self, sample: zenoh.Sample) -> None:
        if sample.kind == zenoh.SampleKind.PUT:  # an engine (re)started: it has no scene of ours
            self.core.request_scene()

    def _on_trajectory(self, sample: zenoh.Sample) -> None:
        assert self.recording is not None
        try:
            self.recording.trajectory(decode(sample.payload.to_bytes(), AdaptedTrajectory))
        except DecodeError:
            return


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
    # Before readiness, as the engine: the compiled edge fit loads from numba's disk cache
    # (compiled there by ``make``), so that the first frame waits for nothing.
    if core.pipeline.edge_fit and edge_kernel.available():
        log.info("compiled edge fit ready")

    def build(session: zenoh.Session) -> PerceptionService:
        recording = PerceptionRecording.open(
            config.run_id, config.recordings, config.viewer, core.pipeline.config
        )
        return PerceptionService(core, source, spec, session, config, world, recording)

    def ready() -> str:
        return "" if world is None else f"; simulated world: {describe(world.snapshot())}"

    log.info("perception: %s", spec)
    tokens = ("perception",) if world is None else ("perception", "simworld")
    run_client("perception", config, build, stop, log, tokens, ready)
