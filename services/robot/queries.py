"""The robot service's teaching and guiding queryables (``robot/teach/*``, ``robot/guide``).

They run on Zenoh callback threads and only touch the core under the service's lock; a guided
path is queued for the worker, which solves its IK and answers the query.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import zenoh

from shared.contract.codec import encode
from shared.contract.messages import DemonstrationMsg
from shared.contract.robot_api import TeachStart
from shared.robot import ToolTrajectory
from shared.robot.playback import PlaybackDriver

from .recorder import TeachError
from .replies import error_payload as _error
from .replies import log
from .replies import reply as _reply

if TYPE_CHECKING:
    from .service import RobotService


def on_teach_start(service: RobotService, query_: zenoh.Query) -> None:
    """Start recording (``robot/teach/start``)."""
    key = service.topics.robot_teach("start")
    raw = query_.payload.to_bytes() if query_.payload is not None else b""
    msg = service.decode(raw, TeachStart, key)
    if not isinstance(msg, TeachStart):
        _reply(query_, key, False, _error("bad_request", service.core.error or "bad request"))
        return
    with service.lock:
        service.core.teach_start(msg)
    log.info("teach: recording %r (%d references)", msg.name, len(msg.references))
    _reply(query_, key, True, encode(service.status()))


def on_teach_stop(service: RobotService, query_: zenoh.Query) -> None:
    """End the recording and answer it as a demonstration (``robot/teach/stop``)."""
    key = service.topics.robot_teach("stop")
    with service.lock:
        recorded = service.core.teach_stop()
    if recorded is None:
        _reply(query_, key, False, _error("not_found", "no recording (pbd teach start NAME)"))
        return
    try:
        demo = recorded.demonstration()
    except TeachError as exc:
        _reply(query_, key, False, _error("bad_request", str(exc)))
        return
    log.info("teach: %r recorded, %d samples", demo.name, demo.times.size)
    _reply(query_, key, True, encode(demo))


def on_guide(service: RobotService, query_: zenoh.Query) -> None:
    """Queue a path for the simulated hand; the worker answers (``robot/guide``)."""
    key = service.topics.robot_guide()
    raw = query_.payload.to_bytes() if query_.payload is not None else b""
    msg = service.decode(raw, DemonstrationMsg, key)
    if not isinstance(service.driver, PlaybackDriver):
        text = f"guide: backend {service.config.backend!r} is a real arm: guide it by hand"
        _reply(query_, key, False, _error("bad_request", text))
    elif not isinstance(msg, DemonstrationMsg):
        _reply(query_, key, False, _error("bad_request", service.core.error or "bad request"))
    elif msg.gripper is not None and bool(np.any(msg.gripper < 0.0)):
        _reply(query_, key, False, _error("bad_request", "guide: gripper openings are ≥ 0 m"))
    else:
        with service.lock:
            job = service.core.guide_job(msg.name, ToolTrajectory.of(msg), query_)
        service.enqueue(job)
