"""The franka backend's pure parts: error texts, waypoints, hand events, acceleration limit."""

from __future__ import annotations

import numpy as np
import pytest

from shared.robot import DriverConfig, DriverError, make_driver
from shared.robot.franka.faults import RECOVER_HINT, error_names, fault_line
from shared.robot.franka.waypoints import MIN_SEGMENT_S, gripper_events, thin, waypoints
from shared.robot.trajectory import JointTrajectory


def test_libfrankas_error_flags_become_words_and_the_recovery_hint() -> None:
    text = 'libfranka: Move command aborted: motion aborted by reflex! ["joint_reflex"]'
    assert error_names(text) == ["joint_reflex"]
    line = fault_line("the motion was aborted", text)
    assert "joint_reflex (a collision: a joint torque exceeded its threshold)" in line
    assert line.endswith(RECOVER_HINT)
    flags = "[cartesian_reflex, communication_constraints_violation]"  # franky's str(errors)
    assert error_names(flags) == ["cartesian_reflex", "communication_constraints_violation"]
    assert "real-time kernel" in fault_line("the arm reports errors", flags)
    assert "Net Exception" in fault_line("the connection to the arm failed", "Net Exception")


def test_waypoints_are_50_ms_apart_end_at_rest_and_blend_from_the_arm() -> None:
    t = np.linspace(0.0, 1.0, 101)  # 10 ms samples
    q = np.outer(t, np.ones(7))
    keep = thin(t, 10)
    assert keep[0] == 10 and keep[-1] == 100
    assert np.all(np.diff(t[keep])[:-1] >= MIN_SEGMENT_S - 1e-12)
    joints = JointTrajectory(t, q)
    at_start = waypoints(joints, 0, q[0], np.full(7, 2.0), 0.3, 0.5)
    assert at_start.dt[0] <= MIN_SEGMENT_S and np.all(at_start.dq[-1] == 0.0)
    np.testing.assert_allclose(at_start.dq[1], 1.0)  # 1 rad/s through the middle samples
    away = waypoints(joints, 0, q[0] + 0.5, np.full(7, 2.0), 0.3, 0.5)
    assert away.blend == pytest.approx(1.5 * 0.5 / (0.5 * 2.0))  # the simulator's blend rule


def test_a_gripper_ramp_is_one_command_at_its_start() -> None:
    t = np.linspace(0.0, 1.0, 11)
    g = np.array([0.08] * 4 + [0.06, 0.03, 0.0] + [0.0] * 2 + [0.08] * 2)
    joints = JointTrajectory(t, np.zeros((11, 7)), g)
    assert gripper_events(joints, 0, 0.08) == [(4, 0.0), (9, 0.08)]
    assert gripper_events(joints, 0, 0.0) == [(0, 0.08), (4, 0.0), (9, 0.08)]
    assert gripper_events(joints, 7, 0.0) == [(9, 0.08)]


def test_the_franka_backend_needs_an_address() -> None:
    with pytest.raises(DriverError, match="--robot-ip"):
        make_driver("franka", DriverConfig())
