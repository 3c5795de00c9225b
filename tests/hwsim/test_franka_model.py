"""The bundled FR3 model against the URDF franky-sim simulates (franka_description's)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from franka_testkit import ARM
from franky_sim_proc import require_franky


def test_the_fr3_model_is_franky_sims_fr3_with_libfrankas_hand_end_effector() -> None:
    require_franky()
    from franky_sim.urdf import URDF_PATH

    reference = pin.buildModelFromUrdf(str(URDF_PATH))
    data = reference.createData()
    flange = reference.getFrameId("link8")
    # libfranka's default F_T_EE with the Franka Hand (franky-sim's tcp): -45° about z, 0.1034 m.
    hand = pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, -np.pi / 4), np.array([0.0, 0.0, 0.1034]))
    np.testing.assert_allclose(reference.lowerPositionLimit, ARM.limits.lower)
    np.testing.assert_allclose(reference.upperPositionLimit, ARM.limits.upper)
    np.testing.assert_allclose(reference.velocityLimit, ARM.limits.velocity)
    rng = np.random.default_rng(0)
    worst = 0.0
    for _ in range(1000):
        q = rng.uniform(ARM.limits.lower, ARM.limits.upper)
        pin.framesForwardKinematics(reference, data, q)
        expected = pin.SE3ToXYZQUAT(data.oMf[flange] * hand)
        got = ARM.fk(q)
        worst = max(worst, float(np.linalg.norm(got[:3] - expected[:3])))
        assert abs(abs(float(np.dot(got[3:], expected[3:]))) - 1.0) < 1e-12
    assert worst < 1e-12
