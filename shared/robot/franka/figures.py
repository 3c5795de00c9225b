"""The franka backend's figures (docs/robot.md, "A Franka arm"), measured on a connected arm.

``python -m shared.robot.franka.figures --robot-ip IP [--no-realtime]`` (franky-sim:
``franky-sim --hostname 127.0.0.1 -s mujoco``, then ``--robot-ip 127.0.0.1 --no-realtime``)
moves the arm 10 cm sideways and back twice: once as this backend does (joint waypoints from our
IK) and once through franky's Cartesian waypoints, and prints for each the path error (the
tool's largest distance from the commanded path), the lag behind the commanded timing (median),
the end error and the duration, all on the arm's clock; then the state rate the driver delivers
and the stop latency after the dead man's switch lapses (watchdog 0.5 s).
"""

from __future__ import annotations

import argparse
import time

import franky
import numpy as np
from numpy.typing import NDArray

from ..arms import resolve_arm
from ..clock import monotonic_clock
from ..driver import DriverConfig, Motion
from ..trajectory import ToolTrajectory
from .driver import FrankaDriver, _pose
from .waypoints import thin

Array = NDArray[np.float64]


def _config(address: str, realtime: bool, watchdog: float | None) -> DriverConfig:
    return DriverConfig(
        arm=resolve_arm("fr3"),
        clock=monotonic_clock,
        watchdog_timeout=watchdog,
        address=address,
        realtime=realtime,
    )


def _path(start: Array, duration: float = 3.0, n: int = 301) -> ToolTrajectory:
    t = np.linspace(0.0, duration, n)
    poses = np.tile(start, (n, 1))
    poses[:, 1] += 0.1 * np.sin(np.pi * t / duration)  # out 10 cm and back
    poses[:, 2] += 0.05 * np.sin(2.0 * np.pi * t / duration)
    return ToolTrajectory(t, poses)


def _errors(path: ToolTrajectory, log: list[tuple[float, Array]]) -> tuple[float, float, float]:
    """Path error [m], median lag [s] and end error [m] of ``(robot time, tool pose)`` pairs."""
    p = path.poses[:, :3]
    gaps, lags = [], []
    for t, pose in log:
        d = np.linalg.norm(p - pose[:3], axis=1)
        k = int(np.argmin(d))
        gaps.append(float(d[k]))
        if 0.1 * path.times[-1] < t < 0.9 * path.times[-1]:
            window = np.abs(path.times - t) < 0.5  # the nearest sample around the due one
            k = int(np.flatnonzero(window)[np.argmin(d[window])])
            lags.append(t - float(path.times[k]))
    end = float(np.linalg.norm(p[-1] - log[-1][1][:3]))
    return max(gaps), float(np.median(lags)), end


def joint_run(driver: FrankaDriver) -> tuple[float, float, float, float]:
    """This backend's execution: errors and duration [s] (arm clock)."""
    path = _path(driver.state().tool_pose)
    driver.execute(path)
    log: list[tuple[float, Array]] = []
    while driver.state().motion is Motion.EXECUTING:
        s, m = driver.state(), driver._last
        seg = driver._segment
        if m is not None and seg is not None and seg.started:
            log.append((m.robot_time - seg.robot_start, s.tool_pose))
        time.sleep(0.005)
    return (*_errors(path, log), log[-1][0])


def cartesian_run(robot: franky.Robot) -> tuple[float, float, float, float]:
    """The same path through franky's Cartesian waypoints (its own IK, online)."""
    path = _path(_pose(robot.current_cartesian_state.pose.end_effector_pose))
    keep = thin(path.times, 0)[1:]
    points = []
    previous = 0.0
    for i in keep:
        x = path.poses[i]
        affine = franky.Affine(x[:3].tolist(), x[3:].tolist())
        ms = round(float(path.times[i] - previous) * 1000.0)
        points.append(
            franky.CartesianWaypoint(
                franky.CartesianState(franky.RobotPose(affine)), minimum_time=franky.Duration(ms)
            )
        )
        previous = float(path.times[i])
    t0 = robot.state.time.to_sec()
    robot.move(franky.CartesianWaypointMotion(points), asynchronous=True)
    log: list[tuple[float, Array]] = []
    started = None
    while True:
        s = robot.state
        if robot.is_in_control and started is None:
            started = s.time.to_sec()
        if started is not None:
            log.append((s.time.to_sec() - started, _pose(s.O_T_EE)))
        if not robot.is_in_control and s.time.to_sec() - t0 > 0.5:
            break
        time.sleep(0.005)
    robot.join_motion()
    return (*_errors(path, log), log[-1][0])


def state_rate(driver: FrankaDriver, seconds: float = 3.0) -> tuple[float, float]:
    """Distinct arm states per wall second [Hz] and the arm's clock per wall second."""
    seen: set[float] = set()
    m0 = driver._last
    assert m0 is not None
    w0, r0 = time.monotonic(), m0.robot_time
    while time.monotonic() - w0 < seconds:
        m = driver._last
        if m is not None:
            seen.add(m.robot_time)
        time.sleep(0.001)
    m1 = driver._last
    assert m1 is not None
    wall = time.monotonic() - w0
    return len(seen) / wall, (m1.robot_time - r0) / wall


def stop_latency(address: str, realtime: bool) -> float:
    """Wall seconds from the lapse of the dead man's switch to the arm at rest (a new driver:
    libfranka serves one client, so the previous one must be gone, no reference left)."""
    driver = FrankaDriver(_config(address, realtime, watchdog=0.5))
    driver.connect()
    try:
        driver.execute(_path(driver.state().tool_pose))
        deadline = time.monotonic() + 300.0
        while driver.stop_latency is None and time.monotonic() < deadline:
            time.sleep(0.01)  # no feed(): the switch lapses 0.5 s after execute()
        return float("nan") if driver.stop_latency is None else driver.stop_latency
    finally:
        driver.disconnect()


def main(argv: list[str] | None = None) -> int:
    """Print the figures."""
    parser = argparse.ArgumentParser(prog="python -m shared.robot.franka.figures")
    parser.add_argument("--robot-ip", required=True)
    parser.add_argument("--no-realtime", dest="realtime", action="store_false")
    args = parser.parse_args(argv)
    driver = FrankaDriver(_config(args.robot_ip, args.realtime, watchdog=None))
    driver.connect()
    try:
        rate, pace = state_rate(driver)
        print(
            f"state: {rate:.0f} distinct arm states/s; the arm's clock runs {pace:.2f}x wall time"
        )
        err, lag, end, dur = joint_run(driver)
        print(
            f"joint waypoints (this backend): path error {err * 1e3:.1f} mm, lag "
            f"{lag * 1e3:.0f} ms, end error {end * 1e3:.2f} mm, {dur:.2f} s for 3.00 s"
        )
        assert driver._robot is not None
        err, lag, end, dur = cartesian_run(driver._robot)  # no reference kept: see disconnect
        print(
            f"Cartesian waypoints (franky's IK): path error {err * 1e3:.1f} mm, lag "
            f"{lag * 1e3:.0f} ms, end error {end * 1e3:.2f} mm, {dur:.2f} s for 3.00 s"
        )
    finally:
        driver.disconnect()
    latency = stop_latency(args.robot_ip, args.realtime)
    print(f"dead man's switch lapsed -> arm at rest: {latency:.2f} s wall")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
