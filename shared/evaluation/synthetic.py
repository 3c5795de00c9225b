"""A seeded generator of the paper's grasping series S1–S5 (Section IV-A, Experiment 1).

The paper demonstrated one grasping task T1 "in 5 different ways (series S1 to S5) with 20
repetitions each" on a Kuka LWR with a parallel gripper. Those recordings are not public, so this
module makes human-like stand-ins. Frame: the robot base, z up, the table top at z = 0; poses
``[x, y, z, qx, qy, qz, qw]`` [m] as everywhere in the project.

The scenes (nominal, before the per-demonstration variation below):

- **S1** — a straight, direct grasp. The tool starts at (0.40, −0.20, 0.35) pointing down
  (gripper z-axis along −z, yaw 0); the target object sits at (0.60, 0.15, 0.03), yaw 0.
- **S2** — S1 with the whole scene (start and target) turned +90° about the vertical through the
  robot base, so every pose keeps its distance to the robot.
- **S3** — S1 with only the target turned +90° about its vertical; the grasp orientation follows
  the target, so the gripper turns 90° on the way.
- **S4** — arbitrary 3-D start and target poses, drawn once per seed (a series is repetitions of one
  scenario, as in the paper): positions 0.3–0.8 m from the base (target 0.03–0.30 m high, start
  0.15–0.50 m high, at least 0.25 m apart), target tilted up to 45° from upright, start tool axis up
  to 60° from pointing down, yaws uniform.
- **S5** — S1 with an obstacle (bounding sphere, radius 0.05 m) centred on the straight way, at the
  middle of the transfer from start to pre-grasp (think of the top of a tall object); the
  demonstrator always passes it on the left of the direction of travel.

Every demonstration has the same three phases: a *transfer* from the start pose to a pre-grasp
pose at ``approach_height`` above the target along the target's z-axis ("from above"), the tool
turning from the start orientation to the grasp orientation on the way; a *descent* along that
axis to the grasp pose (tool centre at the target's origin, tool z-axis opposite the target's
z-axis); and a *hold* with the gripper closed. Gripper value: 0 (open) until the tool arrives at the
grasp pose, then 1 (closed).

Human-like variation, drawn independently for each demonstration (:func:`draw_variation`):

- start position offset uniform ±2 cm in x, y and ±1 cm in z; start yaw uniform ±5°;
- target placement offset uniform ±1.5 cm in x, y (it stays on its support); target yaw ±3°;
- obstacle placement offset uniform ±1 cm per axis (S5);
- path shape: a lateral bow ``a·sin(πs)`` (s the path parameter) of amplitude a ~ N(0, 1.5 cm)
  clipped to ±4 cm, horizontal and perpendicular to the transfer; in S5 the bow is widened until
  the path clears the obstacle's sphere by a margin uniform 2–5 cm;
- approach height uniform 6–12 cm;
- speed: each phase follows a minimum-jerk profile ``10τ³ − 15τ⁴ + 6τ⁵``; the transfer at a mean
  speed uniform 0.20–0.35 m/s (duration clipped to 0.8–2.5 s), the descent in 0.4–0.8 s;
- pauses: a hold at the start uniform 0–0.3 s; at the pre-grasp, with probability ½, a pause
  uniform 0.1–0.3 s; a closed-gripper hold at the end uniform 0.15–0.4 s;
- sensor noise, Gaussian, independent per sample: σ = 0.5 mm per position axis and σ = 0.3° per
  axis of a world-frame rotation vector.

Sampling is 100 Hz, so a demonstration has about 150–450 samples. Each demonstration's references
are the ``"target"`` (radius 0.04 m) and, in S5, the ``"obstacle"`` (radius 0.05 m); the start pose
is the first sample. Demonstrations are named ``S<k>/<nn>`` with nn from 01.

Determinism: series ``Sk`` draws from ``numpy.random.default_rng([seed, k])`` and S4's scene from
``default_rng([seed, 0, 4])``, so a series is the same whether generated alone or with the others.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from shared.engine.model import Demonstration, Reference
from shared.engine.pose import quat_conj, quat_exp, quat_log, quat_mul, quat_rotate

Array = NDArray[np.float64]

SERIES = ("S1", "S2", "S3", "S4", "S5")

SAMPLE_RATE = 100.0  # [Hz]
TARGET_RADIUS = 0.04  # [m]
OBSTACLE_RADIUS = 0.05  # [m]
POSITION_NOISE = 0.0005  # [m], σ per axis
ORIENTATION_NOISE = float(np.deg2rad(0.3))  # [rad], σ per axis of the rotation vector

# The tool pointing straight down: a half turn about x (tool z-axis along world −z).
_DOWN = np.array([1.0, 0.0, 0.0, 0.0])
_Z = np.array([0.0, 0.0, 1.0])

_S1_START = np.array([0.40, -0.20, 0.35])
_S1_TARGET = np.array([0.60, 0.15, 0.03])
# The S5 obstacle sits at the middle of the nominal S1 transfer, for the mean approach height [m].
_MEAN_APPROACH_HEIGHT = 0.09


def yaw_quaternion(angle: float) -> Array:
    """Unit quaternion of a rotation by ``angle`` [rad] about the vertical (world z)."""
    return np.array([0.0, 0.0, np.sin(0.5 * angle), np.cos(0.5 * angle)])


def _pose(position: ArrayLike, quaternion: ArrayLike) -> Array:
    return np.concatenate((np.asarray(position, dtype=np.float64), np.asarray(quaternion)))


@dataclass(frozen=True)
class GraspScene:
    """Where a grasp starts, what it grasps and what is in the way.

    Attributes:
        start: (7,) tool pose at the start.
        target: (7,) pose of the target object; it is approached along its z-axis.
        obstacle: (3,) centre of the obstacle's bounding sphere [m], or None.
    """

    start: Array
    target: Array
    obstacle: Array | None = None

    def rotated_about_vertical(self, angle: float) -> GraspScene:
        """The scene turned by ``angle`` [rad] about the vertical through the robot base."""
        q = yaw_quaternion(angle)

        def turn(pose: Array) -> Array:
            return _pose(quat_rotate(q, pose[:3]), quat_mul(q, pose[3:]))

        obstacle = None if self.obstacle is None else quat_rotate(q, self.obstacle)
        return GraspScene(turn(self.start), turn(self.target), obstacle)


@dataclass(frozen=True)
class Variation:
    """The human variation of one demonstration (distributions: module docstring).

    Attributes:
        start_offset: (3,) added to the start position [m].
        start_yaw: start orientation turned about the vertical [rad].
        target_offset: (3,) added to the target position [m] (z = 0).
        target_yaw: target turned about the vertical [rad].
        obstacle_offset: (3,) added to the obstacle centre [m].
        bow: lateral bow amplitude of the transfer [m], positive to the left of travel.
        approach_height: height of the pre-grasp pose above the target [m].
        transfer_speed: mean speed of the transfer [m/s].
        descent_duration: duration of the descent [s].
        start_hold: time at rest before moving [s].
        approach_pause: pause at the pre-grasp pose [s].
        close_hold: time at the grasp pose with the gripper closed [s].
        clearance: margin by which the path clears the obstacle's sphere [m] (S5).
    """

    start_offset: Array
    start_yaw: float
    target_offset: Array
    target_yaw: float
    obstacle_offset: Array
    bow: float
    approach_height: float
    transfer_speed: float
    descent_duration: float
    start_hold: float
    approach_pause: float
    close_hold: float
    clearance: float


def draw_variation(rng: np.random.Generator) -> Variation:
    """Draw one demonstration's variation (distributions: module docstring)."""
    deg = np.pi / 180.0
    return Variation(
        start_offset=rng.uniform([-0.02, -0.02, -0.01], [0.02, 0.02, 0.01]),
        start_yaw=float(rng.uniform(-5.0, 5.0)) * deg,
        target_offset=np.append(rng.uniform(-0.015, 0.015, 2), 0.0),
        target_yaw=float(rng.uniform(-3.0, 3.0)) * deg,
        obstacle_offset=rng.uniform(-0.01, 0.01, 3),
        bow=float(np.clip(rng.normal(0.0, 0.015), -0.04, 0.04)),
        approach_height=float(rng.uniform(0.06, 0.12)),
        transfer_speed=float(rng.uniform(0.20, 0.35)),
        descent_duration=float(rng.uniform(0.4, 0.8)),
        start_hold=float(rng.uniform(0.0, 0.3)),
        approach_pause=float(rng.uniform(0.1, 0.3)) if rng.random() < 0.5 else 0.0,
        close_hold=float(rng.uniform(0.15, 0.4)),
        clearance=float(rng.uniform(0.02, 0.05)),
    )


def perturb(scene: GraspScene, variation: Variation) -> GraspScene:
    """The scene as placed in one demonstration: world-frame offsets, yaws about the vertical."""
    start = _pose(
        scene.start[:3] + variation.start_offset,
        quat_mul(yaw_quaternion(variation.start_yaw), scene.start[3:]),
    )
    target = _pose(
        scene.target[:3] + variation.target_offset,
        quat_mul(yaw_quaternion(variation.target_yaw), scene.target[3:]),
    )
    obstacle = None if scene.obstacle is None else scene.obstacle + variation.obstacle_offset
    return GraspScene(start, target, obstacle)


def grasp_pose(target: Array) -> Array:
    """The tool pose grasping ``target``: at its origin, tool z-axis against the target's z-axis."""
    return _pose(target[:3], quat_mul(target[3:], _DOWN))


def _minimum_jerk(tau: Array) -> Array:
    """Minimum-jerk progress 10τ³ − 15τ⁴ + 6τ⁵ for τ clipped to [0, 1] (zero speed at both ends)."""
    t = np.clip(tau, 0.0, 1.0)
    result: Array = t**3 * (10.0 + t * (-15.0 + 6.0 * t))
    return result


def _slerp(q0: Array, q1: Array, s: Array) -> Array:
    """Shortest-arc interpolation from ``q0`` to ``q1`` at progress ``s`` (n,)."""
    delta = quat_log(quat_mul(quat_conj(q0), q1))
    return quat_mul(np.broadcast_to(q0, (s.size, 4)), quat_exp(s[:, None] * delta))


def _left_of(direction: Array) -> Array:
    """Horizontal unit vector left of ``direction`` (ẑ × d); x̂ if ``direction`` is vertical."""
    left = np.cross(_Z, direction)
    norm = float(np.linalg.norm(left))
    return left / norm if norm > 1e-9 else np.array([1.0, 0.0, 0.0])


def _detour_amplitude(
    start: Array, pre: Array, left: Array, bow: float, obstacle: Array, clearance: float
) -> float:
    """Smallest lateral amplitude ≥ ``bow`` at which the transfer clears the obstacle's sphere.

    Searched on a 0.5 mm grid rather than solved, because the clearance is not monotone in the
    amplitude when the bow starts on the obstacle's side.
    """
    s = np.linspace(0.0, 1.0, 401)
    line = start + s[:, None] * (pre - start)
    bump = np.sin(np.pi * s)[:, None] * left
    for extra in np.arange(0.0, 0.5, 0.0005):
        path = line + (bow + extra) * bump
        if np.min(np.linalg.norm(path - obstacle, axis=1)) >= OBSTACLE_RADIUS + clearance:
            return float(bow + extra)
    raise ValueError("synthetic S5: no detour within 0.5 m clears the obstacle")


def demonstrate(
    scene: GraspScene,
    variation: Variation,
    name: str,
    rng: np.random.Generator | None = None,
    position_noise: float = POSITION_NOISE,
    orientation_noise: float = ORIENTATION_NOISE,
) -> Demonstration:
    """One human-like grasp in ``scene`` (already placed: :func:`perturb`), moving as ``variation``.

    The motion uses ``variation``'s path, speed and pause fields; its offsets are not applied here.
    Sensor noise (σ ``position_noise`` [m] and ``orientation_noise`` [rad] per axis) is drawn from
    ``rng``; without ``rng`` the trajectory is noise-free. The geometry is built from vectors only
    (no fixed axes but the vertical), so turning the scene about the vertical turns the noise-free
    demonstration with it.
    """
    start_p, start_q = scene.start[:3], scene.start[3:]
    grasp = grasp_pose(scene.target)
    approach_axis = quat_rotate(scene.target[3:], _Z)
    pre = grasp[:3] + variation.approach_height * approach_axis
    left = _left_of(pre - start_p)
    bow = variation.bow
    if scene.obstacle is not None:
        bow = _detour_amplitude(start_p, pre, left, bow, scene.obstacle, variation.clearance)

    transfer = float(np.clip(np.linalg.norm(pre - start_p) / variation.transfer_speed, 0.8, 2.5))
    t_move = variation.start_hold
    t_pre = t_move + transfer
    t_down = t_pre + variation.approach_pause
    t_grasp = t_down + variation.descent_duration
    n = round((t_grasp + variation.close_hold) * SAMPLE_RATE) + 1
    times = np.arange(n) / SAMPLE_RATE

    s_a = _minimum_jerk((times - t_move) / transfer)
    s_b = _minimum_jerk((times - t_down) / variation.descent_duration)
    transfer_path = (
        start_p + s_a[:, None] * (pre - start_p) + bow * np.sin(np.pi * s_a)[:, None] * left
    )
    descent_path = pre + s_b[:, None] * (grasp[:3] - pre)
    # The transfer ends exactly at the pre-grasp pose where the descent begins, so switching at
    # t_down (the pause between them is spent at rest) is continuous.
    positions = np.where((times < t_down)[:, None], transfer_path, descent_path)
    quats = _slerp(start_q, grasp[3:], s_a)  # s_a is 1 from the pre-grasp pose on
    # Closed from the first sample at the grasp pose; the half-sample slack absorbs rounding.
    gripper = (times >= t_grasp - 0.5 / SAMPLE_RATE).astype(np.float64)

    if rng is not None:
        positions = positions + rng.normal(0.0, position_noise, positions.shape)
        quats = quat_mul(quat_exp(rng.normal(0.0, orientation_noise, (n, 3))), quats)

    references = [Reference("target", scene.target, TARGET_RADIUS)]
    if scene.obstacle is not None:
        references.append(
            Reference("obstacle", _pose(scene.obstacle, [0, 0, 0, 1]), OBSTACLE_RADIUS)
        )
    return Demonstration(
        name=name,
        times=times,
        poses=np.concatenate((positions, quats), axis=1),
        references=tuple(references),
        gripper=gripper,
    )


def _s4_scene(seed: int) -> GraspScene:
    """S4's arbitrary scene, drawn again until every pose is within reach (module docstring)."""
    rng = np.random.default_rng([seed, 0, 4])
    deg = np.pi / 180.0

    def within_reach(p: Array) -> bool:
        return 0.3 <= float(np.linalg.norm(p)) <= 0.8

    def tilted(max_tilt: float) -> Array:
        heading = rng.uniform(0.0, 2.0 * np.pi)
        axis = np.array([np.cos(heading), np.sin(heading), 0.0])
        tilt = quat_exp(rng.uniform(0.0, max_tilt) * axis)
        return quat_mul(tilt, yaw_quaternion(rng.uniform(-np.pi, np.pi)))

    while True:
        az, r, z = rng.uniform(-60.0, 60.0) * deg, rng.uniform(0.35, 0.75), rng.uniform(0.03, 0.30)
        target_p = np.array([r * np.cos(az), r * np.sin(az), z])
        target_q = tilted(45.0 * deg)
        az, r, z = rng.uniform(-90.0, 90.0) * deg, rng.uniform(0.30, 0.70), rng.uniform(0.15, 0.50)
        start_p = np.array([r * np.cos(az), r * np.sin(az), z])
        start_q = quat_mul(tilted(60.0 * deg), _DOWN)
        highest_pre = target_p + 0.12 * quat_rotate(target_q, _Z)
        if (
            within_reach(target_p)
            and within_reach(start_p)
            and within_reach(highest_pre)
            and np.linalg.norm(start_p - target_p) >= 0.25
        ):
            return GraspScene(_pose(start_p, start_q), _pose(target_p, target_q))


def nominal_scene(series: str, seed: int = 0) -> GraspScene:
    """The scene of a series before per-demonstration variation (``seed`` only matters for S4)."""
    s1 = GraspScene(_pose(_S1_START, _DOWN), _pose(_S1_TARGET, yaw_quaternion(0.0)))
    if series == "S1":
        return s1
    if series == "S2":
        return s1.rotated_about_vertical(np.pi / 2.0)
    if series == "S3":
        return replace(s1, target=_pose(_S1_TARGET, yaw_quaternion(np.pi / 2.0)))
    if series == "S4":
        return _s4_scene(seed)
    if series == "S5":
        pre = _S1_TARGET + _MEAN_APPROACH_HEIGHT * _Z
        return replace(s1, obstacle=0.5 * (_S1_START + pre))
    raise ValueError(f"unknown series {series!r}; the series are {', '.join(SERIES)}")


def generate_series(series: str, count: int = 20, seed: int = 0) -> list[Demonstration]:
    """``count`` demonstrations of ``series`` (``"S1"`` … ``"S5"``), deterministic for ``seed``."""
    scene = nominal_scene(series, seed)
    if count < 0:
        raise ValueError(f"count must be ≥ 0, got {count}")
    rng = np.random.default_rng([seed, SERIES.index(series) + 1])
    demos = []
    for k in range(1, count + 1):
        variation = draw_variation(rng)
        demos.append(demonstrate(perturb(scene, variation), variation, f"{series}/{k:02d}", rng))
    return demos


def generate_all(count: int = 20, seed: int = 0) -> dict[str, list[Demonstration]]:
    """All five series, ``count`` demonstrations each, keyed ``"S1"`` … ``"S5"``."""
    return {series: generate_series(series, count, seed) for series in SERIES}
