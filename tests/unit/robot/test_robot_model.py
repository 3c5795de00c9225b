"""The bundled arm model and the URDF loader."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from shared.robot import (
    RobotModelError,
    UnknownFrame,
    arm_from_xml,
    bundled_urdf,
    load_arm,
)

PLANAR_2R = """<?xml version="1.0"?>
<robot name="planar">
  <link name="base"/>
  <link name="upper"/>
  <link name="lower"/>
  <link name="tip"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" velocity="2" effort="1"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/><child link="lower"/>
    <origin xyz="0.5 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" velocity="0" effort="1"/>
  </joint>
  <joint name="tip_joint" type="fixed">
    <parent link="lower"/><child link="tip"/><origin xyz="0.3 0 0"/>
  </joint>
</robot>
"""


def test_bundled_arm_has_lwr_joints_limits_and_a_tcp() -> None:
    arm = load_arm()
    assert arm.n_joints == 7
    assert arm.tool_frame == "tcp"
    deg = np.degrees(arm.limits.upper)
    np.testing.assert_allclose(deg, [170, 120, 170, 120, 170, 120, 170], atol=1e-4)
    np.testing.assert_allclose(arm.limits.lower, -arm.limits.upper)
    vel = np.degrees(arm.limits.velocity)
    assert np.all((vel >= 110 - 1e-3) & (vel <= 184 + 1e-3)), vel
    np.testing.assert_allclose(arm.home(), np.zeros(7))


def test_bundled_urdf_axes_alternate_like_the_lwr_and_geometry_is_cylinders() -> None:
    root = ET.parse(bundled_urdf()).getroot()
    axes = [j.find("axis").get("xyz") for j in root.iter("joint") if j.get("type") == "revolute"]  # type: ignore[union-attr]
    assert axes == ["0 0 1", "0 1 0", "0 0 1", "0 -1 0", "0 0 1", "0 1 0", "0 0 1"]
    shapes = {child.tag for geom in root.iter("geometry") for child in geom}
    assert shapes == {"cylinder"}
    assert len(list(root.iter("collision"))) == len(list(root.iter("visual"))) > 0


def test_missing_file_is_named_in_the_error(tmp_path: Path) -> None:
    missing = tmp_path / "nope.urdf"
    with pytest.raises(RobotModelError, match=r"not found.*nope\.urdf"):
        load_arm(missing)


def test_unknown_tool_frame_lists_the_frames() -> None:
    with pytest.raises(UnknownFrame, match=r"'gripper_tip'.*tcp") as info:
        load_arm(tool_frame="gripper_tip")
    assert "lwr_flange" in info.value.known


def test_not_a_urdf_is_refused(tmp_path: Path) -> None:
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot")
    with pytest.raises(RobotModelError, match=r"bad\.urdf"):
        load_arm(bad)


def test_continuous_joint_is_refused_with_a_hint() -> None:
    xml = PLANAR_2R.replace('name="elbow" type="revolute"', 'name="elbow" type="continuous"')
    with pytest.raises(RobotModelError, match="continuous"):
        arm_from_xml(xml, "tip")


def test_user_urdf_by_path_with_its_own_tool_frame(tmp_path: Path) -> None:
    path = tmp_path / "planar.urdf"
    path.write_text(PLANAR_2R)
    arm = load_arm(path, tool_frame="tip")
    assert arm.joint_names == ("shoulder", "elbow")
    # A missing velocity limit (0) means unlimited, not "may not move".
    assert arm.limits.velocity[1] == math.inf
    a, b = 0.4, -0.9
    pose = arm.fk([a, b])
    expected = [
        0.5 * math.cos(a) + 0.3 * math.cos(a + b),
        0.5 * math.sin(a) + 0.3 * math.sin(a + b),
    ]
    np.testing.assert_allclose(pose[:2], expected, atol=1e-12)
    np.testing.assert_allclose(pose[3:], [0, 0, math.sin((a + b) / 2), math.cos((a + b) / 2)])


def test_wrong_joint_count_is_refused() -> None:
    arm = load_arm()
    with pytest.raises(RobotModelError, match="7 joints, got 6"):
        arm.fk(np.zeros(6))
    with pytest.raises(RobotModelError, match="NaN"):
        arm.fk([0, 0, 0, float("nan"), 0, 0, 0])


def test_urdf_text_and_file_give_the_same_arm() -> None:
    from_text = arm_from_xml(bundled_urdf().read_text())
    q = np.linspace(-1.0, 1.0, 7)
    np.testing.assert_allclose(from_text.fk(q), load_arm().fk(q), atol=1e-15)
