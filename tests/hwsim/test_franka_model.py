"""The bundled FR3 model against franky-sim's: the kinematics of its URDF (franka_description's),
the joint limits of its MuJoCo model (the FR3's joint space limits, which libfranka enforces)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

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
    simulated = _mujoco_ranges(URDF_PATH.parent / "fr3.xml")
    np.testing.assert_allclose(simulated[:, 0], ARM.limits.lower)
    np.testing.assert_allclose(simulated[:, 1], ARM.limits.upper)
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


def _mujoco_ranges(path: Path) -> np.ndarray:
    """(7, 2) ranges [rad] of the MuJoCo model's joints fr3_joint1..7."""
    ranges = {
        j.get("name"): [float(v) for v in str(j.get("range")).split()]
        for j in ET.parse(path).getroot().iter("joint")
        if j.get("range") is not None
    }
    return np.array([ranges[f"fr3_joint{k}"] for k in range(1, 8)])
