"""Every Zenoh key expression of the system, built under one prefix (default ``"pbd"``).

Services take a :class:`Topics` and call its methods; no key string is written anywhere else, so
moving the whole system under another prefix (two robots on one network: ``"pbd/cell1"``) is one
argument. The tree (docs/messages.md lists who publishes and who subscribes)::

    <prefix>/scene/update                  SceneUpdate          publish
    <prefix>/perception/references         ReferencePoses       publish
    <prefix>/engine/trajectory             AdaptedTrajectory    publish, and queryable (latest)
    <prefix>/engine/status                 EngineStatus         publish, and queryable (latest)
    <prefix>/engine/control/load           DemoRef → DemoRef    queryable
    <prefix>/engine/scene                  → SceneUpdate        queryable (the current scene)
    <prefix>/demostore/{put,get,list,delete}                    queryables
    <prefix>/robot/state                   RobotState           publish
    <prefix>/robot/command                 RobotCommand         publish
    <prefix>/robot/status                  RobotStatus          publish, and queryable (latest)
    <prefix>/robot/teach/{start,stop}      TeachStart → RobotStatus, → DemonstrationMsg
    <prefix>/robot/guide                   DemonstrationMsg → RobotStatus  queryable (sim only)
    <prefix>/sim/world                     → SceneUpdate        queryable (the simulated world)
    <prefix>/sim/world/set                 SceneUpdate → SceneUpdate  queryable (move objects)
    <prefix>/alive/<service>               liveliness token
    <prefix>/launcher/restarting/<service> liveliness token of the launcher while it restarts one
"""

from __future__ import annotations

import re
from dataclasses import dataclass

DEFAULT_PREFIX = "pbd"

#: The demostore's operations, one queryable each.
DEMOSTORE_OPS = ("put", "get", "list", "delete")

#: The robot service's teaching operations, one queryable each.
TEACH_OPS = ("start", "stop")

# A chunk is non-empty and free of Zenoh's wildcard and reserved characters.
_CHUNK = re.compile(r"[^/*$?#\s]+")


def _check_chunks(key: str, what: str) -> str:
    if not all(_CHUNK.fullmatch(chunk) for chunk in key.split("/")):
        raise ValueError(
            f"{what} {key!r}: use '/'-separated non-empty chunks without * $ ? # or spaces"
        )
    return key


@dataclass(frozen=True)
class Topics:
    """The key expressions of one system; ``prefix`` is one or more chunks (``"pbd/cell1"``)."""

    prefix: str = DEFAULT_PREFIX

    def __post_init__(self) -> None:
        _check_chunks(self.prefix, "topic prefix")

    def _key(self, *chunks: str) -> str:
        return "/".join((self.prefix, *chunks))

    def scene_update(self) -> str:
        """Scene updates for the engine (from perception or an operator tool)."""
        return self._key("scene", "update")

    def reference_poses(self) -> str:
        """Per-frame reference estimates from perception."""
        return self._key("perception", "references")

    def adapted_trajectory(self) -> str:
        """The engine's current adapted trajectory."""
        return self._key("engine", "trajectory")

    def engine_status(self) -> str:
        """The engine's heartbeat."""
        return self._key("engine", "status")

    def engine_load(self) -> str:
        """Queryable of the engine: load a stored demonstration."""
        return self._key("engine", "control", "load")

    def engine_scene(self) -> str:
        """Queryable of the engine: the scene it adapts to now (for ``pbd scene move``)."""
        return self._key("engine", "scene")

    def demostore(self, op: str) -> str:
        """Queryable of the demostore for operation ``op`` (one of :data:`DEMOSTORE_OPS`)."""
        if op not in DEMOSTORE_OPS:
            raise ValueError(f"demostore operation {op!r}: one of {', '.join(DEMOSTORE_OPS)}")
        return self._key("demostore", op)

    def robot_state(self) -> str:
        """Measured robot state from the driver."""
        return self._key("robot", "state")

    def robot_command(self) -> str:
        """Commands to the robot driver."""
        return self._key("robot", "command")

    def sim_world(self) -> str:
        """Queryable of the simulated world (perception ``--source synthetic``): its objects."""
        return self._key("sim", "world")

    def sim_world_set(self) -> str:
        """Queryable of the simulated world: place objects (``pbd scene move`` in simulation)."""
        return self._key("sim", "world", "set")

    def robot_status(self) -> str:
        """The robot service's status (motion, task, recording, refusals)."""
        return self._key("robot", "status")

    def robot_teach(self, op: str) -> str:
        """Queryable of the robot service: ``start`` or ``stop`` recording a demonstration."""
        if op not in TEACH_OPS:
            raise ValueError(f"teach operation {op!r}: one of {', '.join(TEACH_OPS)}")
        return self._key("robot", "teach", op)

    def robot_guide(self) -> str:
        """Queryable of the robot service: move the simulated arm along a path by hand."""
        return self._key("robot", "guide")

    def alive(self, service: str) -> str:
        """Liveliness token of ``service`` (one chunk, e.g. ``"demostore"``)."""
        if "/" in service:
            raise ValueError(f"service name {service!r}: one chunk, without '/'")
        return self._key("alive", _check_chunks(service, "service name"))

    def alive_any(self) -> str:
        """Liveliness key expression matching every service's token."""
        return self._key("alive", "*")

    def restarting(self, service: str) -> str:
        """The launcher's liveliness token while it restarts ``service`` (one chunk)."""
        if "/" in service:
            raise ValueError(f"service name {service!r}: one chunk, without '/'")
        return self._key("launcher", "restarting", _check_chunks(service, "service name"))

    def restarting_any(self) -> str:
        """Liveliness key expression matching every service the launcher is restarting."""
        return self._key("launcher", "restarting", "*")
