<?xml version="1.0"?>
<!-- Franka Research 3 for this project: joint origins, axes and velocity limits as in franka_description (Apache-2.0, Franka Robotics GmbH); position limits the FR3's joint space limits that libfranka enforces (Franka's robot and interface specifications; the same in franky-sim's MuJoCo model), narrower than franka_description's mechanical ones, which the arm refuses to be commanded to; the flange 0.107 m beyond joint 7, the Franka Hand turned -45 deg about z, tool centre point `tcp` 0.1034 m beyond the flange (libfranka's default F_T_EE for the hand: the tool pose franky reports). Collision bodies are cylinders, spheres and boxes written for this project around the housings (not the maker's meshes); masses rough. -->
<robot name="fr3">
  <link name="link0">
    <inertial><origin xyz="0 0 0"/><mass value="2.4"/><inertia ixx="0.024" ixy="0" ixz="0" iyy="0.024" iyz="0" izz="0.024"/></inertial>
    <visual><origin xyz="-0.04 0 0.07" rpy="0 0 0"/><geometry><cylinder radius="0.09" length="0.14"/></geometry></visual>
    <collision><origin xyz="-0.04 0 0.07" rpy="0 0 0"/><geometry><cylinder radius="0.09" length="0.14"/></geometry></collision>
  </link>
  <link name="link1">
    <inertial><origin xyz="0 0 0"/><mass value="2.9"/><inertia ixx="0.029" ixy="0" ixz="0" iyy="0.029" iyz="0" izz="0.029"/></inertial>
    <visual><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><cylinder radius="0.065" length="0.2"/></geometry></visual>
    <collision><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><cylinder radius="0.065" length="0.2"/></geometry></collision>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.07"/></geometry></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.07"/></geometry></collision>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="link0"/><child link="link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.7437" upper="2.7437" velocity="2.62" effort="87"/>
  </joint>
  <link name="link2">
    <inertial><origin xyz="0 0 0"/><mass value="2.9"/><inertia ixx="0.029" ixy="0" ixz="0" iyy="0.029" iyz="0" izz="0.029"/></inertial>
    <visual><origin xyz="0 -0.08 0" rpy="1.5707963267949 0 0"/><geometry><cylinder radius="0.065" length="0.16"/></geometry></visual>
    <collision><origin xyz="0 -0.08 0" rpy="1.5707963267949 0 0"/><geometry><cylinder radius="0.065" length="0.16"/></geometry></collision>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267949 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7837" upper="1.7837" velocity="2.62" effort="87"/>
  </joint>
  <link name="link3">
    <inertial><origin xyz="0 0 0"/><mass value="2.2"/><inertia ixx="0.022" ixy="0" ixz="0" iyy="0.022" iyz="0" izz="0.022"/></inertial>
    <visual><origin xyz="0 0 -0.07" rpy="0 0 0"/><geometry><cylinder radius="0.06" length="0.14"/></geometry></visual>
    <collision><origin xyz="0 0 -0.07" rpy="0 0 0"/><geometry><cylinder radius="0.06" length="0.14"/></geometry></collision>
    <visual><origin xyz="0.0825 0 0" rpy="0 0 0"/><geometry><sphere radius="0.07"/></geometry></visual>
    <collision><origin xyz="0.0825 0 0" rpy="0 0 0"/><geometry><sphere radius="0.07"/></geometry></collision>
  </link>
  <joint name="joint3" type="revolute">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267949 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9007" upper="2.9007" velocity="2.62" effort="87"/>
  </joint>
  <link name="link4">
    <inertial><origin xyz="0 0 0"/><mass value="2.6"/><inertia ixx="0.026" ixy="0" ixz="0" iyy="0.026" iyz="0" izz="0.026"/></inertial>
    <visual><origin xyz="0 0.05 0" rpy="1.5707963267949 0 0"/><geometry><cylinder radius="0.06" length="0.1"/></geometry></visual>
    <collision><origin xyz="0 0.05 0" rpy="1.5707963267949 0 0"/><geometry><cylinder radius="0.06" length="0.1"/></geometry></collision>
  </link>
  <joint name="joint4" type="revolute">
    <parent link="link3"/><child link="link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267949 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0421" upper="-0.1518" velocity="2.62" effort="87"/>
  </joint>
  <link name="link5">
    <inertial><origin xyz="0 0 0"/><mass value="2.3"/><inertia ixx="0.023" ixy="0" ixz="0" iyy="0.023" iyz="0" izz="0.023"/></inertial>
    <visual><origin xyz="0 0 -0.17" rpy="0 0 0"/><geometry><cylinder radius="0.055" length="0.26"/></geometry></visual>
    <collision><origin xyz="0 0 -0.17" rpy="0 0 0"/><geometry><cylinder radius="0.055" length="0.26"/></geometry></collision>
    <visual><origin xyz="0 0.06 -0.05" rpy="0 0 0"/><geometry><sphere radius="0.05"/></geometry></visual>
    <collision><origin xyz="0 0.06 -0.05" rpy="0 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
  <joint name="joint5" type="revolute">
    <parent link="link4"/><child link="link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267949 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8065" upper="2.8065" velocity="5.26" effort="12"/>
  </joint>
  <link name="link6">
    <inertial><origin xyz="0 0 0"/><mass value="1.8"/><inertia ixx="0.018" ixy="0" ixz="0" iyy="0.018" iyz="0" izz="0.018"/></inertial>
    <visual><origin xyz="0.044 0 0" rpy="0 1.5707963267949 0"/><geometry><cylinder radius="0.05" length="0.09"/></geometry></visual>
    <collision><origin xyz="0.044 0 0" rpy="0 1.5707963267949 0"/><geometry><cylinder radius="0.05" length="0.09"/></geometry></collision>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.06"/></geometry></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.06"/></geometry></collision>
  </link>
  <joint name="joint6" type="revolute">
    <parent link="link5"/><child link="link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267949 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.5445" upper="4.5169" velocity="4.18" effort="12"/>
  </joint>
  <link name="link7">
    <inertial><origin xyz="0 0 0"/><mass value="0.8"/><inertia ixx="0.008" ixy="0" ixz="0" iyy="0.008" iyz="0" izz="0.008"/></inertial>
    <visual><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry><cylinder radius="0.045" length="0.08"/></geometry></visual>
    <collision><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry><cylinder radius="0.045" length="0.08"/></geometry></collision>
  </link>
  <joint name="joint7" type="revolute">
    <parent link="link6"/><child link="link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267949 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0159" upper="3.0159" velocity="5.26" effort="12"/>
  </joint>
  <link name="flange"/>
  <joint name="flange_joint" type="fixed"><parent link="link7"/><child link="flange"/><origin xyz="0 0 0.107" rpy="0 0 0"/></joint>
  <link name="hand">
    <inertial><origin xyz="0 0 0"/><mass value="0.7"/><inertia ixx="0.007" ixy="0" ixz="0" iyy="0.007" iyz="0" izz="0.007"/></inertial>
    <visual><origin xyz="0 0 0.035" rpy="0 0 0"/><geometry><box size="0.06 0.2 0.07"/></geometry></visual>
    <collision><origin xyz="0 0 0.035" rpy="0 0 0"/><geometry><box size="0.06 0.2 0.07"/></geometry></collision>
    <visual><origin xyz="0 0 0.08" rpy="0 0 0"/><geometry><box size="0.03 0.06 0.05"/></geometry></visual>
    <collision><origin xyz="0 0 0.08" rpy="0 0 0"/><geometry><box size="0.03 0.06 0.05"/></geometry></collision>
  </link>
  <joint name="hand_joint" type="fixed"><parent link="flange"/><child link="hand"/><origin xyz="0 0 0" rpy="0 0 -0.785398163397448"/></joint>
  <link name="tcp"/>
  <joint name="tcp_joint" type="fixed"><parent link="hand"/><child link="tcp"/><origin xyz="0 0 0.1034" rpy="0 0 0"/></joint>
</robot>
