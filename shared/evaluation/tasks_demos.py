"""Deterministic demonstrations and scenes of the paper's Experiment 2 (Section IV-A, Figs. 4–6).

All poses are in a robot base frame with z up, positions in metres, quaternions ``[x, y, z, w]``.
The tool points down (its z axis along −z of the base). Reference frames are upright (z up) and
turned only about the vertical, so that "rotated about the vertical" is a yaw of the frame.
Samples are uniform in time (``DT`` apart); how densely a part is sampled says how slowly it was
demonstrated, which the engine turns into stiffer links (IV-B: slow, precise parts hold together).

- **T2, bow and arrowhead** (:func:`bow_and_arrow`): from the start the tool flies a bow (an arc
  20 cm high in the middle) to just above a ``target`` (radius 3 cm), then draws, slowly, a V
  (an arrowhead 6 cm long and 6 cm wide, pointing along the target's x axis) 4 cm above the
  target's centre, i.e. 1 cm above its bounding sphere. 35 % of the samples are the bow, 65 %
  the arrowhead. :func:`bow_scene`: the target moved 20 cm along y, raised 8 cm and turned 60°
  about the vertical through its centre; the robot start unchanged.
- **T3, ironing** (:func:`ironing`): from the start down to an ``iron`` (radius 6 cm), grasp
  (gripper 0 → 1), lift and carry it to a ``board`` (radius 8.75 cm, so that the default
  d_max = 4·r = 0.35 m as in the paper, IV-B), iron three strokes back and forth along the
  board's x axis (±8 cm, 7 cm above the board's centre, 2 cm apart sideways), lift, carry the
  iron back, put it down where it was and release (gripper 1 → 0), and rise. The strokes take
  45 % of the time. :func:`ironing_scene`: the iron moved 10 cm and turned 30°, the board moved
  15 cm, raised 5 cm and turned 45°.
- **T4, obstacle** (:func:`obstacle_for`): the T2 demonstration adapted to the T2 scene, and then
  a sphere (radius 4 cm) put into the way: its centre 1.5 cm below the adapted bow's highest
  sample, so the bow runs through it until the engine pushes it out.

Index ranges of the characteristic parts (the arrowhead, the strokes, the grasp and release
samples) are returned with the demonstrations so that the measurements in
:mod:`shared.evaluation.experiment2` need no thresholds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import PchipInterpolator
from scipy.spatial.transform import Rotation

from shared.engine.model import Demonstration, Reference, Scene

Array = NDArray[np.float64]

#: Sampling period of the generated demonstrations [s].
DT = 0.02
_DOWN = Rotation.from_euler("x", 180.0, degrees=True)


@dataclass(frozen=True)
class Task:
    """A generated demonstration, the scene it is adapted to, and its characteristic parts.

    Attributes:
        demo: the demonstration (duplicate-free, so sample indices survive the engine's filter).
        scene: the new situation.
        parts: name → (start, stop) sample index range of a part that should move rigidly with
            the reference ``anchors[name]`` (the arrowhead with the target, strokes with the
            board, grasp and release with the iron).
        anchors: name → reference id of each part.
    """

    demo: Demonstration
    scene: Scene
    parts: dict[str, tuple[int, int]]
    anchors: dict[str, str]


def upright(xyz: tuple[float, float, float], yaw_deg: float = 0.0) -> Array:
    """A reference pose at ``xyz`` [m], z up, turned ``yaw_deg`` about the vertical."""
    quat = Rotation.from_euler("z", yaw_deg, degrees=True).as_quat()
    return np.concatenate((np.asarray(xyz, dtype=np.float64), quat))


def moved(ref: Reference, shift: tuple[float, float, float], yaw_deg: float) -> Reference:
    """``ref`` shifted by ``shift`` [m] and turned ``yaw_deg`` about the vertical through it."""
    turn = Rotation.from_euler("z", yaw_deg, degrees=True)
    quat = (turn * Rotation.from_quat(ref.pose[3:])).as_quat()
    return Reference(ref.id, np.concatenate((ref.pose[:3] + np.asarray(shift), quat)), ref.radius)


def _tool_poses(positions: Array, yaw_deg: Array) -> Array:
    rot = Rotation.from_euler("z", yaw_deg[:, None], degrees=True) * _DOWN
    return np.concatenate((positions, rot.as_quat()), axis=1)


def _polyline(points: Array, n: int) -> Array:
    """``n`` samples at constant speed along the straight segments through ``points`` (k, 3)."""
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    s = np.concatenate(([0.0], np.cumsum(seg)))
    u = np.linspace(0.0, s[-1], n)
    return np.stack([np.interp(u, s, points[:, k]) for k in range(3)], axis=1)


# -- T2 ---------------------------------------------------------------------------------------


def bow_and_arrow(n: int = 300) -> Task:
    """T2: a bow from the start to the target and an arrowhead drawn above it (``n`` ≥ 40)."""
    if n < 40:
        raise ValueError(f"n must be at least 40, got {n}")
    target = Reference("target", upright((0.55, 0.10, 0.05)), 0.03)
    start = np.array([0.30, -0.30, 0.25])
    centre = target.pose[:3]
    # The arrowhead in the target's frame: from the left wing to the tip (+x) to the right wing.
    wing_l, tip, wing_r = (
        centre + np.array(v) for v in ((-0.03, 0.03, 0.04), (0.03, 0, 0.04), (-0.03, -0.03, 0.04))
    )
    n_bow = round(0.35 * n)
    n_arrow = n - n_bow
    # The bow: a straight line from the start to above the left wing, lifted by a half sine
    # (0.2 m at its middle); it ends 1 cm above the wing and the arrow descends onto it.
    s = np.linspace(0.0, 1.0, n_bow, endpoint=False)
    above = wing_l + np.array([0.0, 0.0, 0.01])
    bow = start + s[:, None] * (above - start) + 0.2 * np.sin(np.pi * s)[:, None] * [0, 0, 1]
    arrow = _polyline(np.stack((above, wing_l, tip, wing_r)), n_arrow)
    positions = np.concatenate((bow, arrow))
    # The tool turns 30° about the vertical during the bow and keeps that heading for the arrow.
    yaw = np.concatenate((30.0 * s, np.full(n_arrow, 30.0)))
    demo = Demonstration(
        name="T2_bow_arrow",
        times=DT * np.arange(n, dtype=np.float64),
        poses=_tool_poses(positions, yaw),
        references=(target,),
    )
    scene = Scene.of([moved(target, (0.0, 0.20, 0.08), 60.0)], demo.poses[0])
    # The arrowhead proper: from the wing on (the descent of 1 cm before it is the approach).
    first = n_bow + int(np.flatnonzero(arrow[:, 2] <= wing_l[2] + 1e-12)[0])
    return Task(demo, scene, {"arrowhead": (first, n)}, {"arrowhead": "target"})


# -- T3 ---------------------------------------------------------------------------------------


def ironing(n: int = 400) -> Task:
    """T3: pick the iron, iron three strokes on the board, put the iron back (``n`` ≥ 80)."""
    if n < 80:
        raise ValueError(f"n must be at least 80, got {n}")
    iron = Reference("iron", upright((0.40, -0.35, 0.06)), 0.06)
    board = Reference("board", upright((0.55, 0.30, 0.02)), 0.0875)
    grasp = iron.pose[:3] + np.array([0.0, 0.0, 0.06])  # the handle, on top of the iron
    b = board.pose[:3]
    h = 0.07  # tool height above the board's centre while ironing
    strokes = [b + np.array([x, y, h]) for y in (0.0, 0.02, -0.02) for x in (-0.08, 0.08)]
    strokes.append(b + np.array([-0.08, 0.0, h]))
    # Via points: position, tool yaw [deg], gripper, share of the time. The strokes take 45 %.
    via: list[tuple[Array, float, float, float]] = [
        (np.array([0.35, 0.0, 0.35]), 0.0, 0.0, 0.0),
        (grasp + np.array([0.0, 0.0, 0.12]), 0.0, 0.0, 0.08),
        (grasp, 0.0, 0.0, 0.13),  # at the handle: grasp
        (grasp + np.array([0.0, 0.0, 0.001]), 0.0, 1.0, 0.15),
        (grasp + np.array([0.02, 0.05, 0.15]), 10.0, 1.0, 0.21),
        (strokes[0] + np.array([0.0, 0.0, 0.10]), 0.0, 1.0, 0.27),
    ]
    t_strokes = np.linspace(0.30, 0.75, len(strokes))
    via += [(p, 0.0, 1.0, float(t)) for p, t in zip(strokes, t_strokes, strict=True)]
    via += [
        (strokes[-1] + np.array([0.0, 0.0, 0.10]), 0.0, 1.0, 0.79),
        (grasp + np.array([0.02, 0.05, 0.15]), 10.0, 1.0, 0.86),
        (grasp + np.array([0.0, 0.0, 0.001]), 0.0, 1.0, 0.91),  # put down where it was: release
        (grasp + np.array([0.0, 0.0, 0.002]), 0.0, 0.0, 0.93),
        (grasp + np.array([0.0, 0.0, 0.12]), 0.0, 0.0, 1.0),
    ]
    share = np.array([v[3] for v in via])
    u = np.linspace(0.0, 1.0, n)
    # PCHIP: smooth, no overshoot (the strokes stay on the board); a 0.1 mm drift keeps the
    # grasp and release samples distinct, so the zero-distance filter drops nothing (IV-A).
    positions = PchipInterpolator(share, np.stack([v[0] for v in via]), axis=0)(u)
    positions[:, 2] += 1e-4 * u
    yaw = np.interp(u, share, [v[1] for v in via])
    gripper = np.where(np.interp(u, share, [v[2] for v in via]) > 0.5, 1.0, 0.0)
    demo = Demonstration(
        name="T3_ironing",
        times=DT * np.arange(n, dtype=np.float64),
        poses=_tool_poses(positions, yaw),
        references=(iron, board),
        gripper=gripper,
    )
    scene = Scene.of(
        [moved(iron, (0.05, -0.0866, 0.0), 30.0), moved(board, (0.0, 0.15, 0.05), 45.0)],
        demo.poses[0],
    )
    on_board = np.flatnonzero((u >= t_strokes[0]) & (u <= t_strokes[-1]))
    change = np.flatnonzero(np.diff(gripper) != 0) + 1  # first sample of the new value
    parts = {
        "strokes": (int(on_board[0]), int(on_board[-1]) + 1),
        "grasp": (int(change[0]) - 1, int(change[0]) + 1),
        "release": (int(change[1]) - 1, int(change[1]) + 1),
    }
    return Task(demo, scene, parts, {"strokes": "board", "grasp": "iron", "release": "iron"})


# -- T4 ---------------------------------------------------------------------------------------


def obstacle_for(adapted: Array, radius: float = 0.04) -> Reference:
    """T4's obstacle for an adapted trajectory's positions (n, 3): a sphere of ``radius`` [m]
    centred 1.5 cm below its highest sample, i.e. squarely in the way of the bow."""
    top = adapted[int(np.argmax(adapted[:, 2]))]
    centre = top - np.array([0.0, 0.0, 0.015])
    return Reference(
        "obstacle", upright((float(centre[0]), float(centre[1]), float(centre[2]))), radius
    )
