"""Helpers of the franka backend's tests (tests/hwsim): the FR3 model, drivers, paths."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from shared.robot import DriverConfig, RobotDriver, ToolTrajectory, make_driver, monotonic_clock
from shared.robot.arms import resolve_arm

ARM = resolve_arm("fr3")


def connect(address: str, watchdog: float | None = None, retime: bool = True) -> RobotDriver:
    """A connected franka driver on the FR3 model (real-time check off: franky-sim)."""
    config = DriverConfig(
        arm=ARM,
        clock=monotonic_clock,
        watchdog_timeout=watchdog,
        address=address,
        realtime=False,
        retime=retime,
    )
    driver = make_driver("franka", config)
    driver.connect()
    return driver


def sideways(
    start: NDArray[np.float64], dy: float, duration: float, n: int = 101
) -> ToolTrajectory:
    """The tool from ``start`` ``dy`` [m] along y, coming to rest there after ``duration`` [s]
    (a smooth cosine profile, the orientation kept), closing the hand half-way."""
    t = np.linspace(0.0, duration, n)
    poses = np.tile(start, (n, 1))
    poses[:, 1] += dy * 0.5 * (1.0 - np.cos(np.pi * t / duration))
    gripper = np.where(t < 0.5 * duration, 0.08, 0.0)
    return ToolTrajectory(t, poses, gripper)
