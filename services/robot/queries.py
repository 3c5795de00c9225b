"""The robot's teaching and guiding requests: decoded messages in, replies or refusals out.

Pure functions of the :class:`RobotCore` (no Zenoh, no lock, no driver): the adapter
(service.py) decodes the request, calls them under its lock and encodes what they return; a
refusal is raised as :class:`~shared.service.replies.Refused` and answered as an error reply.
"""

from __future__ import annotations

import logging

import numpy as np

from shared.contract.messages import DemonstrationMsg
from shared.contract.robot_api import TeachStart
from shared.robot import ToolTrajectory
from shared.service.replies import Refused

from .core import Job, RobotCore
from .recorder import Recorder, TeachError

log = logging.getLogger("services.robot")


def teach_start(core: RobotCore, msg: TeachStart) -> None:
    """Start recording (``robot/teach/start``); a running recording is discarded."""
    core.teach_start(msg)
    log.info("teach: recording %r (%d references)", msg.name, len(msg.references))


def teach_stop(core: RobotCore) -> Recorder:
    """End the recording (``robot/teach/stop``): the finished one, or ``not_found``."""
    recorded = core.teach_stop()
    if recorded is None:
        raise Refused("not_found", "no recording (pbd teach start NAME)")
    return recorded


def demonstration(recorded: Recorder) -> DemonstrationMsg:
    """The recording as a demonstration (``bad_request`` if too short or still); no lock
    needed: a finished recording is not written to any more."""
    try:
        demo = recorded.demonstration()
    except TeachError as exc:
        raise Refused("bad_request", str(exc)) from None
    log.info("teach: %r recorded, %d samples", demo.name, demo.times.size)
    return demo


def guide_job(core: RobotCore, msg: DemonstrationMsg, guides: str | None, query: object) -> Job:
    """A job moving the simulated arm along ``msg`` (``robot/guide``), answered by the worker
    through ``query``. ``guides`` is None for a backend with a simulated hand, else why not."""
    if guides is not None:
        raise Refused("bad_request", guides)
    if msg.gripper is not None and bool(np.any(msg.gripper < 0.0)):
        raise Refused("bad_request", "guide: gripper openings are ≥ 0 m")
    return core.guide_job(msg.name, ToolTrajectory.of(msg), query)
