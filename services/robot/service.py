"""The robot service's Zenoh adapter: a state loop, an IK worker, callbacks that return quickly.

Threads and why:
- the **state loop** (stateloop.py) polls the driver at ``rate_hz``, publishes ``RobotState``,
  lets the core record (teaching) and check the watchdog, feeds or stops the driver, and
  publishes ``RobotStatus`` on every change and at ``status_period_s``;
- the **executor**'s worker (executor.py) hands trajectories to the driver: ``execute`` solves
  IK (tens to hundreds of milliseconds), which must not block a Zenoh callback nor the state
  loop. Only the newest job is run (latest wins), and jobs queued before a stop are dropped;
- the callbacks (callbacks.py) decode (off the lock), ask the core (under the lock) and queue
  jobs; a stop command stops the driver at once, from the callback. The teaching and guiding
  requests are pure functions of the core (queries.py), called the same way.

Containment: every queryable answers (a status that cannot be built is an error reply naming
why), a status that cannot be built never stops the state loop (robot/state keeps its rate),
and a bad sample is a throttled warning, never a dead callback.
"""

from __future__ import annotations

import logging
import threading

import zenoh

from shared.contract.codec import encode
from shared.contract.messages import AdaptedTrajectory
from shared.contract.robot_api import RobotStatus
from shared.contract.session import ServiceError, request
from shared.contract.topics import Topics
from shared.robot import RobotDriver
from shared.service.callbacks import contained
from shared.service.replies import declare_queryable
from shared.service.throttle import Throttle

from .callbacks import RobotCallbacks
from .config import RobotConfig
from .core import Job, RobotCore
from .executor import Executor
from .recording import RobotRecording
from .stateloop import StateLoop

log = logging.getLogger("services.robot")


class RobotService:
    """Wires a :class:`RobotCore` and a connected driver to a session; start, then shutdown."""

    def __init__(
        self,
        core: RobotCore,
        driver: RobotDriver,
        session: zenoh.Session,
        config: RobotConfig,
        recording: RobotRecording | None = None,
    ) -> None:
        self.core = core
        self.driver = driver
        self.session = session
        self.config = config
        self.recording = recording
        self.topics = Topics(config.prefix)
        self.lock = threading.Lock()
        self._throttle = Throttle(log)
        state_pub = session.declare_publisher(self.topics.robot_state())
        status_pub = session.declare_publisher(self.topics.robot_status())
        self.loop = StateLoop(
            core, self.lock, driver, config, state_pub, status_pub, recording, self._throttle
        )
        self.callbacks = RobotCallbacks(
            core, self.lock, driver, config, self.topics, self._throttle, self.status, self.enqueue
        )
        fetch, status, refuse = self._fetch_trajectory, self.loop.status, self.callbacks.refuse
        guide_key = self.topics.robot_guide()  # the key a guided job's query is answered on
        self.executor = Executor(core, self.lock, driver, fetch, status, refuse, guide_key)

    def start(self) -> None:
        """Declare subscribers and queryables, start the state loop and the worker."""
        t, s, throttle, on = self.topics, self.session, self._throttle, self.callbacks
        s.declare_subscriber(t.robot_command(), contained("command", on.on_command, throttle))
        s.declare_subscriber(
            t.adapted_trajectory(), contained("trajectory", on.on_trajectory, throttle)
        )
        if self.config.follow:  # the engine's heartbeat feeds the follow watchdog
            s.declare_subscriber(t.engine_status(), on.on_engine_status)
        declare_queryable(s, t.robot_status(), lambda _payload: encode(self.status()))
        declare_queryable(s, t.robot_teach("start"), on.teach_start)
        declare_queryable(s, t.robot_teach("stop"), on.teach_stop)
        s.declare_queryable(t.robot_guide(), on.on_guide)  # the worker answers
        self.loop.start()  # with the recording it feeds
        self.executor.start()

    def shutdown(self) -> None:
        """Stop the threads and the arm (the caller closes the session afterwards)."""
        self.loop.stop()
        self.executor.shutdown()
        self.loop.join(1.0)
        self.driver.disconnect()
        if self.recording is not None:
            self.recording.close()

    def enqueue(self, job: Job) -> None:
        """Hand ``job`` to the executor's worker (a full queue answers its query ``busy``)."""
        self.executor.enqueue(job)

    def _fetch_trajectory(self) -> AdaptedTrajectory | None:
        """The engine's current trajectory (for a command naming one published before we
        joined), or None; called on the executor's worker."""
        key = self.topics.adapted_trajectory()
        try:
            return request(self.session, key, None, AdaptedTrajectory, self.config.query_timeout_s)
        except ServiceError:
            return None

    def status(self) -> RobotStatus:
        """The status now, from the last measurement."""
        return self.loop.status()
