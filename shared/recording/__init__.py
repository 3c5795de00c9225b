"""Rerun recordings of a run: one recording id per run, one ``.rrd`` file per service.

A pure library (no Zenoh): services open a :class:`Recorder` with :func:`open_recording` and hand
it to the loggers of what they own (:class:`EngineLogger`, :class:`RobotLogger`,
:class:`CameraLogger`). Entity paths and timelines are in :mod:`shared.recording.paths`;
docs/recording.md describes what is recorded where and what it costs.
"""

from .blueprint import default_blueprint
from .camera import CameraLogger, project_points
from .engine import EngineLogger
from .recorder import (
    APPLICATION_ID,
    Recorder,
    latest_run,
    new_run_id,
    open_recording,
    recording_id,
    rerun_disabled,
)
from .robot import BUNDLED_URDF, RobotLogger

__all__ = [
    "APPLICATION_ID",
    "BUNDLED_URDF",
    "CameraLogger",
    "EngineLogger",
    "Recorder",
    "RobotLogger",
    "default_blueprint",
    "latest_run",
    "new_run_id",
    "open_recording",
    "project_points",
    "recording_id",
    "rerun_disabled",
]
