"""The robot service's status and teaching messages (besides ``RobotState``/``RobotCommand``).

- ``robot/status`` (published on every change and at 1 Hz, and a queryable for late joiners):
  :class:`RobotStatus`, what the arm is doing and what the service refused;
- ``robot/teach/start``: request :class:`TeachStart`, reply ``RobotStatus`` (recording);
- ``robot/teach/stop``: empty request, reply the recorded
  :class:`~shared.contract.messages.DemonstrationMsg` (version 0: not stored yet; the caller
  stores it in the demostore);
- ``robot/guide``: request a ``DemonstrationMsg`` used as a path (times, tool poses, gripper;
  its references are ignored), reply ``RobotStatus`` once the simulated hand moves the arm.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

from . import fields as f
from .fields import Array, InvalidMessage
from .limits import MAX_ERROR_KINDS, MAX_OBSTACLES, MAX_REFERENCES
from .messages import ReferenceEntry, digest_field


def _set(obj: object, name: str, value: Any) -> None:
    object.__setattr__(obj, name, value)


def _optional_text(obj: object, name: str) -> None:
    value = getattr(obj, name)
    if value is not None:
        _set(obj, name, f.text(value, name, allow_empty=True))


@dataclass(frozen=True, eq=False)
class RobotStatus:
    """What the robot service is doing: motion, task, trajectory, recording, refusals.

    ``motion`` is the driver's (``idle``, ``executing``, ``finished``, ``stopped``,
    ``watchdog``, ``fault``: a real arm's error state, the reason in ``error``, cleared only by
    a ``recover`` command); ``task`` says who started the motion: ``execute`` (a ``robot/command``),
    ``follow`` (a converged trajectory, with ``--follow``) or ``guide`` (the simulated hand).
    ``errors`` counts refused inputs by kind (``decode``, ``unknown_trajectory``,
    ``infeasible``, ``superseded``, ``watchdog``, ``bad_request``); ``error`` is the last
    refusal's one-line message.
    """

    SCHEMA: ClassVar[str] = "pbd.robot_status/1"
    MOTIONS: ClassVar[tuple[str, ...]] = (
        "idle",
        "executing",
        "finished",
        "stopped",
        "watchdog",
        "fault",
    )
    TASKS: ClassVar[tuple[str, ...]] = ("execute", "follow", "guide")

    motion: str
    source_time: float  # [s] Unix time of this status
    backend: str
    task: str | None = None
    demo_name: str | None = None  # the trajectory being (or last) executed
    scene_seq: int | None = None  # ... and the scene it answers
    progress: float | None = None  # [s] trajectory time reached
    duration: float | None = None  # [s] of that trajectory
    teaching: str | None = None  # name of the demonstration being recorded, None: not recording
    command_seq: int | None = None  # seq of the last robot/command handled
    started_by: int | None = None  # seq of the execute command that started the motion
    error: str | None = None
    errors: Mapping[str, int] = field(default_factory=dict)
    # What runs (or ran last), optional, added in version 1 (shared.contract.lineage): the
    # executed trajectory's seq and digest, the digest the execute command approved (the same
    # unless it was joined to a newer trajectory of the approved one's lineage), its end pose.
    trajectory_seq: int | None = None
    digest: str | None = None
    approved: str | None = None
    end_pose: Array | None = None  # (7,) the executed trajectory's last pose, world frame
    # Optional, added in version 1: when ``error`` was refused (Unix time [s]), and per obstacle
    # the smallest distance [m] between the whole arm and it over the executed trajectory.
    error_time: float | None = None
    clearances: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        _set(self, "motion", f.choice(self.motion, self.MOTIONS, "motion"))
        if self.task is not None:
            _set(self, "task", f.choice(self.task, self.TASKS, "task"))
        _set(self, "source_time", f.real(self.source_time, "source_time", minimum=0.0))
        _set(self, "backend", f.text(self.backend, "backend"))
        for name in ("demo_name", "teaching"):
            if getattr(self, name) is not None:
                _set(self, name, f.name(getattr(self, name), name))
        _optional_text(self, "error")
        for name in ("scene_seq", "command_seq", "started_by"):
            if getattr(self, name) is not None:
                _set(self, name, f.integer(getattr(self, name), name))
        for name in ("progress", "duration"):
            if getattr(self, name) is not None:
                _set(self, name, f.real(getattr(self, name), name))
        if self.trajectory_seq is not None:
            _set(self, "trajectory_seq", f.integer(self.trajectory_seq, "trajectory_seq"))
        for name in ("digest", "approved"):
            if getattr(self, name) is not None:
                _set(self, name, digest_field(getattr(self, name), name))
        if self.end_pose is not None:
            _set(self, "end_pose", f.poses(self.end_pose, "end_pose", rows=False))
        if self.error_time is not None:
            _set(self, "error_time", f.real(self.error_time, "error_time", minimum=0.0))
        if len(self.clearances) > MAX_OBSTACLES:
            raise InvalidMessage(f"clearances: {len(self.clearances)}, at most {MAX_OBSTACLES}")
        distances = {
            f.ident(k, "clearances key"): f.real(v, f"clearances[{k!r}]")
            for k, v in dict(self.clearances).items()
        }
        _set(self, "clearances", distances)
        if len(self.errors) > MAX_ERROR_KINDS:
            raise InvalidMessage(f"errors: {len(self.errors)} kinds, at most {MAX_ERROR_KINDS}")
        counts = {
            f.text(k, "errors key"): f.integer(v, f"errors[{k!r}]")
            for k, v in dict(self.errors).items()
        }
        _set(self, "errors", counts)


@dataclass(frozen=True, eq=False)
class TeachStart:
    """Start recording a demonstration ``name`` of the robot's own state stream.

    ``references`` are the scene's references at this moment (from the engine's scene or a
    file), stored with the demonstration so that the engine knows what the motion relates to.
    """

    SCHEMA: ClassVar[str] = "pbd.teach_start/1"

    name: str
    references: tuple[ReferenceEntry, ...]
    source_time: float  # [s]

    def __post_init__(self) -> None:
        _set(self, "name", f.name(self.name, "name"))
        refs = f.records(self.references, ReferenceEntry, "references", most=MAX_REFERENCES)
        _set(self, "references", refs)
        _set(self, "source_time", f.real(self.source_time, "source_time", minimum=0.0))
