"""The messages every service exchanges: typed, versioned, validated on construction.

Conventions, fixed once for every message:
- SI units: metres, seconds, radians, joules; times are Unix time [s] (``time.time()``) taken at
  the source, so latency can be measured across processes on one clock-synchronised network;
- a pose is ``[x, y, z, qx, qy, qz, qw]`` (quaternion xyzw, as Pinocchio's ``SE3ToXYZQUAT``, Rerun,
  ROS and scipy): a frame's position [m] and orientation in the world frame;
- world = robot base frame, right-handed, unless a field names another frame;
- quaternions within 1e-3 of unit length are renormalised, farther ones refused.

Each class has a ``SCHEMA`` tag ``"pbd.<name>/<version>"``. A change that an old reader would
misread bumps the version; :mod:`shared.contract.codec` refuses versions it does not know. Building
a message with a bad field raises :class:`~shared.contract.fields.InvalidMessage` naming the field,
so an invalid message never exists, here or after decoding. Arrays are read-only float64 copies.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

from . import fields as f
from .fields import Array, InvalidMessage
from .limits import MAX_ERROR_KINDS, MAX_JOINTS, MAX_OBSTACLES, MAX_REFERENCES


def _set(obj: object, name: str, value: Any) -> None:
    # Frozen dataclasses: __post_init__ stores the cleaned value through object.__setattr__.
    object.__setattr__(obj, name, value)


_HEX = frozenset("0123456789abcdef")


def digest_field(value: Any, path: str, *, allow_empty: bool = False) -> str:
    """A SHA-256 digest as 64 lower-case hex characters (``""`` too if ``allow_empty``)."""
    text = f.text(value, path, allow_empty=allow_empty)
    if text and (len(text) != 64 or not set(text) <= _HEX):
        raise InvalidMessage(f"{path}: expected 64 lower-case hex characters (SHA-256)")
    return text


@dataclass(frozen=True, eq=False)
class ReferenceEntry:
    """An object or marker in a scene: its pose and bounding-sphere radius [m]."""

    id: str
    pose: Array  # (7,) in the world frame
    radius: float  # [m], ≥ 0

    def __post_init__(self) -> None:
        _set(self, "id", f.ident(self.id, "id"))
        _set(self, "pose", f.poses(self.pose, f"reference {self.id!r} pose", rows=False))
        _set(self, "radius", f.real(self.radius, f"reference {self.id!r} radius", minimum=0.0))


@dataclass(frozen=True, eq=False)
class LostReference:
    """An object its source has not seen for longer than the source's lost time.

    ``last_seen`` is the Unix time [s] of the last frame it was seen in, None if it was never
    seen (a camera that started with it out of view).
    """

    id: str
    last_seen: float | None = None  # [s]

    def __post_init__(self) -> None:
        _set(self, "id", f.ident(self.id, "id"))
        if self.last_seen is not None:
            where = f"lost {self.id!r} last_seen"
            _set(self, "last_seen", f.real(self.last_seen, where, minimum=0.0))


@dataclass(frozen=True, eq=False)
class SceneUpdate:
    """A new situation for the engine: references now, robot start, extra obstacles."""

    SCHEMA: ClassVar[str] = "pbd.scene_update/1"

    references: tuple[ReferenceEntry, ...]  # ids unique; missing ones keep their demonstrated pose
    source_time: float  # [s] Unix time the scene was observed
    seq: int  # ≥ 0, increases by one per update of a source
    robot_start: Array | None = None  # (7,) start; None: the resting arm's, else the demo's
    obstacles: tuple[ReferenceEntry, ...] = ()  # objects not in the demonstration; they only repel
    # Objects its source (a camera) has lost sight of: their poses here are the last seen ones.
    lost: tuple[LostReference, ...] = ()

    def __post_init__(self) -> None:
        refs = f.records(self.references, ReferenceEntry, "references", most=MAX_REFERENCES)
        _set(self, "references", refs)
        obstacles = f.records(self.obstacles, ReferenceEntry, "obstacles", most=MAX_OBSTACLES)
        _set(self, "obstacles", obstacles)
        lost = f.records(self.lost, LostReference, "lost", most=MAX_REFERENCES + MAX_OBSTACLES)
        _set(self, "lost", lost)
        _set(self, "source_time", f.real(self.source_time, "source_time", minimum=0.0))
        _set(self, "seq", f.integer(self.seq, "seq"))
        if self.robot_start is not None:
            _set(self, "robot_start", f.poses(self.robot_start, "robot_start", rows=False))

    @property
    def objects(self) -> tuple[ReferenceEntry, ...]:
        """Every object of the scene, its references then its obstacles (the engine's scene
        keeps an object the demonstration does not know among the obstacles)."""
        return (*self.references, *self.obstacles)


@dataclass(frozen=True, eq=False)
class Observation:
    """One reference as perception sees it: ``pose`` is required when ``seen``.

    When not seen, ``pose`` is the last known pose, or None if it was never seen. ``stamp``
    (optional, added in version 1) is the source time of the frame ``pose`` was measured in.
    """

    id: str
    seen: bool
    pose: Array | None = None  # (7,) in the world frame
    stamp: float | None = None  # [s] Unix time of the pose's frame; None: never seen/unknown
    lost: bool = False  # not seen for longer than the source's lost time (added in version 1)

    def __post_init__(self) -> None:
        _set(self, "id", f.ident(self.id, "id"))
        _set(self, "seen", f.flag(self.seen, f"observation {self.id!r} seen"))
        _set(self, "lost", f.flag(self.lost, f"observation {self.id!r} lost"))
        if self.lost and self.seen:
            raise InvalidMessage(f"observation {self.id!r} lost: a reference seen is not lost")
        if self.stamp is not None:
            _set(self, "stamp", f.real(self.stamp, f"observation {self.id!r} stamp", minimum=0.0))
        if self.pose is not None:
            _set(self, "pose", f.poses(self.pose, f"observation {self.id!r} pose", rows=False))
        elif self.seen:
            raise InvalidMessage(f"observation {self.id!r} pose: required when seen is true")


@dataclass(frozen=True, eq=False)
class ReferencePoses:
    """Perception's estimate of every tracked reference, one message per camera frame."""

    SCHEMA: ClassVar[str] = "pbd.reference_poses/1"

    observations: tuple[Observation, ...]  # ids unique
    source_time: float  # [s] Unix time the camera frame was taken
    seq: int  # ≥ 0, camera frame counter

    def __post_init__(self) -> None:
        observations = f.records(
            self.observations, Observation, "observations", most=MAX_REFERENCES
        )
        _set(self, "observations", observations)
        _set(self, "source_time", f.real(self.source_time, "source_time", minimum=0.0))
        _set(self, "seq", f.integer(self.seq, "seq"))


def _trajectory(msg: object, times: Any, poses: Any, gripper: Any) -> int:
    """Check and store the (n,) times, (n, 7) poses and (n,) gripper of ``msg``; return n."""
    p = f.poses(poses, "poses", rows=True)
    n = int(p.shape[0])
    t = f.array(times, "times", (None,))
    f.same_length("times", t.shape[0], n, "poses")
    if n and (t[1:] < t[:-1]).any():
        raise InvalidMessage("times: must not decrease")
    _set(msg, "times", t)
    _set(msg, "poses", p)
    if gripper is not None:
        # NaN marks a sample without a gripper value (as in the engine's Demonstration).
        g = f.array(gripper, "gripper", (None,), allow_nan=True)
        f.same_length("gripper", g.shape[0], n, "poses")
        _set(msg, "gripper", g)
    return n


@dataclass(frozen=True, eq=False)
class DemonstrationMsg:
    """A whole demonstration, as stored by the demostore and loaded by the engine.

    ``version`` is assigned by the demostore (1, 2, …); 0 means "not stored yet", and a put
    ignores it. ``extras`` is empty or one plain-data record per sample.
    """

    SCHEMA: ClassVar[str] = "pbd.demonstration/1"
    BULK: ClassVar[bool] = True  # samples: a payload up to limits.MAX_PAYLOAD

    name: str
    times: Array  # (n,) [s], non-decreasing
    poses: Array  # (n, 7) tool-centre-point poses
    references: tuple[ReferenceEntry, ...] = ()
    gripper: Array | None = None  # (n,) [m] opening, NaN where a sample has none
    extras: tuple[Mapping[str, Any], ...] = ()
    version: int = 0

    def __post_init__(self) -> None:
        _set(self, "name", f.name(self.name, "name"))
        n = _trajectory(self, self.times, self.poses, self.gripper)
        refs = f.records(self.references, ReferenceEntry, "references", most=MAX_REFERENCES)
        _set(self, "references", refs)
        extras = tuple(f.plain(e, f"extras[{i}]") for i, e in enumerate(self.extras))
        for i, record in enumerate(extras):
            if not isinstance(record, dict):
                raise InvalidMessage(f"extras[{i}]: expected a map, got {type(record).__name__}")
        if extras:
            f.same_length("extras", len(extras), n, "samples")
        _set(self, "extras", extras)
        _set(self, "version", f.integer(self.version, "version"))


@dataclass(frozen=True, eq=False)
class ReferenceState:
    """One reference a trajectory rests on (samples linked to it) and how current its pose is.

    ``state``: ``current`` (the pose of the scene adapted to), ``lost`` (its source lost sight of
    it: the pose is the last seen one), ``stale`` (a newer scene naming it was refused: the pose
    is behind the world) or ``demonstrated`` (no scene gave it: the demonstrated pose).
    ``since`` is the Unix time [s] it was last seen (``lost``; None: never seen) or of the
    refused scene (``stale``). ``start``/``end`` are the times [s] on the trajectory's ``times``
    of its first and last linked sample: past ``end`` the motion no longer depends on it.
    """

    STATES: ClassVar[tuple[str, ...]] = ("current", "lost", "stale", "demonstrated")

    id: str
    state: str
    since: float | None = None  # [s]
    start: float = 0.0  # [s]
    end: float = 0.0  # [s]

    def __post_init__(self) -> None:
        _set(self, "id", f.ident(self.id, "id"))
        _set(self, "state", f.choice(self.state, self.STATES, f"reference {self.id!r} state"))
        if self.since is not None:
            _set(self, "since", f.real(self.since, f"reference {self.id!r} since", minimum=0.0))
        _set(self, "start", f.real(self.start, f"reference {self.id!r} start"))
        _set(self, "end", f.real(self.end, f"reference {self.id!r} end"))

    @property
    def trusted(self) -> bool:
        """Whether a motion may rest on it: not lost, not stale."""
        return self.state not in ("lost", "stale")


@dataclass(frozen=True, eq=False)
class AdaptedTrajectory:
    """The engine's current answer to a scene: the adapted trajectory and how far it got."""

    SCHEMA: ClassVar[str] = "pbd.adapted_trajectory/1"
    BULK: ClassVar[bool] = True  # samples: a payload up to limits.MAX_PAYLOAD

    demo_name: str
    times: Array  # (n,) [s]
    poses: Array  # (n, 7)
    iteration: int  # integrator steps since the scene changed
    energy: float  # [J, unit masses] kinetic energy of the particle system
    residual: float  # [N or N·m] largest net force or torque on a particle
    converged: bool
    scene_seq: int  # SceneUpdate.seq this trajectory answers
    source_time: float  # [s] SceneUpdate.source_time it answers
    publish_time: float  # [s] Unix time the engine published it
    gripper: Array | None = None  # (n,) as in the demonstration
    # The scene's obstacles it was adapted around: the robot keeps the whole arm clear of them.
    obstacles: tuple[ReferenceEntry, ...] = ()
    # Its lineage (shared.contract.lineage; None from engines that predate it): the engine
    # process's random id, its number in that session, the digest of its converged parent.
    session: str | None = None
    seq: int | None = None  # ≥ 1
    parent: str | None = None  # a digest, or "" for the first ones after a load
    # The references it rests on and their states: the robot refuses to rest a motion on a lost
    # or stale one. Empty from senders that predate the field.
    references: tuple[ReferenceState, ...] = ()
    # The direct solver's figures for this scene (solve mode; None in simulate mode and from
    # engines that predate them): its Newton iterations and wall time [s].
    solve_iterations: int | None = None
    solve_seconds: float | None = None

    def __post_init__(self) -> None:
        _set(self, "demo_name", f.name(self.demo_name, "demo_name"))
        _trajectory(self, self.times, self.poses, self.gripper)
        if self.solve_iterations is not None:
            _set(self, "solve_iterations", f.integer(self.solve_iterations, "solve_iterations"))
        if self.solve_seconds is not None:
            _set(self, "solve_seconds", f.real(self.solve_seconds, "solve_seconds", minimum=0.0))
        obstacles = f.records(self.obstacles, ReferenceEntry, "obstacles", most=MAX_OBSTACLES)
        _set(self, "obstacles", obstacles)
        refs = f.records(self.references, ReferenceState, "references", most=MAX_REFERENCES)
        _set(self, "references", refs)
        if self.session is not None:
            _set(self, "session", f.text(self.session, "session"))
        if self.seq is not None:
            _set(self, "seq", f.integer(self.seq, "seq", minimum=1))
        if self.parent is not None:
            _set(self, "parent", digest_field(self.parent, "parent", allow_empty=True))
        _set(self, "iteration", f.integer(self.iteration, "iteration"))
        _set(self, "energy", f.real(self.energy, "energy", minimum=0.0))
        _set(self, "residual", f.real(self.residual, "residual", minimum=0.0))
        _set(self, "converged", f.flag(self.converged, "converged"))
        _set(self, "scene_seq", f.integer(self.scene_seq, "scene_seq"))
        _set(self, "source_time", f.real(self.source_time, "source_time", minimum=0.0))
        _set(self, "publish_time", f.real(self.publish_time, "publish_time", minimum=0.0))


@dataclass(frozen=True, eq=False)
class EngineStatus:
    """The engine's heartbeat: what it is doing and how often it refused input.

    ``state`` is one of ``"idle"`` (no demonstration), ``"ready"`` (loaded, no scene),
    ``"adapting"``, ``"converged"`` or ``"error"``; ``errors`` counts refused inputs by kind
    (e.g. ``{"decode": 2, "missing_reference": 1}``). ``scenes_received`` counts the scene updates
    that arrived and ``scenes_applied`` those the engine adapted to: latest wins, so a burst of
    updates is applied only in part, the newest one always.
    """

    SCHEMA: ClassVar[str] = "pbd.engine_status/1"
    STATES: ClassVar[tuple[str, ...]] = ("idle", "ready", "adapting", "converged", "error")

    state: str
    iteration: int
    energy: float  # [J]
    converged: bool
    source_time: float  # [s] Unix time of this status
    demo_name: str | None = None
    errors: Mapping[str, int] = field(default_factory=dict)
    scene_seq: int | None = None  # SceneUpdate.seq of the scene being adapted to, None: none yet
    scenes_received: int = 0
    scenes_applied: int = 0
    # The references the current trajectory rests on and their states (lost, stale, ...).
    references: tuple[ReferenceState, ...] = ()

    def __post_init__(self) -> None:
        _set(self, "state", f.choice(self.state, self.STATES, "state"))
        if self.demo_name is not None:
            _set(self, "demo_name", f.name(self.demo_name, "demo_name"))
        _set(self, "iteration", f.integer(self.iteration, "iteration"))
        _set(self, "energy", f.real(self.energy, "energy", minimum=0.0))
        _set(self, "converged", f.flag(self.converged, "converged"))
        _set(self, "source_time", f.real(self.source_time, "source_time", minimum=0.0))
        counts: dict[str, int] = {}
        if len(self.errors) > MAX_ERROR_KINDS:
            raise InvalidMessage(f"errors: {len(self.errors)} kinds, at most {MAX_ERROR_KINDS}")
        for key, count in dict(self.errors).items():
            counts[f.text(key, "errors key")] = f.integer(count, f"errors[{key!r}]")
        _set(self, "errors", counts)
        if self.scene_seq is not None:
            _set(self, "scene_seq", f.integer(self.scene_seq, "scene_seq"))
        _set(self, "scenes_received", f.integer(self.scenes_received, "scenes_received"))
        _set(self, "scenes_applied", f.integer(self.scenes_applied, "scenes_applied"))
        refs = f.records(self.references, ReferenceState, "references", most=MAX_REFERENCES)
        _set(self, "references", refs)


@dataclass(frozen=True, eq=False)
class RobotState:
    """What the robot driver measures, at its control rate.

    ``moving`` (optional, added in version 1) is true while the arm executes a trajectory or is
    guided: its tool pose is then a pose on the way, not a start for the engine.
    """

    SCHEMA: ClassVar[str] = "pbd.robot_state/1"

    joint_positions: Array  # (j,) [rad]
    tool_pose: Array  # (7,) tool centre point in the world (= base) frame
    source_time: float  # [s] Unix time of the measurement
    gripper: float | None = None  # [m] opening, None without a gripper
    moving: bool = False  # executing or guided; False from senders that predate the field

    def __post_init__(self) -> None:
        joints = f.array(self.joint_positions, "joint_positions", (None,))
        if joints.shape[0] > MAX_JOINTS:
            raise InvalidMessage(f"joint_positions: {joints.shape[0]} joints, at most {MAX_JOINTS}")
        _set(self, "joint_positions", joints)
        _set(self, "tool_pose", f.poses(self.tool_pose, "tool_pose", rows=False))
        _set(self, "source_time", f.real(self.source_time, "source_time", minimum=0.0))
        if self.gripper is not None:
            _set(self, "gripper", f.real(self.gripper, "gripper", minimum=0.0))
        _set(self, "moving", f.flag(self.moving, "moving"))


@dataclass(frozen=True, eq=False)
class RobotCommand:
    """Tell the robot to execute an adapted trajectory, to stop, or to recover.

    ``recover`` asks a real arm to clear its error state (a reflex, a lost link: the arm's
    ``RobotStatus.motion`` is ``fault``); the robot never recovers by itself.

    ``execute`` names the trajectory by the demonstration and the scene it answers
    (``demo_name``, ``scene_seq`` of an :class:`AdaptedTrajectory`), so the driver runs exactly
    the trajectory the operator saw, not whatever arrived last. ``digest`` (optional, added in
    version 1, :func:`shared.contract.lineage.trajectory_digest`) and ``trajectory_seq`` (the
    trajectory's ``seq``) pin it down to its content: the robot runs only a trajectory with that
    digest, and joins a running motion only to trajectories of its lineage.
    """

    SCHEMA: ClassVar[str] = "pbd.robot_command/1"
    ACTIONS: ClassVar[tuple[str, ...]] = ("execute", "stop", "recover")

    action: str
    seq: int  # ≥ 0, increases by one per command of a sender
    source_time: float  # [s]
    demo_name: str | None = None
    scene_seq: int | None = None
    digest: str | None = None  # SHA-256 hex of the approved trajectory; None: any with that name
    trajectory_seq: int | None = None  # its AdaptedTrajectory.seq, None: not stamped or not known

    def __post_init__(self) -> None:
        _set(self, "action", f.choice(self.action, self.ACTIONS, "action"))
        _set(self, "seq", f.integer(self.seq, "seq"))
        _set(self, "source_time", f.real(self.source_time, "source_time", minimum=0.0))
        if self.action == "execute" and (self.demo_name is None or self.scene_seq is None):
            raise InvalidMessage("demo_name, scene_seq: required by action 'execute'")
        if self.demo_name is not None:
            _set(self, "demo_name", f.name(self.demo_name, "demo_name"))
        if self.scene_seq is not None:
            _set(self, "scene_seq", f.integer(self.scene_seq, "scene_seq"))
        if self.digest is not None:
            _set(self, "digest", digest_field(self.digest, "digest"))
        if self.trajectory_seq is not None:
            _set(
                self, "trajectory_seq", f.integer(self.trajectory_seq, "trajectory_seq", minimum=1)
            )


@dataclass(frozen=True, eq=False)
class ErrorReply:
    """The payload of every error reply to a query: what went wrong, in one line.

    ``code`` is ``"bad_request"`` (fix the request), ``"not_found"``, ``"busy"`` (retry later)
    or ``"internal"`` (a bug or a broken disk on the service's side).
    """

    SCHEMA: ClassVar[str] = "pbd.error/1"
    CODES: ClassVar[tuple[str, ...]] = ("bad_request", "not_found", "busy", "internal")

    code: str
    message: str

    def __post_init__(self) -> None:
        _set(self, "code", f.choice(self.code, self.CODES, "code"))
        _set(self, "message", f.text(self.message, "message", allow_empty=True))
