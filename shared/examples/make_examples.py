"""Generate the bundled example: a table-top pick-and-place and a scene with the cup moved.

``pick_place.json`` (pbd.demonstration/1): the tool starts above the table, approaches a ``cup``,
descends onto it, closes the gripper (0.0 open → 1.0 closed), lifts it, carries it to a ``tray``,
sets it down, opens the gripper and retreats. ``pick_place_moved.json`` (pbd.scene/1): the cup
15 cm away and turned 90° about the vertical, the tray where it was, the robot starting a little
elsewhere.

Frame: the robot base, z up, the table top at z = 0; metres, seconds, quaternions xyzw. The tool
points down (its z axis along −z) and turns about the vertical to match the cup. Samples at
50 Hz; every segment follows a minimum-jerk profile (a smooth, human-like start and stop).

Run ``python -m shared.examples.make_examples [DIR]`` to (re)write the two files; the output is
deterministic, so regenerating leaves the committed files unchanged.
"""

from __future__ import annotations

import itertools
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from shared.engine.model import Demonstration, Reference, Scene
from shared.formats import write_demonstration, write_scene

RATE = 50.0  # samples per second [Hz]

CUP_RADIUS = 0.045  # bounding sphere of a 9 cm tall cup [m]
TRAY_RADIUS = 0.06  # bounding sphere of a small tray [m]
CUP = (0.50, -0.15, 0.045)  # centre of the cup's bounding sphere [m]
CUP_YAW = 30.0  # [deg]
TRAY = (0.42, 0.22, 0.015)
TRAY_YAW = 0.0
START = (0.45, 0.0, 0.35)  # the simulated arm rests here (services/robot)
# The tool's yaw relative to the object it holds [deg]: 180° puts the start at the simulated arm's
# rest orientation (tool down, its x axis along −x of the base); a parallel gripper grasps the
# same either way.
TOOL_YAW = 180.0

# The moved scene: the cup 15 cm away (9 cm in x, 12 cm in y) and turned 90°.
MOVED_CUP = (CUP[0] + 0.09, CUP[1] + 0.12, CUP[2])
MOVED_CUP_YAW = CUP_YAW + 90.0
MOVED_START = (0.43, 0.03, 0.36)
MOVED_START_YAW = TOOL_YAW + 10.0


def object_pose(xyz: tuple[float, float, float], yaw_deg: float) -> list[float]:
    """An upright object at ``xyz`` [m] turned ``yaw_deg`` about the vertical."""
    half = math.radians(yaw_deg) / 2.0
    return [*xyz, 0.0, 0.0, math.sin(half), math.cos(half)]


def tool_pose(xyz: tuple[float, float, float], yaw_deg: float) -> list[float]:
    """The tool at ``xyz`` [m] pointing down, turned ``yaw_deg`` about the vertical.

    Rz(ψ)·Rx(π) as a quaternion is [cos ψ/2, sin ψ/2, 0, 0] (xyzw).
    """
    half = math.radians(yaw_deg) / 2.0
    return [*xyz, math.cos(half), math.sin(half), 0.0, 0.0]


def _above(xyz: tuple[float, float, float], dz: float) -> tuple[float, float, float]:
    return (xyz[0], xyz[1], xyz[2] + dz)


@dataclass(frozen=True)
class Waypoint:
    """Where a segment ends, how long it takes [s] and what the samples on it are labelled.

    The first waypoint is only where the first segment begins; its duration and phase are unused.
    """

    xyz: tuple[float, float, float]
    yaw: float  # [deg]
    gripper: float
    duration: float
    phase: str


# The task. The grasp is 1.5 cm above the cup's centre; the cup is set down when its bottom
# (grasp − 6 cm) meets the top of the tray (3 cm).
WAYPOINTS = (
    Waypoint(START, TOOL_YAW, 0.0, 0.0, "start"),
    Waypoint(_above(CUP, 0.12), TOOL_YAW + CUP_YAW, 0.0, 1.2, "approach"),
    Waypoint(_above(CUP, 0.015), TOOL_YAW + CUP_YAW, 0.0, 0.7, "approach"),
    Waypoint(_above(CUP, 0.015), TOOL_YAW + CUP_YAW, 1.0, 0.4, "grasp"),
    Waypoint(_above(CUP, 0.14), TOOL_YAW + CUP_YAW, 1.0, 0.6, "carry"),
    Waypoint(_above(TRAY, 0.16), TOOL_YAW + TRAY_YAW, 1.0, 1.3, "carry"),
    Waypoint(_above(TRAY, 0.075), TOOL_YAW + TRAY_YAW, 1.0, 0.6, "place"),
    Waypoint(_above(TRAY, 0.075), TOOL_YAW + TRAY_YAW, 0.0, 0.4, "release"),
    Waypoint(_above(TRAY, 0.18), TOOL_YAW + TRAY_YAW, 0.0, 0.6, "retreat"),
)


def min_jerk(tau: float) -> float:
    """The minimum-jerk profile 10τ³ − 15τ⁴ + 6τ⁵ on τ ∈ [0, 1]."""
    return tau**3 * (10.0 - 15.0 * tau + 6.0 * tau * tau)


def _sample(t: float) -> tuple[list[float], float, str]:
    """Tool pose, gripper and phase at time ``t`` [s]."""
    begin = 0.0
    for prev, way in itertools.pairwise(WAYPOINTS):
        end = begin + way.duration
        if t <= end + 1e-9 or way is WAYPOINTS[-1]:
            s = min_jerk(min(max((t - begin) / way.duration, 0.0), 1.0))
            xyz = tuple(a + s * (b - a) for a, b in zip(prev.xyz, way.xyz, strict=True))
            yaw = prev.yaw + s * (way.yaw - prev.yaw)
            gripper = prev.gripper + s * (way.gripper - prev.gripper)
            # Micrometre positions: what a robot reports, and a file a person can read.
            pos = (round(xyz[0], 6), round(xyz[1], 6), round(xyz[2], 6))
            return tool_pose(pos, yaw), round(gripper, 6), way.phase
        begin = end
    raise AssertionError("unreachable: the last segment takes every later time")


def pick_place() -> Demonstration:
    """The demonstrated pick-and-place (291 samples over 5.8 s)."""
    total = sum(w.duration for w in WAYPOINTS)
    n = round(total * RATE) + 1
    times, poses, gripper, extras = [], [], [], []
    for i in range(n):
        t = i / RATE
        pose, g, phase = _sample(t)
        times.append(t)
        poses.append(pose)
        gripper.append(g)
        extras.append({"phase": phase})
    references = (
        Reference("cup", np.array(object_pose(CUP, CUP_YAW)), CUP_RADIUS),
        Reference("tray", np.array(object_pose(TRAY, TRAY_YAW)), TRAY_RADIUS),
    )
    return Demonstration(
        name="pick_place",
        times=np.array(times),
        poses=np.array(poses),
        references=references,
        gripper=np.array(gripper),
        extras=tuple(extras),
    )


def pick_place_moved() -> Scene:
    """The new situation: cup moved and turned, tray unchanged, a slightly different start."""
    return Scene.of(
        [
            Reference("cup", np.array(object_pose(MOVED_CUP, MOVED_CUP_YAW)), CUP_RADIUS),
            Reference("tray", np.array(object_pose(TRAY, TRAY_YAW)), TRAY_RADIUS),
        ],
        robot_start=np.array(tool_pose(MOVED_START, MOVED_START_YAW)),
    )


def write_examples(directory: Path) -> tuple[Path, Path]:
    """Write ``pick_place.json`` and ``pick_place_moved.json`` into ``directory``."""
    demo_path = directory / "pick_place.json"
    scene_path = directory / "pick_place_moved.json"
    write_demonstration(pick_place(), demo_path)
    write_scene(pick_place_moved(), scene_path)
    return demo_path, scene_path


def main(argv: list[str] | None = None) -> int:
    """``python -m shared.examples.make_examples [DIR]`` (default: beside this script)."""
    args = sys.argv[1:] if argv is None else argv
    directory = Path(args[0]) if args else Path(__file__).parent
    for path in write_examples(directory):
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
