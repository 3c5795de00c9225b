"""Converters between the wire messages and the engine's data model (:mod:`shared.engine.model`).

Both sides use the same conventions (SI units, poses ``[x, y, z, qx, qy, qz, qw]`` in the robot
base frame), so conversion only copies. Converting to the model can still fail with the engine's
own errors (``InvalidDemonstration``: fewer than 2 samples…): a message is well-formed data, the
model additionally knows what can be adapted.
"""

from __future__ import annotations

from shared.engine.model import Demonstration, Reference, Scene

from .messages import DemonstrationMsg, ReferenceEntry, SceneUpdate


def reference_to_entry(ref: Reference) -> ReferenceEntry:
    """The wire form of an engine reference."""
    return ReferenceEntry(id=ref.id, pose=ref.pose, radius=ref.radius)


def reference_from_entry(entry: ReferenceEntry) -> Reference:
    """The engine reference of a wire entry."""
    return Reference(id=entry.id, pose=entry.pose, radius=entry.radius)


def demonstration_to_msg(demo: Demonstration, version: int = 0) -> DemonstrationMsg:
    """The message carrying ``demo``; ``version`` 0 means not stored yet.

    Extras that are all empty records (the model's default) travel as an empty tuple.
    """
    extras = demo.extras if any(demo.extras) else ()
    return DemonstrationMsg(
        name=demo.name,
        times=demo.times,
        poses=demo.poses,
        references=tuple(reference_to_entry(r) for r in demo.references),
        gripper=demo.gripper,
        extras=tuple(dict(e) for e in extras),
        version=version,
    )


def demonstration_from_msg(msg: DemonstrationMsg) -> Demonstration:
    """The engine demonstration of a message (the store version is not part of the model)."""
    return Demonstration(
        name=msg.name,
        times=msg.times,
        poses=msg.poses,
        references=tuple(reference_from_entry(e) for e in msg.references),
        gripper=msg.gripper,
        extras=msg.extras,
    )


def scene_to_msg(scene: Scene, source_time: float, seq: int) -> SceneUpdate:
    """The update announcing ``scene``, observed at ``source_time`` [s] as update ``seq``."""
    return SceneUpdate(
        references=tuple(reference_to_entry(r) for r in scene.references.values()),
        source_time=source_time,
        seq=seq,
        robot_start=scene.robot_start,
        obstacles=tuple(reference_to_entry(o) for o in scene.obstacles),
    )


def scene_from_msg(msg: SceneUpdate) -> Scene:
    """The engine scene of an update (its time and sequence number stay with the message)."""
    return Scene.of(
        [reference_from_entry(e) for e in msg.references],
        robot_start=msg.robot_start,
        obstacles=[reference_from_entry(o) for o in msg.obstacles],
    )
