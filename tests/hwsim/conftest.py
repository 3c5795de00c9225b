"""The franka backend against franky-sim on loopback (``make test-hw-sim``).

One simulator serves the session (it takes ~10 s to start); each test connects its own driver
and plans from wherever the arm is. Skipped, with one line, when the optional group is missing.
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from franka_testkit import connect
from franky_sim_proc import FrankySim, franky_sim

from shared.robot import RobotDriver


@pytest.fixture(scope="session")
def sim() -> Iterator[FrankySim]:
    with franky_sim() as running:
        yield running


@pytest.fixture
def driver(sim: FrankySim) -> Iterator[RobotDriver]:
    d = connect(sim.address)
    yield d
    d.disconnect()
