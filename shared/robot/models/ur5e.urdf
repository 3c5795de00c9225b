<?xml version="1.0"?>
<!-- Universal Robots UR5e for this project: UR's published DH parameters (d1 0.1625, a2 -0.425, a3 -0.3922, d4 0.1333, d5 0.0997, d6 0.0996 m), one URDF joint per DH row, limits +-360 deg (elbow +-180 deg), 180 deg/s. A parallel gripper on the flange (`tool0`), tool centre point `tcp` 0.15 m beyond it. Six joints: no redundancy. Collision bodies are simple shapes written for this project; masses rough. -->
<robot name="ur5e">
  <link name="base_link">
    <inertial><origin xyz="0 0 0"/><mass value="4"/><inertia ixx="0.04" ixy="0" ixz="0" iyy="0.04" iyz="0" izz="0.04"/></inertial>
    <visual><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry><cylinder radius="0.075" length="0.1"/></geometry></visual>
    <collision><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry><cylinder radius="0.075" length="0.1"/></geometry></collision>
  </link>
  <link name="shoulder_link">
    <inertial><origin xyz="0 0 0"/><mass value="3.7"/><inertia ixx="0.037" ixy="0" ixz="0" iyy="0.037" iyz="0" izz="0.037"/></inertial>
    <visual><origin xyz="0 0 0.13" rpy="0 0 0"/><geometry><cylinder radius="0.065" length="0.1"/></geometry></visual>
    <collision><origin xyz="0 0 0.13" rpy="0 0 0"/><geometry><cylinder radius="0.065" length="0.1"/></geometry></collision>
  </link>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/><child link="shoulder_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28319" upper="6.28319" velocity="3.14159" effort="150"/>
  </joint>
  <link name="upper_arm_link">
    <inertial><origin xyz="0 0 0"/><mass value="8.4"/><inertia ixx="0.084" ixy="0" ixz="0" iyy="0.084" iyz="0" izz="0.084"/></inertial>
    <visual><origin xyz="-0.2125 0 0.13" rpy="0 1.5707963267949 0"/><geometry><cylinder radius="0.055" length="0.5"/></geometry></visual>
    <collision><origin xyz="-0.2125 0 0.13" rpy="0 1.5707963267949 0"/><geometry><cylinder radius="0.055" length="0.5"/></geometry></collision>
    <visual><origin xyz="0 0 0.13" rpy="0 0 0"/><geometry><sphere radius="0.07"/></geometry></visual>
    <collision><origin xyz="0 0 0.13" rpy="0 0 0"/><geometry><sphere radius="0.07"/></geometry></collision>
  </link>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/><child link="upper_arm_link"/>
    <origin xyz="0 0 0.1625" rpy="1.5707963267949 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28319" upper="6.28319" velocity="3.14159" effort="150"/>
  </joint>
  <link name="forearm_link">
    <inertial><origin xyz="0 0 0"/><mass value="2.3"/><inertia ixx="0.023" ixy="0" ixz="0" iyy="0.023" iyz="0" izz="0.023"/></inertial>
    <visual><origin xyz="-0.196 0 0.02" rpy="0 1.5707963267949 0"/><geometry><cylinder radius="0.045" length="0.42"/></geometry></visual>
    <collision><origin xyz="-0.196 0 0.02" rpy="0 1.5707963267949 0"/><geometry><cylinder radius="0.045" length="0.42"/></geometry></collision>
    <visual><origin xyz="0 0 0.06" rpy="0 0 0"/><geometry><sphere radius="0.06"/></geometry></visual>
    <collision><origin xyz="0 0 0.06" rpy="0 0 0"/><geometry><sphere radius="0.06"/></geometry></collision>
  </link>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/><child link="forearm_link"/>
    <origin xyz="-0.425 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" velocity="3.14159" effort="150"/>
  </joint>
  <link name="wrist_1_link">
    <inertial><origin xyz="0 0 0"/><mass value="1.2"/><inertia ixx="0.012" ixy="0" ixz="0" iyy="0.012" iyz="0" izz="0.012"/></inertial>
    <visual><origin xyz="0 0 0.08" rpy="0 0 0"/><geometry><cylinder radius="0.045" length="0.11"/></geometry></visual>
    <collision><origin xyz="0 0 0.08" rpy="0 0 0"/><geometry><cylinder radius="0.045" length="0.11"/></geometry></collision>
  </link>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/><child link="wrist_1_link"/>
    <origin xyz="-0.3922 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28319" upper="6.28319" velocity="3.14159" effort="28"/>
  </joint>
  <link name="wrist_2_link">
    <inertial><origin xyz="0 0 0"/><mass value="1.2"/><inertia ixx="0.012" ixy="0" ixz="0" iyy="0.012" iyz="0" izz="0.012"/></inertial>
    <visual><origin xyz="0 0 0.07" rpy="0 0 0"/><geometry><cylinder radius="0.045" length="0.11"/></geometry></visual>
    <collision><origin xyz="0 0 0.07" rpy="0 0 0"/><geometry><cylinder radius="0.045" length="0.11"/></geometry></collision>
  </link>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/><child link="wrist_2_link"/>
    <origin xyz="0 0 0.1333" rpy="1.5707963267949 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28319" upper="6.28319" velocity="3.14159" effort="28"/>
  </joint>
  <link name="wrist_3_link">
    <inertial><origin xyz="0 0 0"/><mass value="0.25"/><inertia ixx="0.0025" ixy="0" ixz="0" iyy="0.0025" iyz="0" izz="0.0025"/></inertial>
    <visual><origin xyz="0 0 0.08" rpy="0 0 0"/><geometry><cylinder radius="0.04" length="0.04"/></geometry></visual>
    <collision><origin xyz="0 0 0.08" rpy="0 0 0"/><geometry><cylinder radius="0.04" length="0.04"/></geometry></collision>
  </link>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/><child link="wrist_3_link"/>
    <origin xyz="0 0 0.0997" rpy="-1.5707963267949 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28319" upper="6.28319" velocity="3.14159" effort="28"/>
  </joint>
  <link name="tool0"/>
  <joint name="tool0_joint" type="fixed"><parent link="wrist_3_link"/><child link="tool0"/><origin xyz="0 0 0.0996" rpy="0 0 0"/></joint>
  <link name="gripper">
    <inertial><origin xyz="0 0 0"/><mass value="0.9"/><inertia ixx="0.009" ixy="0" ixz="0" iyy="0.009" iyz="0" izz="0.009"/></inertial>
    <visual><origin xyz="0 0 0.04" rpy="0 0 0"/><geometry><box size="0.06 0.16 0.08"/></geometry></visual>
    <collision><origin xyz="0 0 0.04" rpy="0 0 0"/><geometry><box size="0.06 0.16 0.08"/></geometry></collision>
  </link>
  <joint name="gripper_joint" type="fixed"><parent link="tool0"/><child link="gripper"/><origin xyz="0 0 0" rpy="0 0 0"/></joint>
  <link name="tcp"/>
  <joint name="tcp_joint" type="fixed"><parent link="gripper"/><child link="tcp"/><origin xyz="0 0 0.15" rpy="0 0 0"/></joint>
</robot>
