"""Which schema travels on which key: the contract's table, checked against deploy/services.yaml.

docs/messages.md lists the same keys for people; this module is the one a test reads, so the
declarative service list cannot drift from the messages the code sends.
"""

from __future__ import annotations

from dataclasses import dataclass

from .demostore_api import DemoCatalog, DemoDeleted, DemoRef
from .messages import (
    AdaptedTrajectory,
    DemonstrationMsg,
    EngineStatus,
    ReferencePoses,
    RobotCommand,
    RobotState,
    SceneUpdate,
)
from .robot_api import RobotStatus, TeachStart
from .topics import Topics


@dataclass(frozen=True)
class QuerySchemas:
    """A queryable's request schema (None: the request has no payload) and reply schema."""

    request: str | None
    reply: str


def stream_schemas(topics: Topics) -> dict[str, str]:
    """Every publish/subscribe key of ``topics`` and the schema of its samples."""
    return {
        topics.scene_update(): SceneUpdate.SCHEMA,
        topics.reference_poses(): ReferencePoses.SCHEMA,
        topics.adapted_trajectory(): AdaptedTrajectory.SCHEMA,
        topics.engine_status(): EngineStatus.SCHEMA,
        topics.robot_state(): RobotState.SCHEMA,
        topics.robot_command(): RobotCommand.SCHEMA,
        topics.robot_status(): RobotStatus.SCHEMA,
    }


def query_schemas(topics: Topics) -> dict[str, QuerySchemas]:
    """Every queryable key of ``topics`` with its request and reply schemas."""
    ref, demo = DemoRef.SCHEMA, DemonstrationMsg.SCHEMA
    return {
        topics.engine_load(): QuerySchemas(ref, ref),
        topics.engine_scene(): QuerySchemas(None, SceneUpdate.SCHEMA),
        # Late joiners ask the publication's own key for the current value.
        topics.adapted_trajectory(): QuerySchemas(None, AdaptedTrajectory.SCHEMA),
        topics.engine_status(): QuerySchemas(None, EngineStatus.SCHEMA),
        topics.demostore("put"): QuerySchemas(demo, ref),
        topics.demostore("get"): QuerySchemas(ref, demo),
        topics.demostore("list"): QuerySchemas(None, DemoCatalog.SCHEMA),
        topics.demostore("delete"): QuerySchemas(ref, DemoDeleted.SCHEMA),
        # The simulated world of perception's synthetic camera (docs/perception.md).
        topics.sim_world(): QuerySchemas(None, SceneUpdate.SCHEMA),
        topics.sim_world_set(): QuerySchemas(SceneUpdate.SCHEMA, SceneUpdate.SCHEMA),
        # The robot service (services/robot): status for late joiners, teaching, the sim hand.
        topics.robot_status(): QuerySchemas(None, RobotStatus.SCHEMA),
        topics.robot_teach("start"): QuerySchemas(TeachStart.SCHEMA, RobotStatus.SCHEMA),
        topics.robot_teach("stop"): QuerySchemas(None, demo),
        topics.robot_guide(): QuerySchemas(demo, RobotStatus.SCHEMA),
    }
