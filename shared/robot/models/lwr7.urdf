<?xml version="1.0"?>
<!-- A 7-DoF arm with KUKA LWR IV-like geometry, written for this project (not KUKA data).
     Base to shoulder (a2 axis) 0.31 m, shoulder to elbow (a4) 0.40 m, elbow to wrist (a6) 0.39 m,
     wrist to flange 0.078 m, tool centre point `tcp` 0.10 m beyond the flange (parallel gripper).
     Axes z, y, z, -y, z, y, z as on the LWR; limits +-170/120 deg; velocity limits in rad/s.
     Straight up at q = 0: tcp at z = 1.278 m. Cylinders only (visual = collision). -->
<robot name="lwr7">
  <link name="lwr_base">
    <inertial><origin xyz="0 0 0.055"/><mass value="4.0"/><inertia ixx="0.0155" ixy="0" ixz="0" iyy="0.0155" iyz="0" izz="0.0200"/></inertial>
    <visual>
      <origin xyz="0 0 0.055" rpy="0 0 0"/>
      <geometry><cylinder radius="0.1" length="0.11"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.055" rpy="0 0 0"/>
      <geometry><cylinder radius="0.1" length="0.11"/></geometry>
    </collision>
  </link>
  <link name="lwr_link_1">
    <inertial>
      <origin xyz="0 0 0.1"/>
      <mass value="2.7"/>
      <inertia ixx="0.01231" ixy="0" ixz="0" iyy="0.01231" iyz="0" izz="0.006615"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.2"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.2"/></geometry>
    </collision>
  </link>
  <joint name="lwr_a1" type="revolute">
    <parent link="lwr_base"/><child link="lwr_link_1"/>
    <origin xyz="0 0 0.11" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967060" upper="2.967060" velocity="1.919862" effort="176"/>
  </joint>
  <link name="lwr_link_2">
    <inertial>
      <origin xyz="0 0 0.1"/>
      <mass value="2.7"/>
      <inertia ixx="0.01231" ixy="0" ixz="0" iyy="0.01231" iyz="0" izz="0.006615"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.2"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.2"/></geometry>
    </collision>
  </link>
  <joint name="lwr_a2" type="revolute">
    <parent link="lwr_link_1"/><child link="lwr_link_2"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.094395" upper="2.094395" velocity="1.919862" effort="176"/>
  </joint>
  <link name="lwr_link_3">
    <inertial>
      <origin xyz="0 0 0.1"/>
      <mass value="2.5"/>
      <inertia ixx="0.01097" ixy="0" ixz="0" iyy="0.01097" iyz="0" izz="0.005281"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.2"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.2"/></geometry>
    </collision>
  </link>
  <joint name="lwr_a3" type="revolute">
    <parent link="lwr_link_2"/><child link="lwr_link_3"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967060" upper="2.967060" velocity="2.234021" effort="100"/>
  </joint>
  <link name="lwr_link_4">
    <inertial>
      <origin xyz="0 0 0.1"/>
      <mass value="2.5"/>
      <inertia ixx="0.01097" ixy="0" ixz="0" iyy="0.01097" iyz="0" izz="0.005281"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.2"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.2"/></geometry>
    </collision>
  </link>
  <joint name="lwr_a4" type="revolute">
    <parent link="lwr_link_3"/><child link="lwr_link_4"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.094395" upper="2.094395" velocity="2.234021" effort="100"/>
  </joint>
  <link name="lwr_link_5">
    <inertial>
      <origin xyz="0 0 0.095"/>
      <mass value="1.7"/>
      <inertia ixx="0.006644" ixy="0" ixz="0" iyy="0.006644" iyz="0" izz="0.00306"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.095" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.19"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.095" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.19"/></geometry>
    </collision>
  </link>
  <joint name="lwr_a5" type="revolute">
    <parent link="lwr_link_4"/><child link="lwr_link_5"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967060" upper="2.967060" velocity="3.211406" effort="100"/>
  </joint>
  <link name="lwr_link_6">
    <inertial>
      <origin xyz="0 0 0.039"/>
      <mass value="1.6"/>
      <inertia ixx="0.002021" ixy="0" ixz="0" iyy="0.002021" iyz="0" izz="0.00242"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.039" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.078"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.039" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.078"/></geometry>
    </collision>
  </link>
  <joint name="lwr_a6" type="revolute">
    <parent link="lwr_link_5"/><child link="lwr_link_6"/>
    <origin xyz="0 0 0.19" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.094395" upper="2.094395" velocity="3.211406" effort="38"/>
  </joint>
  <link name="lwr_link_7">
  </link>
  <joint name="lwr_a7" type="revolute">
    <parent link="lwr_link_6"/><child link="lwr_link_7"/>
    <origin xyz="0 0 0.078" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967060" upper="2.967060" velocity="3.211406" effort="38"/>
  </joint>
  <link name="lwr_flange"/>
  <joint name="lwr_flange_joint" type="fixed">
    <parent link="lwr_link_7"/><child link="lwr_flange"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="gripper">
    <inertial><origin xyz="0 0 0.04"/><mass value="0.8"/><inertia ixx="0.0009" ixy="0" ixz="0" iyy="0.0009" iyz="0" izz="0.0006"/></inertial>
    <visual>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.08"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.08"/></geometry>
    </collision>
  </link>
  <joint name="gripper_mount" type="fixed">
    <parent link="lwr_flange"/><child link="gripper"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tcp"/>
  <joint name="tcp_joint" type="fixed">
    <parent link="lwr_flange"/><child link="tcp"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
  </joint>
</robot>
