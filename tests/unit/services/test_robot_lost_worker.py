"""The robot's worker and a lost reference reported while it solves a job's IK: no motion."""

from __future__ import annotations

import threading
import time
from dataclasses import replace

from robot_testkit import smooth_joints
from service_procs import wait_until

from services.robot.config import RobotConfig
from services.robot.core import RobotCore, Tick
from services.robot.executor import Executor
from shared.contract.messages import AdaptedTrajectory, ReferenceState, RobotCommand
from shared.robot import DriverConfig, Motion, SimDriver, load_arm

ARM = load_arm()


def long_trajectory(cup: str) -> AdaptedTrajectory:
    t, q = smooth_joints(1000, 10.0)  # IK takes a while (~0.5 s): the stop lands within ms
    refs = (ReferenceState("cup", cup, None, start=0.0, end=10.0),)  # the whole trajectory
    return AdaptedTrajectory(
        "d", t, ARM.fk_many(q), 1, 0.0, 0.0, True, 1, 1.0, 1.0, references=refs
    )


def test_a_cup_lost_while_ik_solves_supersedes_the_solve_and_nothing_moves() -> None:
    current = long_trajectory("current")
    _, q = smooth_joints(2, 1.0)
    driver = SimDriver(DriverConfig(arm=ARM, q_initial=q[0], watchdog_timeout=None))
    driver.connect()
    core, lock = RobotCore(RobotConfig()), threading.Lock()
    refusals: list[str] = []
    executor = Executor(
        core,
        lock,
        driver,
        lambda: None,
        lambda: core.status(None, time.time()),
        lambda kind, _message: refusals.append(kind),
        "robot/guide",
    )
    executor.start()
    try:
        with lock:
            core.on_trajectory(current, 0.0)
            job = core.on_command(RobotCommand("execute", 1, 1.0, "d", 1), 0.0)
        assert job is not None
        executor.enqueue(job)
        wait_until(lambda: driver.planning, 10.0, "the worker solving IK", poll_s=0.001)
        with lock:  # the camera's lost report arrives, then the state loop's next tick
            core.on_trajectory(
                replace(current, references=(replace(current.references[0], state="lost"),)), 0.1
            )
            tick = core.tick(driver.state(), 0.1)
        assert tick is Tick.TRIP
        driver.stop()  # what the state loop does on a trip
        wait_until(lambda: refusals == ["superseded"], 30.0, "the solve superseded")
        assert core.errors["lost_reference"] == 1
        assert driver.state().motion is Motion.IDLE and core.execution is None
    finally:
        executor.shutdown()
        driver.disconnect()
