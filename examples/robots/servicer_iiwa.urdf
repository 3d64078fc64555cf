<?xml version="1.0"?>
<!-- servicer_iiwa.urdf: a 7-DOF arm with KUKA LBR iiwa 14 R820-like kinematics, for trajlut examples.
  Joint origins/axes: as in the iiwa_stack iiwa14.xacro (IFL-CAMP), i.e. link lengths 0.36 (base-J2),
  0.42 (J2-J4), 0.40 (J4-J6), 0.126 (J6-flange) m from the KUKA datasheet.
  Position limits: +-170/120/170/120/170/120/175 deg; velocity limits 85/85/100/75/130/135/135 deg/s
  (LBR iiwa 14 R820 datasheet), written here in rad and rad/s.
  Masses, COMs, inertias: the approximate values of iiwa_stack's iiwa14.xacro (not KUKA-certified data).
  Collision: every moving link is one capsule from its joint to the next joint, written with the trajlut
  convention "cylinder whose collision name starts with capsule = a capsule of that radius whose cap
  centres are `length` apart". Radii 0.065-0.045 m approximate the iiwa link shells (outer diameter roughly 0.12-0.14 m).
  iiwa_link_0 uses a plain cylinder, which trajlut replaces by the enclosing capsule.
  The gripper is a 1 kg box (0.08 x 0.10 x 0.10 m) on the flange; its tool point is set in the scenario. -->
<robot name="servicer_iiwa">
  <link name="iiwa_link_0">
    <inertial><origin xyz="-0.1 0 0.07" rpy="0 0 0"/><mass value="5.0"/><inertia ixx="0.05" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.03"/></inertial>
    <collision name="link_0_housing"><origin xyz="0 0 0.07" rpy="0 0 0"/><geometry><cylinder radius="0.09" length="0.14"/></geometry></collision>
  </link>
  <link name="iiwa_link_1">
    <inertial><origin xyz="0 -0.03 0.12" rpy="0 0 0"/><mass value="4.0"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.09" iyz="0" izz="0.02"/></inertial>
    <collision name="capsule_link_1"><origin xyz="0 0 0.10125" rpy="0 0 0"/><geometry><cylinder radius="0.065" length="0.2025"/></geometry></collision>
  </link>
  <link name="iiwa_link_2">
    <inertial><origin xyz="0.0003 0.059 0.042" rpy="0 0 0"/><mass value="4.0"/><inertia ixx="0.05" ixy="0" ixz="0" iyy="0.018" iyz="0" izz="0.044"/></inertial>
    <collision name="capsule_link_2"><origin xyz="0 0.10225 0" rpy="-1.570796326795 0 0"/><geometry><cylinder radius="0.065" length="0.2045"/></geometry></collision>
  </link>
  <link name="iiwa_link_3">
    <inertial><origin xyz="0 0.03 0.13" rpy="0 0 0"/><mass value="3.0"/><inertia ixx="0.08" ixy="0" ixz="0" iyy="0.075" iyz="0" izz="0.01"/></inertial>
    <collision name="capsule_link_3"><origin xyz="0 0 0.10775" rpy="0 0 0"/><geometry><cylinder radius="0.065" length="0.2155"/></geometry></collision>
  </link>
  <link name="iiwa_link_4">
    <inertial><origin xyz="0 0.067 0.034" rpy="0 0 0"/><mass value="2.7"/><inertia ixx="0.03" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.029"/></inertial>
    <collision name="capsule_link_4"><origin xyz="0 0.09225 0" rpy="-1.570796326795 0 0"/><geometry><cylinder radius="0.06" length="0.1845"/></geometry></collision>
  </link>
  <link name="iiwa_link_5">
    <inertial><origin xyz="0.0001 0.021 0.076" rpy="0 0 0"/><mass value="1.7"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.018" iyz="0" izz="0.005"/></inertial>
    <collision name="capsule_link_5"><origin xyz="0 0 0.10775" rpy="0 0 0"/><geometry><cylinder radius="0.055" length="0.2155"/></geometry></collision>
  </link>
  <link name="iiwa_link_6">
    <inertial><origin xyz="0 0.0006 0.0004" rpy="0 0 0"/><mass value="1.8"/><inertia ixx="0.005" ixy="0" ixz="0" iyy="0.0036" iyz="0" izz="0.0047"/></inertial>
    <collision name="capsule_link_6"><origin xyz="0 0.0405 0" rpy="-1.570796326795 0 0"/><geometry><cylinder radius="0.055" length="0.081"/></geometry></collision>
  </link>
  <link name="iiwa_link_7">
    <inertial><origin xyz="0 0 0.02" rpy="0 0 0"/><mass value="0.3"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
    <collision name="capsule_link_7"><origin xyz="0 0 0.0225" rpy="0 0 0"/><geometry><cylinder radius="0.045" length="0.045"/></geometry></collision>
  </link>
  <link name="iiwa_link_ee">
  </link>
  <link name="gripper">
    <inertial><origin xyz="0 0 0.05" rpy="0 0 0"/><mass value="1.0"/><inertia ixx="0.001666666667" ixy="0" ixz="0" iyy="0.001366666667" iyz="0" izz="0.001366666667"/></inertial>
    <collision name="gripper_body"><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry><box size="0.08 0.10 0.10"/></geometry></collision>
  </link>
  <joint name="iiwa_joint_1" type="revolute"><parent link="iiwa_link_0"/><child link="iiwa_link_1"/><origin xyz="0 0 0.1575" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-2.96705972839" upper="2.96705972839" effort="300" velocity="1.483529864195"/></joint>
  <joint name="iiwa_joint_2" type="revolute"><parent link="iiwa_link_1"/><child link="iiwa_link_2"/><origin xyz="0 0 0.2025" rpy="1.570796326795 0 3.14159265359"/><axis xyz="0 0 1"/><limit lower="-2.094395102393" upper="2.094395102393" effort="300" velocity="1.483529864195"/></joint>
  <joint name="iiwa_joint_3" type="revolute"><parent link="iiwa_link_2"/><child link="iiwa_link_3"/><origin xyz="0 0.2045 0" rpy="1.570796326795 0 3.14159265359"/><axis xyz="0 0 1"/><limit lower="-2.96705972839" upper="2.96705972839" effort="300" velocity="1.745329251994"/></joint>
  <joint name="iiwa_joint_4" type="revolute"><parent link="iiwa_link_3"/><child link="iiwa_link_4"/><origin xyz="0 0 0.2155" rpy="1.570796326795 0 0"/><axis xyz="0 0 1"/><limit lower="-2.094395102393" upper="2.094395102393" effort="300" velocity="1.308996938996"/></joint>
  <joint name="iiwa_joint_5" type="revolute"><parent link="iiwa_link_4"/><child link="iiwa_link_5"/><origin xyz="0 0.1845 0" rpy="-1.570796326795 3.14159265359 0"/><axis xyz="0 0 1"/><limit lower="-2.96705972839" upper="2.96705972839" effort="300" velocity="2.268928027593"/></joint>
  <joint name="iiwa_joint_6" type="revolute"><parent link="iiwa_link_5"/><child link="iiwa_link_6"/><origin xyz="0 0 0.2155" rpy="1.570796326795 0 0"/><axis xyz="0 0 1"/><limit lower="-2.094395102393" upper="2.094395102393" effort="300" velocity="2.356194490192"/></joint>
  <joint name="iiwa_joint_7" type="revolute"><parent link="iiwa_link_6"/><child link="iiwa_link_7"/><origin xyz="0 0.081 0" rpy="-1.570796326795 3.14159265359 0"/><axis xyz="0 0 1"/><limit lower="-3.05432619099" upper="3.05432619099" effort="300" velocity="2.356194490192"/></joint>
  <joint name="iiwa_joint_ee" type="fixed"><parent link="iiwa_link_7"/><child link="iiwa_link_ee"/><origin xyz="0 0 0.045" rpy="0 0 0"/></joint>
  <joint name="gripper_mount" type="fixed"><parent link="iiwa_link_ee"/><child link="gripper"/><origin xyz="0 0 0" rpy="0 0 0"/></joint>
</robot>
