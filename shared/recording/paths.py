"""Timeline names and entity paths of every recording, in one place.

Entity paths mirror the Zenoh topic tree (:mod:`shared.contract.topics`) without its prefix, so a
recording reads like the system: ``engine/trajectory/adapted`` in the viewer is what the engine
publishes on ``pbd/engine/trajectory``. Nothing else in the project writes these strings.

Timelines:
- :data:`ITERATION`: the engine's RK4 step counter (a sequence, one row per step);
- :data:`SOURCE_TIME`: the time stamped at the source of the data [s since the Unix epoch], so
  that the engine, the robot and the camera line up although they run in separate processes.
"""

from __future__ import annotations

import re

#: Sequence timeline: engine iterations (RK4 steps since the engine started).
ITERATION = "iteration"
#: Timestamp timeline: source time of the data [s since the Unix epoch].
SOURCE_TIME = "source_time"

# -- engine -----------------------------------------------------------------------------------
ENGINE_ADAPTED = "engine/trajectory/adapted"
ENGINE_DEMONSTRATION = "engine/trajectory/demonstration"
ENGINE_DEMONSTRATION_LABEL = "engine/trajectory/demonstration/label"
ENGINE_FRAMES = "engine/trajectory/frames"
ENGINE_PARTICLES = "engine/particles"
ENGINE_REFERENCE_LINKS = "engine/links/reference"
ENGINE_OBSTACLE_LINKS = "engine/links/obstacle"
ENGINE_ENERGY = "engine/energy"
ENGINE_RESIDUAL = "engine/residual"
ENGINE_EVENTS = "engine/events"

# -- scene ------------------------------------------------------------------------------------
SCENE_REFERENCES = "scene/references"
SCENE_OBSTACLES = "scene/obstacles"

# -- robot ------------------------------------------------------------------------------------
#: Prefix of the URDF model; rerun's URDF importer adds the robot's name below it.
ROBOT = "robot"
#: All joint transforms (named parent/child frames), one entity as in rerun's URDF examples.
ROBOT_JOINTS = "robot/joint_transforms"
ROBOT_TOOL_PATH = "robot/tool_path"
#: Carries the edge from the entity tree's root to the URDF's root link (the base frame).
ROBOT_BASE = "robot/base"
#: Rerun's name of the frame of the entity tree's root: the world, i.e. the robot base.
WORLD_FRAME = "tf#/"

# -- camera -----------------------------------------------------------------------------------
#: Carries the camera pose in the base frame (Transform3D).
CAMERA = "camera"
#: Carries the pinhole (intrinsics, resolution) and the image itself.
CAMERA_IMAGE = "camera/image"
CAMERA_MARKERS = "camera/image/markers"
CAMERA_DEMONSTRATION = "camera/image/demonstration"
CAMERA_ADAPTED = "camera/image/adapted"

# Rerun entity path parts: no '/', no whitespace; escaping would make ids unreadable in the viewer.
_PART = re.compile(r"[A-Za-z0-9_.\-]+")


def reference(ref_id: str) -> str:
    """Entity path of the reference (object, marker) called ``ref_id``."""
    return f"{SCENE_REFERENCES}/{_part(ref_id, 'reference id')}"


def obstacle(obstacle_id: str) -> str:
    """Entity path of the scene obstacle called ``obstacle_id``."""
    return f"{SCENE_OBSTACLES}/{_part(obstacle_id, 'obstacle id')}"


def _part(name: str, what: str) -> str:
    if not _PART.fullmatch(name):
        raise ValueError(f"{what} {name!r}: use letters, digits, '_', '-' or '.' only")
    return name
