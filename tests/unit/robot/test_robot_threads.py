"""The simulated driver used from two threads, as the robot service will use it."""

from __future__ import annotations

import threading

import numpy as np
from robot_testkit import smooth_joints
from service_procs import wait_until

from shared.robot import DriverConfig, DriverError, Motion, SimDriver, ToolTrajectory, load_arm

ARM = load_arm()


def test_stop_during_planning_wins_and_state_keeps_answering() -> None:
    t, q = smooth_joints(1000, 10.0)  # IK takes a while (~0.5 s): the stop lands within ms
    trajectory = ToolTrajectory(t, ARM.fk_many(q))
    driver = SimDriver(DriverConfig(arm=ARM, q_initial=q[0], watchdog_timeout=None))
    driver.connect()
    outcome: list[BaseException | None] = []

    def command() -> None:
        try:
            driver.execute(trajectory)
            outcome.append(None)
        except BaseException as exc:
            outcome.append(exc)

    worker = threading.Thread(target=command)
    worker.start()
    wait_until(lambda: driver.planning, 10.0, "the driver planning", poll_s=0.001)
    # While IK runs, state() is served (the lock is not held during the solve).
    state = driver.state()
    np.testing.assert_allclose(state.joint_positions, q[0])
    driver.stop()
    worker.join(timeout=30.0)
    assert not worker.is_alive()
    assert len(outcome) == 1 and isinstance(outcome[0], DriverError)
    assert "superseded" in str(outcome[0])
    assert driver.state().motion is Motion.IDLE
    assert not driver.planning
