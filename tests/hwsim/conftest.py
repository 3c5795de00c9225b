"""The franka backend against franky-sim on loopback (``make test-hw-sim``).

One simulator serves each test module (it takes ~10 s to start); each test connects its own
driver and plans from wherever the arm is. Not one for the whole session: a MuJoCo simulation
takes ~80 % of a core even idle, and with a second one beside the stack of test_franka_up.py on
a 2-core machine, the arm of that test crawled (2.7 cm in 20 s: libfranka's 1 kHz loop starved)
until the driver's overrun check stopped it. Skipped, with one line, when the optional group is
missing.
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from franka_testkit import connect
from franky_sim_proc import FrankySim, franky_sim

from shared.robot import RobotDriver


@pytest.fixture(scope="module")
def sim() -> Iterator[FrankySim]:
    with franky_sim() as running:
        yield running


@pytest.fixture
def driver(sim: FrankySim) -> Iterator[RobotDriver]:
    d = connect(sim.address)
    yield d
    d.disconnect()
