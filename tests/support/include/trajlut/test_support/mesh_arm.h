#pragma once
// A 6-DOF arm described as real descriptions do (UR-style kinematics, mesh
// collision geometry in STL and OBJ, a continuous last wrist joint, a
// two-finger gripper whose second finger mimics the first), written by the
// tests into a directory: arm.urdf and meshes/.
#include <filesystem>
#include <fstream>
#include <string>

#include "trajlut/test_support/meshes.h"

namespace trajlut::test_support {

inline void write_text(const std::filesystem::path& path, const std::string& text) {
  std::filesystem::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

// The arm's links with mesh collisions (those `trajlut fit` reports).
inline const char* const kMeshArmLinks[] = {"base_link", "shoulder_link", "upper_arm_link", "forearm_link",
                                            "wrist_1_link", "wrist_2_link", "wrist_3_link"};

inline std::string mesh_arm_urdf() {
  return R"(<?xml version="1.0"?>
<robot name="mesh_arm">
  <link name="base_link">
    <inertial><mass value="4.0"/><inertia ixx="0.0044" iyy="0.0044" izz="0.0072" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision name="base_shell"><geometry><mesh filename="meshes/base.stl"/></geometry></collision>
  </link>
  <link name="shoulder_link">
    <inertial><mass value="3.7"/><inertia ixx="0.0103" iyy="0.0103" izz="0.0067" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision name="shoulder_shell"><geometry><mesh filename="meshes/shoulder.stl"/></geometry></collision>
  </link>
  <link name="upper_arm_link">
    <inertial><origin xyz="0 0 0.2125"/><mass value="8.4"/><inertia ixx="0.134" iyy="0.134" izz="0.0151" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision name="upper_arm_shell"><geometry><mesh filename="meshes/upper_arm.obj"/></geometry></collision>
  </link>
  <link name="forearm_link">
    <inertial><origin xyz="0 0 0.196"/><mass value="2.3"/><inertia ixx="0.0312" iyy="0.0312" izz="0.0041" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision name="forearm_shell"><geometry><mesh filename="meshes/forearm.stl" scale="0.001 0.001 0.001"/></geometry></collision>
  </link>
  <link name="wrist_1_link">
    <inertial><mass value="1.2"/><inertia ixx="0.0022" iyy="0.0022" izz="0.0021" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision name="wrist_1_shell"><origin rpy="1.5707963267948966 0 0"/><geometry><mesh filename="meshes/wrist.obj"/></geometry></collision>
  </link>
  <link name="wrist_2_link">
    <inertial><mass value="1.2"/><inertia ixx="0.0022" iyy="0.0022" izz="0.0021" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision name="wrist_2_shell"><geometry><mesh filename="meshes/wrist.obj"/></geometry></collision>
  </link>
  <link name="wrist_3_link">
    <inertial><mass value="0.19"/><inertia ixx="0.0001" iyy="0.0001" izz="0.0002" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision name="wrist_3_shell"><origin rpy="1.5707963267948966 0 0"/><geometry><mesh filename="meshes/wrist.obj"/></geometry></collision>
  </link>
  <link name="tool0"/>
  <link name="finger_left"><collision name="pad_left"><geometry><box size="0.01 0.02 0.04"/></geometry></collision></link>
  <link name="finger_right"><collision name="pad_right"><geometry><box size="0.01 0.02 0.04"/></geometry></collision></link>

  <joint name="shoulder_pan_joint" type="revolute"><parent link="base_link"/><child link="shoulder_link"/>
    <origin xyz="0 0 0.089159"/><axis xyz="0 0 1"/><limit lower="-6.28" upper="6.28" velocity="3.15" effort="150"/></joint>
  <joint name="shoulder_lift_joint" type="revolute"><parent link="shoulder_link"/><child link="upper_arm_link"/>
    <origin xyz="0 0.13585 0" rpy="0 1.5707963267948966 0"/><axis xyz="0 1 0"/><limit lower="-6.28" upper="6.28" velocity="3.15" effort="150"/></joint>
  <joint name="elbow_joint" type="revolute"><parent link="upper_arm_link"/><child link="forearm_link"/>
    <origin xyz="0 -0.1197 0.425"/><axis xyz="0 1 0"/><limit lower="-3.14" upper="3.14" velocity="3.15" effort="150"/></joint>
  <joint name="wrist_1_joint" type="revolute"><parent link="forearm_link"/><child link="wrist_1_link"/>
    <origin xyz="0 0 0.39225" rpy="0 1.5707963267948966 0"/><axis xyz="0 1 0"/><limit lower="-6.28" upper="6.28" velocity="3.2" effort="28"/></joint>
  <joint name="wrist_2_joint" type="revolute"><parent link="wrist_1_link"/><child link="wrist_2_link"/>
    <origin xyz="0 0.093 0"/><axis xyz="0 0 1"/><limit lower="-6.28" upper="6.28" velocity="3.2" effort="28"/></joint>
  <joint name="wrist_3_joint" type="continuous"><parent link="wrist_2_link"/><child link="wrist_3_link"/>
    <origin xyz="0 0 0.09465"/><axis xyz="0 1 0"/><limit velocity="3.2" effort="28"/></joint>
  <joint name="tool0_fixed_joint" type="fixed"><parent link="wrist_3_link"/><child link="tool0"/>
    <origin xyz="0 0.0823 0" rpy="-1.5707963267948966 0 0"/></joint>
  <joint name="finger_left_joint" type="prismatic"><parent link="tool0"/><child link="finger_left"/>
    <origin xyz="0 0 0.03"/><axis xyz="0 1 0"/><limit lower="0" upper="0.04" velocity="0.1" effort="20"/></joint>
  <joint name="finger_right_joint" type="prismatic"><parent link="tool0"/><child link="finger_right"/>
    <origin xyz="0 0 0.03"/><axis xyz="0 -1 0"/><limit lower="0" upper="0.04" velocity="0.1" effort="20"/>
    <mimic joint="finger_left_joint" multiplier="1" offset="0"/></joint>
</robot>
)";
}

// Writes arm.urdf and its meshes (all closed, outward-oriented) under dir.
inline void write_mesh_arm(const std::filesystem::path& dir) {
  write_text(dir / "arm.urdf", mesh_arm_urdf());
  write_text(dir / "meshes/base.stl", to_stl(cylinder_mesh(0.075, 0.0, 0.09)));
  write_text(dir / "meshes/shoulder.stl", to_stl(cylinder_mesh(0.06, -0.06, 0.08)));
  write_text(dir / "meshes/upper_arm.obj", to_obj(cylinder_mesh(0.055, 0.05, 0.40)));
  // Millimetres, as many CAD exports are (the URDF scales it by 0.001).
  write_text(dir / "meshes/forearm.stl", to_stl(cylinder_mesh(45.0, 40.0, 350.0)));
  write_text(dir / "meshes/wrist.obj", to_obj(cylinder_mesh(0.04, -0.045, 0.045)));
}

}  // namespace trajlut::test_support
