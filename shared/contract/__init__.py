"""The message contract every service shares: messages, codec, topics and session helpers.

This package imports no Zenoh: :mod:`shared.contract.session` does, and only services load it.
"""

from __future__ import annotations

from .codec import DecodeError, decode, encode
from .demostore_api import DemoCatalog, DemoDeleted, DemoInfo, DemoRef
from .fields import InvalidMessage
from .messages import (
    AdaptedTrajectory,
    DemonstrationMsg,
    EngineStatus,
    ErrorReply,
    Observation,
    ReferenceEntry,
    ReferencePoses,
    RobotCommand,
    RobotState,
    SceneUpdate,
)
from .robot_api import RobotStatus, TeachStart
from .topics import Topics

#: Every top-level message class, by schema tag (the round-trip test covers each one).
MESSAGE_TYPES: dict[str, type] = {
    cls.SCHEMA: cls
    for cls in (
        SceneUpdate,
        ReferencePoses,
        DemonstrationMsg,
        AdaptedTrajectory,
        EngineStatus,
        RobotState,
        RobotCommand,
        ErrorReply,
        DemoRef,
        DemoCatalog,
        DemoDeleted,
        RobotStatus,
        TeachStart,
    )
}

__all__ = [
    "MESSAGE_TYPES",
    "AdaptedTrajectory",
    "DecodeError",
    "DemoCatalog",
    "DemoDeleted",
    "DemoInfo",
    "DemoRef",
    "DemonstrationMsg",
    "EngineStatus",
    "ErrorReply",
    "InvalidMessage",
    "Observation",
    "ReferenceEntry",
    "ReferencePoses",
    "RobotCommand",
    "RobotState",
    "RobotStatus",
    "SceneUpdate",
    "TeachStart",
    "Topics",
    "decode",
    "encode",
]
