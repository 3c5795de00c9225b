"""The engine's Zenoh adapter: the scene worker, the control worker, the late joiners' answers.

Threads and why:
- the scene subscriber's callback only copies the payload into the worker's latest-wins slot;
  the robot's measurements (``robot/state``, 100 Hz) go to a one-sample ring channel, without
  a Python callback (one per sample cost ~2 % of a core);
- the **scene worker** (worker.py) applies scenes, steps the simulation in short chunks and
  publishes the trajectory at most ``max_rate_hz`` times a second, and the heartbeat;
- the **control** worker (control.py) answers ``load`` queries, which query the demostore, and
  resumes a restarted engine's demonstration and scene (memory.py);
- the ``scene``, ``trajectory`` and ``status`` queryables answer at once from the core, under
  the lock (answers.py).
One lock guards the :class:`EngineCore` and the :class:`EngineRecording`; the worker holds it
for one chunk at a time, and the recording logs each step inside that chunk (recording.py).
"""

from __future__ import annotations

import logging
import threading
import time

import zenoh

from shared.contract.topics import Topics
from shared.engine.simulation import prepare_kernels
from shared.service.callbacks import contained
from shared.service.replies import declare_queryable
from shared.service.runtime import run_client
from shared.service.throttle import Throttle

from .answers import late_answers
from .config import EngineConfig
from .control import Engine, EngineControl
from .core import EngineCore
from .memory import EngineMemory
from .recording import EngineRecording
from .worker import SceneWorker

log = logging.getLogger("services.engine")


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
        self.session, self.config = session, config
        self.topics = t = Topics(config.prefix)
        self.lock = threading.Lock()
        self._throttle = Throttle(log)
        traj_pub = session.declare_publisher(t.adapted_trajectory())
        status_pub = session.declare_publisher(t.engine_status())
        state = (core, self.lock, self.recording, self.memory)
        self.worker = SceneWorker(*state, config, traj_pub, status_pub, self._throttle)
        shared = Engine(self.core, self.lock, self.recording, self.memory, self.worker.changed)
        self.control = EngineControl(session, t, shared, config.query_timeout_s)

    def start(self) -> None:
        """Declare the subscribers and queryables and start the workers; resume what the
        memory holds once the demostore is alive."""
        t, s = self.topics, self.session
        s.declare_subscriber(t.scene_update(), contained("scene", self._on_scene, self._throttle))
        # Latest wins in Zenoh itself: only the newest measurement waits for the worker.
        robot_sub = s.declare_subscriber(t.robot_state(), zenoh.handlers.RingChannel(1))
        # Late joiners: the current scene, and the current trajectory and status on the keys
        # they are published on.
        for key, handle in late_answers(self.core, self.lock, t):
            declare_queryable(s, key, handle)
        self.worker.start(robot_sub)
        self.control.start()

    def shutdown(self) -> None:
        """Stop the workers (the caller closes the session afterwards)."""
        self.worker.stop()
        self.control.shutdown()
        self.worker.join()
        with self.lock:  # the control worker may still be finishing a load
            self.recording.close()
        self.memory.flush(force=True)

    def _on_scene(self, sample: zenoh.Sample) -> None:  # a Zenoh thread: return quickly
        self.worker.scenes.put(sample.payload.to_bytes())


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
