"""Benchmark of the robot library: IK of a 1,000-sample trajectory, cold single-pose solves, and
the same trajectory with an obstacle on the elbow (clearance check and avoidance).

``run()`` returns plain numbers (for ``make bench`` and ``docs/robot.md``); ``python -m
shared.robot.bench`` prints them. The trajectory is the forward kinematics of a smooth joint
path (10 s, every joint swinging at its own frequency within its limits), so every sample is
reachable and a failure is the solver's fault.
"""

from __future__ import annotations

import json
import math
import time

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .arm import ArmModel, load_arm
from .collision import ArmCollision
from .feasibility import COLLISION_MARGIN
from .ik import solve_pose
from .trajectory import Sphere, ToolTrajectory
from .trajectory_ik import solve_trajectory

Array = NDArray[np.float64]


def smooth_joint_path(arm: ArmModel, n: int, duration: float = 10.0) -> tuple[Array, Array]:
    """Times (n,) [s] and joints (n, j) [rad] of a smooth swing through the workspace."""
    t = np.linspace(0.0, duration, n)
    centre = np.array([0.2, 0.6, -0.3, -1.2, 0.4, 0.9, 0.1])[: arm.n_joints]
    amplitude = np.array([0.8, 0.4, 0.5, 0.5, 0.6, 0.5, 0.8])[: arm.n_joints]
    cycles = np.array([1.0, 1.5, 2.0, 1.0, 0.5, 1.0, 2.0])[: arm.n_joints]
    q = centre + amplitude * np.sin(2.0 * math.pi * cycles * t[:, None] / duration)
    return t, q


def bench_trajectory(arm: ArmModel, n: int = 1000) -> dict[str, float]:
    """Warm-started IK of an n-sample trajectory, from a cold start."""
    t, q = smooth_joint_path(arm, n)
    trajectory = ToolTrajectory(t, arm.fk_many(q))
    start, cpu_start = time.perf_counter(), time.process_time()
    plan = solve_trajectory(arm, trajectory)
    seconds = time.perf_counter() - start
    # CPU time is less disturbed than wall time by other processes on a loaded machine.
    cpu_seconds = time.process_time() - cpu_start
    report = plan.report
    return {
        "samples": float(n),
        "seconds": seconds,
        "cpu_seconds": cpu_seconds,
        "ms_per_sample": 1e3 * seconds / n,
        "failures": float(len(report.unreachable)),
        "iterations_per_sample": plan.iterations / n,
        "max_position_error_mm": 1e3 * float(report.position_errors.max()),
        "max_orientation_error_deg": math.degrees(float(report.orientation_errors.max())),
    }


def bench_cold(arm: ArmModel, n: int = 200, seed: int = 1) -> dict[str, float]:
    """Single poses solved from ``arm.home()``: success without and with random restarts."""
    rng = np.random.default_rng(seed)
    targets = arm.fk_many(rng.uniform(arm.limits.lower, arm.limits.upper, (n, arm.n_joints)))
    first = 0
    durations = []
    reached = 0
    for target in targets:
        start = time.perf_counter()
        result = solve_pose(arm, target)
        durations.append(time.perf_counter() - start)
        first += result.attempts == 1 and result.reached
        reached += result.reached
    return {
        "cold_targets": float(n),
        "cold_success_first_attempt": first / n,
        "cold_success_with_restarts": reached / n,
        "cold_median_ms": 1e3 * float(np.median(durations)),
    }


def bench_avoidance(arm: ArmModel, n: int = 1000) -> dict[str, float]:
    """The same trajectory with a 5 cm obstacle on the elbow at its middle sample: IK with the
    clearance check and the self-motion avoidance (:mod:`.avoid`), against IK without them."""
    t, q = smooth_joint_path(arm, n)
    model, data = arm._model, arm._model.createData()  # the package's Pinocchio model
    pin.framesForwardKinematics(model, data, q[n // 2])
    elbow = np.array(data.oMf[model.getFrameId("lwr_link_4")].translation)
    poses = arm.fk_many(q)
    free = ArmCollision(arm, [Sphere("elbow", elbow, 0.05)]).clearances(q).distance
    trajectory = ToolTrajectory(t, poses, obstacles=(Sphere("elbow", elbow, 0.05),))
    start = time.perf_counter()
    plan = solve_trajectory(arm, trajectory)
    seconds = time.perf_counter() - start
    report = plan.report
    assert report.clearances is not None
    return {
        "avoid_samples": float(n),
        "avoid_colliding_without": float(np.count_nonzero(free < COLLISION_MARGIN)),
        "avoid_seconds": seconds,
        "avoid_collisions_left": float(len(report.collisions)),
        "avoid_min_clearance_mm": 1e3 * float(report.clearances.distance.min()),
        "avoid_max_position_error_mm": 1e3 * float(report.position_errors.max()),
        "avoid_time_scale": report.time_scale,
    }


def run() -> dict[str, float]:
    """Both benchmarks on the bundled arm, as one flat dict of numbers."""
    arm = load_arm()
    return {**bench_trajectory(arm), **bench_cold(arm), **bench_avoidance(arm)}


if __name__ == "__main__":
    print(json.dumps(run(), indent=2))
