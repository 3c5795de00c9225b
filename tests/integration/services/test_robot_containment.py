"""The robot blinded by one long message (issue 12): refusal texts are bounded where they are
kept, a status that cannot be built is an error reply naming why while robot/state keeps its
rate, and every queryable answers a hostile request.

The service runs in this process on a real Zenoh session of an in-process router, with the mock
backend (the decisions, not the kinematics, are under test).
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
import pytest
import zenoh
from service_procs import Router, wait_until

from services.robot.config import RobotConfig
from services.robot.core import RobotCore
from services.robot.service import RobotService
from shared.contract.codec import encode
from shared.contract.fields import MAX_STRING
from shared.contract.messages import AdaptedTrajectory
from shared.contract.robot_api import RobotStatus
from shared.contract.session import RemoteError, has_subscribers, query, request
from shared.contract.topics import Topics
from shared.robot import DriverConfig, DriverState, make_driver, monotonic_clock

TOPICS = Topics()
LONG = 5_000  # characters: over the contract's MAX_STRING of a status field


class UnbuildableStatus(RobotCore):
    """A core whose status cannot be built (as a refusal text over 4,096 characters did)."""

    def status(self, state: DriverState | None, now_unix: float) -> RobotStatus:
        raise ValueError("error: 5000 characters, at most 4096 allowed")


@contextmanager
def serving(core_cls: type[RobotCore], session: zenoh.Session) -> Iterator[RobotService]:
    """A robot service (mock backend, 100 Hz) with a core of ``core_cls`` on ``session``."""
    config = RobotConfig(backend="mock", rate_hz=100.0)
    driver = make_driver("mock", DriverConfig(clock=monotonic_clock))
    driver.connect()
    service = RobotService(core_cls(config), driver, session, config)
    service.start()
    try:
        yield service
    finally:
        service.shutdown()


def _states_per_second(session: zenoh.Session, window_s: float = 1.0) -> float:
    """robot/state samples received over ``window_s`` [s] of wall clock."""
    count = [0]

    def on_sample(_sample: zenoh.Sample) -> None:
        count[0] += 1

    with session.declare_subscriber(TOPICS.robot_state(), on_sample):
        wait_until(lambda: count[0] > 0, 5.0, "a first robot state")
        first, start = count[0], time.monotonic()
        wait_until(lambda: time.monotonic() - start >= window_s, window_s + 5.0, "the window")
        return (count[0] - first) / (time.monotonic() - start)


def test_a_refusal_quoting_a_long_text_is_bounded_and_the_status_still_builds() -> None:
    core = RobotCore(RobotConfig(backend="mock"))
    core.refuse("unknown_trajectory", f"execute {'x' * LONG!r} scene 3: the engine has none")
    assert core.error is not None and len(core.error) <= 1000
    assert core.error.endswith("…")  # says it was cut
    status = core.status(None, time.time())  # raised InvalidMessage before
    assert status.errors["unknown_trajectory"] == 1


def test_a_status_that_cannot_be_built_is_an_error_reply_and_state_keeps_its_rate(
    router: Router, router_client: zenoh.Session
) -> None:
    session = router[0]  # the querier: the router's own session
    with serving(UnbuildableStatus, router_client):
        with pytest.raises(RemoteError, match=r"internal: .*ValueError: error: 5000 characters"):
            query(session, TOPICS.robot_status(), None, 5.0)
        rate = _states_per_second(session)
        assert rate >= 20.0, f"robot/state fell to {rate:.0f} Hz"  # 2 Hz before; 100 Hz idle


def test_hostile_inputs_get_answers_and_the_robot_keeps_serving(
    router: Router, router_client: zenoh.Session
) -> None:
    with serving(RobotCore, router_client):
        _send_hostile_inputs_and_check(router[0])


def _send_hostile_inputs_and_check(session: zenoh.Session) -> None:
    publisher = session.declare_publisher(TOPICS.adapted_trajectory())
    try:
        wait_until(lambda: has_subscribers(publisher), 5.0, "the robot's trajectory subscriber")
        publisher.put(_long_trajectory_payload())  # a name of 5,000 characters
        publisher.put(b"\x91" * 200_000 + b"\xc0")  # 200,000 nested arrays
    finally:
        publisher.undeclare()  # type: ignore[no-untyped-call]

    def refused() -> bool:
        status = request(session, TOPICS.robot_status(), None, RobotStatus, 5.0)
        return status.errors.get("decode", 0) >= 2

    wait_until(refused, 10.0, "both refusals counted")
    status = request(session, TOPICS.robot_status(), None, RobotStatus, 5.0)
    assert status.error is not None and len(status.error) <= 1000
    # Every queryable answers a payload that is not its request, and a request out of turn.
    for key in (TOPICS.robot_teach("start"), TOPICS.robot_guide()):
        with pytest.raises(RemoteError, match="bad_request"):
            query(session, key, b"\xc1" * 10, 5.0)
    with pytest.raises(RemoteError, match="not_found"):
        query(session, TOPICS.robot_teach("stop"), None, 5.0)


def _long_trajectory_payload() -> bytes:
    """An ``AdaptedTrajectory`` payload whose name has :data:`LONG` characters (its sender
    would refuse to build it, so it is written from a valid one: msgpack str8 to str16)."""
    times = np.linspace(0.0, 1.0, 3)
    poses = np.tile([0.4, 0.0, 0.3, 0.0, 0.0, 0.0, 1.0], (3, 1))
    now = time.time()
    raw = encode(AdaptedTrajectory("n" * 8, times, poses, 1, 0.0, 0.0, True, 1, now, now))
    assert MAX_STRING < LONG and raw.count(b"\xa8" + b"n" * 8) == 1
    return raw.replace(b"\xa8" + b"n" * 8, b"\xda" + LONG.to_bytes(2, "big") + b"n" * LONG)
