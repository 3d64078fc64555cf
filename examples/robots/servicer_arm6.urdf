<?xml version="1.0"?>
<!-- servicer_arm6.urdf: a 6-DOF anthropomorphic arm (yaw, pitch, pitch, roll, pitch, roll) for trajlut examples.
  Every joint frame is aligned with its parent's (rpy 0), so at q = 0 the arm stands straight up along z;
  pitch joints turn about y (positive: z tips toward +x), roll/yaw joints about z.
  Lengths: 0.15 m mount to J1, 0.10 m J1 to J2 (shoulder), 0.42 m upper arm (J2-J3), 0.32 + 0.08 m
  forearm (J3-J4-J5), 0.08 m wrist (J5-J6), 0.046 m J6 to the flange: about the reach of a 1.1 m
  class space arm.  Limits: +-170 deg (yaw/roll), +-120 deg (pitch); 85-135 deg/s.
  Masses and inertias: uniform solid cylinders of the capsules' size, rounded (illustrative, not a product's data).
  Collision: every moving link is one capsule from its joint to the next, in trajlut's convention
  ("cylinder whose collision name starts with capsule = a capsule of that radius whose cap centres are
  `length` apart").  The gripper is a 1 kg box (0.08 x 0.10 x 0.10 m) on the flange. -->
<robot name="servicer_arm6">
  <link name="arm_link_0">
    <inertial><origin xyz="0 0 0.075" rpy="0 0 0"/><mass value="4.0"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.013"/></inertial>
    <collision name="capsule_link_0"><origin xyz="0 0 0.075" rpy="0 0 0"/><geometry><cylinder radius="0.07" length="0.15"/></geometry></collision>
  </link>
  <link name="arm_link_1">
    <inertial><origin xyz="0 0 0.05" rpy="0 0 0"/><mass value="3.0"/><inertia ixx="0.006" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.006"/></inertial>
    <collision name="capsule_link_1"><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry><cylinder radius="0.065" length="0.10"/></geometry></collision>
  </link>
  <link name="arm_link_2">
    <inertial><origin xyz="0 0 0.21" rpy="0 0 0"/><mass value="5.0"/><inertia ixx="0.08" ixy="0" ixz="0" iyy="0.08" iyz="0" izz="0.009"/></inertial>
    <collision name="capsule_link_2"><origin xyz="0 0 0.21" rpy="0 0 0"/><geometry><cylinder radius="0.06" length="0.42"/></geometry></collision>
  </link>
  <link name="arm_link_3">
    <inertial><origin xyz="0 0 0.16" rpy="0 0 0"/><mass value="3.0"/><inertia ixx="0.028" ixy="0" ixz="0" iyy="0.028" iyz="0" izz="0.004"/></inertial>
    <collision name="capsule_link_3"><origin xyz="0 0 0.16" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.32"/></geometry></collision>
  </link>
  <link name="arm_link_4">
    <inertial><origin xyz="0 0 0.04" rpy="0 0 0"/><mass value="1.5"/><inertia ixx="0.0016" ixy="0" ixz="0" iyy="0.0016" iyz="0" izz="0.0015"/></inertial>
    <collision name="capsule_link_4"><origin xyz="0 0 0.04" rpy="0 0 0"/><geometry><cylinder radius="0.045" length="0.08"/></geometry></collision>
  </link>
  <link name="arm_link_5">
    <inertial><origin xyz="0 0 0.04" rpy="0 0 0"/><mass value="1.2"/><inertia ixx="0.0013" ixy="0" ixz="0" iyy="0.0013" iyz="0" izz="0.0012"/></inertial>
    <collision name="capsule_link_5"><origin xyz="0 0 0.04" rpy="0 0 0"/><geometry><cylinder radius="0.045" length="0.08"/></geometry></collision>
  </link>
  <link name="arm_link_6">
    <inertial><origin xyz="0 0 0.023" rpy="0 0 0"/><mass value="0.5"/><inertia ixx="0.0003" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0004"/></inertial>
  </link>
  <link name="gripper">
    <inertial><origin xyz="0 0 0.05" rpy="0 0 0"/><mass value="1.0"/><inertia ixx="0.001666666667" ixy="0" ixz="0" iyy="0.001366666667" iyz="0" izz="0.001366666667"/></inertial>
    <collision name="gripper_body"><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry><box size="0.08 0.10 0.10"/></geometry></collision>
  </link>
  <joint name="arm_joint_1" type="revolute"><parent link="arm_link_0"/><child link="arm_link_1"/><origin xyz="0 0 0.15" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-2.96705972839" upper="2.96705972839" effort="300" velocity="1.483529864195"/></joint>
  <joint name="arm_joint_2" type="revolute"><parent link="arm_link_1"/><child link="arm_link_2"/><origin xyz="0 0 0.10" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-2.094395102393" upper="2.094395102393" effort="300" velocity="1.483529864195"/></joint>
  <joint name="arm_joint_3" type="revolute"><parent link="arm_link_2"/><child link="arm_link_3"/><origin xyz="0 0 0.42" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-2.094395102393" upper="2.094395102393" effort="300" velocity="1.745329251994"/></joint>
  <joint name="arm_joint_4" type="revolute"><parent link="arm_link_3"/><child link="arm_link_4"/><origin xyz="0 0 0.32" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-2.96705972839" upper="2.96705972839" effort="300" velocity="2.268928027593"/></joint>
  <joint name="arm_joint_5" type="revolute"><parent link="arm_link_4"/><child link="arm_link_5"/><origin xyz="0 0 0.08" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-2.094395102393" upper="2.094395102393" effort="300" velocity="2.356194490192"/></joint>
  <joint name="arm_joint_6" type="revolute"><parent link="arm_link_5"/><child link="arm_link_6"/><origin xyz="0 0 0.08" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-2.96705972839" upper="2.96705972839" effort="300" velocity="2.356194490192"/></joint>
  <joint name="gripper_mount" type="fixed"><parent link="arm_link_6"/><child link="gripper"/><origin xyz="0 0 0.046" rpy="0 0 0"/></joint>
</robot>
