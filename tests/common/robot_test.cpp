// RobotModel: URDF mapping, forward kinematics against hand-computed poses,
// Jacobians against finite differences, allocation-free hot paths.
#include <atomic>
#include <cstdlib>
#include <fstream>
#include <new>
#include <random>
#include <sstream>

#include <gtest/gtest.h>

#include "trajlut/common/robot.h"

#include "../alloc_counter.h"  // defines operator new: this file only

namespace trajlut {
namespace {

// Two revolute joints about z and a prismatic joint, plus a fixed tip frame;
// the second joint's origin is rotated (rpy) so its axis is not the parent's z.
const char* kChainUrdf = R"(<?xml version="1.0"?>
<robot name="chain3">
  <link name="root"/>
  <link name="l1">
    <inertial><origin xyz="0.25 0 0"/><mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.05"/></inertial>
    <collision name="capsule_l1"><origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.05" length="0.5"/></geometry></collision>
  </link>
  <link name="l2">
    <inertial><origin xyz="0 0 0.1"/><mass value="1"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.01"/></inertial>
    <collision name="housing"><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.04" length="0.2"/></geometry></collision>
  </link>
  <link name="l3">
    <collision><geometry><box size="0.1 0.2 0.3"/></geometry></collision>
    <collision><geometry><sphere radius="0.03"/></geometry></collision>
  </link>
  <link name="tip">
    <inertial><origin xyz="0 0 0"/><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
  </link>
  <joint name="j1" type="revolute"><parent link="root"/><child link="l1"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" velocity="2" effort="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.5 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" velocity="2" effort="1"/></joint>
  <joint name="j3" type="prismatic"><parent link="l2"/><child link="l3"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 0 2"/><limit lower="0" upper="0.3" velocity="0.5" effort="1"/></joint>
  <joint name="jtip" type="fixed"><parent link="l3"/><child link="tip"/><origin xyz="0.1 0 0"/></joint>
</robot>)";

Eigen::Isometry3d pose(const Eigen::Vector3d& p, const Eigen::Matrix3d& R = Eigen::Matrix3d::Identity()) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = R;
  X.translation() = p;
  return X;
}
Eigen::Matrix3d Rz(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }
Eigen::Matrix3d Rx(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix(); }

RobotModel chain(BaseType type = BaseType::kFixed) {
  BaseModel base;
  base.type = type;
  base.inertia.mass = 50;
  base.inertia.I_com = Eigen::Vector3d(4, 5, 6).asDiagonal();
  return RobotModel::from_urdf(kChainUrdf, "chain3.urdf", pose({0.1, -0.2, 0.3}, Rz(0.4)), base);
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(RobotModel, StructureAndFolding) {
  const RobotModel m = chain();
  ASSERT_EQ(m.n_joints(), 3);
  ASSERT_EQ(m.n_bodies(), 4);  // root, l1, l2, l3 (+tip folded into l3)
  EXPECT_EQ(m.joints()[0].name, "j1");
  EXPECT_EQ(m.joints()[2].type, JointType::kPrismatic);
  EXPECT_EQ(m.joints()[2].axis_J, Eigen::Vector3d(0, 0, 1));  // normalised from (0 0 2)
  EXPECT_EQ(m.body_of_link("tip"), 3);
  EXPECT_EQ(m.bodies()[3].links, (std::vector<std::string>{"l3", "tip"}));
  // Folded inertia: l3 is massless, tip 0.5 kg at (0.1, 0, 0) of l3.
  EXPECT_DOUBLE_EQ(m.bodies()[3].inertia.mass, 0.5);
  EXPECT_NEAR((m.bodies()[3].inertia.p_BBcm - Eigen::Vector3d(0.1, 0, 0)).norm(), 0, 1e-15);
  EXPECT_DOUBLE_EQ(m.velocity_limits()[2], 0.5);
  EXPECT_DOUBLE_EQ(m.lower_limits()[1], -2);
  // Unnamed collisions are named "<link>#k".
  EXPECT_EQ(m.bodies()[3].shapes[0].name, "l3#0");
  EXPECT_EQ(m.bodies()[3].shapes[1].type, collision::ShapeType::kSphere);
  EXPECT_EQ(m.bodies()[3].shapes[0].type, collision::ShapeType::kObb);
  EXPECT_EQ(m.bodies()[3].shapes[0].half, Eigen::Vector3d(0.05, 0.1, 0.15));
}

TEST(RobotModel, CylinderMapsToEnclosingCapsuleAndCapsuleConvention) {
  const RobotModel m = chain();
  const CollisionShape& named = m.bodies()[1].shapes[0];  // "capsule_l1": the capsule itself
  EXPECT_EQ(named.type, collision::ShapeType::kCapsule);
  EXPECT_TRUE(named.exact);
  EXPECT_DOUBLE_EQ(named.radius, 0.05);
  EXPECT_DOUBLE_EQ(named.half_length, 0.25);
  const CollisionShape& cyl = m.bodies()[2].shapes[0];  // "housing": cylinder r 0.04, L 0.2
  EXPECT_EQ(cyl.type, collision::ShapeType::kCapsule);
  EXPECT_FALSE(cyl.exact);
  EXPECT_DOUBLE_EQ(cyl.radius, 0.04);
  EXPECT_DOUBLE_EQ(cyl.half_length, 0.1);
  // Enclosure: every point of the cylinder lies in the capsule (distance to
  // the segment <= r); the caps overhang the flat faces by r.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 2000; ++i) {
    const double rr = 0.04 * std::sqrt(std::abs(u(rng))), phi = 3.14159 * u(rng), z = 0.1 * u(rng);
    const Eigen::Vector3d p_G(rr * std::cos(phi), rr * std::sin(phi), z);
    const double zc = std::clamp(p_G.z(), -cyl.half_length, cyl.half_length);
    EXPECT_LE((p_G - Eigen::Vector3d(0, 0, zc)).norm(), cyl.radius + 1e-15);
  }
  // A point on the axis 0.99 r beyond the flat face is inside the capsule, outside the cylinder.
  const Eigen::Vector3d beyond(0, 0, 0.1 + 0.99 * 0.04);
  EXPECT_LT((beyond - Eigen::Vector3d(0, 0, 0.1)).norm(), cyl.radius);
}

TEST(RobotModel, ForwardKinematicsMatchesHandComputedChain) {
  const RobotModel m = chain();
  RobotData d(m);
  const Eigen::Isometry3d X_WBase = pose({1, 2, 3}, Rx(0.3) * Rz(-0.2));
  const Eigen::Isometry3d X_BaseRoot = pose({0.1, -0.2, 0.3}, Rz(0.4));
  for (const Eigen::Vector3d& q : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.7, -1.1, 0.25),
                                  Eigen::Vector3d(-2.5, 1.9, 0.05)}) {
    m.forward_kinematics(X_WBase, q, d);
    // By hand: X_W_l1 = X_WBase X_BaseRoot Trans(0,0,0.1) Rz(q1);
    // X_l1_l2 = Trans(0.5,0,0) Rx(pi/2) Rz(q2); X_l2_l3 = Trans(0,0,0.2 + q3); tip = l3 * Trans(0.1,0,0).
    const Eigen::Isometry3d l1 = X_WBase * X_BaseRoot * pose({0, 0, 0.1}, Rz(q[0]));
    const Eigen::Isometry3d l2 = l1 * pose({0.5, 0, 0}, Rx(M_PI / 2) * Rz(q[1]));
    const Eigen::Isometry3d l3 = l2 * pose({0, 0, 0.2 + q[2]});
    const Eigen::Isometry3d tip = l3 * pose({0.1, 0, 0});
    // 1e-14: a few rounded rotations of unit-size numbers.
    EXPECT_LT((d.X_WB[1].matrix() - l1.matrix()).norm(), 1e-14);
    EXPECT_LT((d.X_WB[2].matrix() - l2.matrix()).norm(), 1e-14);
    EXPECT_LT((d.X_WB[3].matrix() - l3.matrix()).norm(), 1e-14);
    EXPECT_LT((m.frame_pose(m.frame_index("tip"), d).matrix() - tip.matrix()).norm(), 1e-14);
    // Joint 2's axis in W is l1's rotation times Rx(pi/2) z = -y of l1.
    EXPECT_LT((d.axis_W.col(1) - l1.linear() * Eigen::Vector3d(0, -1, 0)).norm(), 1e-14);
  }
}

// Angular velocity from two rotations: log(R+ R-^T) / (2h).
Eigen::Vector3d fd_omega(const Eigen::Matrix3d& Rp, const Eigen::Matrix3d& Rm, double h) {
  const Eigen::AngleAxisd aa(Rp * Rm.transpose());
  return aa.angle() * aa.axis() / (2 * h);
}

void check_jacobian_fd(const RobotModel& m, const Eigen::VectorXd& q, int body, const Eigen::Vector3d& p_B) {
  RobotData d(m);
  const Eigen::Isometry3d X_WBase = pose({0.3, -0.1, 0.2}, Rz(0.7) * Rx(-0.4));
  m.forward_kinematics(X_WBase, q, d);
  const Eigen::Vector3d p_W = d.X_WB[body] * p_B;
  Matrix6Xd J(6, m.n_joints());
  m.point_jacobian(body, p_W, d, J);
  const double h = 1e-6;
  for (int j = 0; j < m.n_joints(); ++j) {
    Eigen::VectorXd qp = q, qm = q;
    qp[j] += h;
    qm[j] -= h;
    m.forward_kinematics(X_WBase, qp, d);
    const Eigen::Isometry3d Xp = d.X_WB[body];
    m.forward_kinematics(X_WBase, qm, d);
    const Eigen::Isometry3d Xm = d.X_WB[body];
    const Eigen::Vector3d v = (Xp * p_B - Xm * p_B) / (2 * h);
    const Eigen::Vector3d w = fd_omega(Xp.linear(), Xm.linear(), h);
    // Central differences at h = 1e-6: truncation ~h^2 = 1e-12, round-off ~1e-16/h = 1e-10.
    EXPECT_LT((J.col(j).head<3>() - v).norm(), 1e-8) << "joint " << j;
    EXPECT_LT((J.col(j).tail<3>() - w).norm(), 1e-8) << "joint " << j;
  }
}

TEST(RobotModel, JacobianMatchesFiniteDifferencesOnChain) {
  const RobotModel m = chain();
  check_jacobian_fd(m, Eigen::Vector3d(0.3, -0.8, 0.12), 3, {0.05, -0.02, 0.1});
  check_jacobian_fd(m, Eigen::Vector3d(-1.2, 0.4, 0.2), 2, {0.0, 0.1, 0.0});
}

TEST(RobotModel, JacobianMatchesFiniteDifferencesOnIiwa) {
  const std::string urdf = read_text(std::string(TRAJLUT_EXAMPLES_DIR) + "/robots/servicer_iiwa.urdf");
  const RobotModel m = RobotModel::from_urdf(urdf, "servicer_iiwa.urdf", Eigen::Isometry3d::Identity(), {});
  ASSERT_EQ(m.n_joints(), 7);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  for (int trial = 0; trial < 5; ++trial) {
    Eigen::VectorXd q(7);
    for (int j = 0; j < 7; ++j) q[j] = u(rng);
    check_jacobian_fd(m, q, m.body_of_link("gripper"), {0.01, 0.02, 0.15});
    check_jacobian_fd(m, q, 4, {0.0, 0.05, 0.0});
  }
}

TEST(RobotModel, HotPathsDoNotAllocate) {
  const RobotModel m = chain(BaseType::kFreeFloating);
  RobotData d(m);
  const Eigen::VectorXd q = Eigen::Vector3d(0.3, -0.5, 0.1), qdot = Eigen::Vector3d(0.2, 0.1, -0.05);
  Matrix6Xd J(6, 3), dq(6, 3), dqdot(6, 3);
  const Eigen::Isometry3d X = pose({1, 0, 0}, Rz(0.2));
  g_allocs = 0;
  g_count_allocs = true;
  m.forward_kinematics(X, q, d);
  m.point_jacobian(3, d.X_WB[3].translation(), d, J);
  m.system_inertia(d);
  const Vector6d nu = m.base_twist_local(q, qdot, d);
  const Vector6d nu2 = m.base_twist_local_derivatives(q, qdot, d, dq, dqdot);
  g_count_allocs = false;
  EXPECT_EQ(g_allocs.load(), 0);
  EXPECT_LT((nu - nu2).norm(), 1e-15);
}

// The base integrators allocate nothing once RobotData is sized for m and the
// outputs hold the previous call's entries: the planner calls them in every
// NLopt evaluation.  Also when RobotData was made without m: only the first
// call with a new m sizes the workspace.
TEST(RobotModel, BaseIntegratorsDoNotAllocatePerCall) {
  const RobotModel m = chain(BaseType::kFreeFloating);
  constexpr int kVars = 5;
  // q_j(t) = z_j sin(t) + z_{j+3} t^2 / 2 (j < 3; z_5 unused): decision variables z.
  const JointTrajectorySensitivityFn sens = [](double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> qdot,
                                               Eigen::Ref<Eigen::MatrixXd> dq_dz, Eigen::Ref<Eigen::MatrixXd> dqdot_dz) {
    dq_dz.setZero();
    dqdot_dz.setZero();
    for (int j = 0; j < 3; ++j) {
      const double z_sin = 0.3 + 0.1 * j, z_sq = j < 2 ? 0.2 - 0.1 * j : 0.0;
      q[j] = z_sin * std::sin(t) + z_sq * t * t / 2;
      qdot[j] = z_sin * std::cos(t) + z_sq * t;
      dq_dz(j, j) = std::sin(t);
      dqdot_dz(j, j) = std::cos(t);
      if (j < 2) {
        dq_dz(j, 3 + j) = t * t / 2;
        dqdot_dz(j, 3 + j) = t;
      }
    }
  };
  const JointTrajectoryFn plain = [&sens](double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> qdot) {
    Eigen::Matrix<double, 3, kVars> a, b;  // fixed size: no heap
    sens(t, q, qdot, a, b);
  };
  // The structured overload's chain: here simply the dense product (the planner's skips zeros).
  const TwistSensitivityChainFn chain = [&sens](double t, const Matrix6Xd& nu_dq, const Matrix6Xd& nu_dqdot,
                                                Eigen::Ref<Eigen::MatrixXd> U) {
    Eigen::Vector3d q, qdot;
    Eigen::Matrix<double, 3, kVars> a, b;
    sens(t, q, qdot, a, b);
    U.noalias() = nu_dq * a;
    U.noalias() += nu_dqdot * b;
  };
  std::vector<double> t_via;
  for (int k = 0; k < 40; ++k) t_via.push_back(0.05 * k);
  BasePose initial;
  initial.p_W = {0.5, 0.1, -0.2};
  for (const int presized : {kVars, 0}) {
    RobotData d(m, presized);
    std::vector<BasePose> out, out_plain;
    std::vector<Eigen::MatrixXd> d_out;
    integrate_base_with_sensitivity(m, d, initial, sens, kVars, t_via, 2, out, d_out);  // sizes out, d_out
    integrate_base(m, d, initial, plain, t_via, 2, out_plain);
    const std::vector<BasePose> first = out;
    std::vector<BasePose> out_chain;
    std::vector<Eigen::MatrixXd> d_chain;
    integrate_base_with_sensitivity(m, d, initial, plain, chain, kVars, t_via, 2, out_chain, d_chain);
    g_allocs = 0;
    g_count_allocs = true;
    integrate_base_with_sensitivity(m, d, initial, sens, kVars, t_via, 2, out, d_out);
    integrate_base(m, d, initial, plain, t_via, 2, out_plain);
    integrate_base_with_sensitivity(m, d, initial, plain, chain, kVars, t_via, 2, out_chain, d_chain);
    g_count_allocs = false;
    EXPECT_EQ(g_allocs.load(), 0) << "RobotData presized for m = " << presized;
    // Both overloads integrate the same ODE: equal poses; the sensitivities
    // differ only by the products' summation order (1e-14 of their scale).
    for (std::size_t k = 0; k < t_via.size(); ++k) {
      EXPECT_EQ(out_chain[k].p_W, out[k].p_W);
      EXPECT_LE((d_chain[k] - d_out[k]).cwiseAbs().maxCoeff(), 1e-14 * d_out.back().cwiseAbs().maxCoeff()) << "via " << k;
    }
    // Same inputs, same results (the reused buffers carry nothing over), and the base moved.
    EXPECT_EQ(out.back().p_W, first.back().p_W);
    EXPECT_EQ(out_plain.back().p_W, out.back().p_W);
    EXPECT_GT((out.back().p_W - initial.p_W).norm(), 1e-3);
    EXPECT_GT(d_out.back().cwiseAbs().maxCoeff(), 1e-3);
  }
}

TEST(RobotModel, RejectsUnsupportedUrdf) {
  auto expect_error = [](const std::string& urdf, const std::string& needle) {
    try {
      RobotModel::from_urdf(urdf, "bad.urdf", Eigen::Isometry3d::Identity(), {});
      FAIL() << "expected RobotModelError containing " << needle;
    } catch (const RobotModelError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("bad.urdf"), std::string::npos) << e.what();
    }
  };
  const std::string head = R"(<robot name="r"><link name="a"/>)";
  expect_error("<robot", "not a valid URDF");
  expect_error(head + R"(<link name="b"><collision><geometry><mesh filename="x.stl"/></geometry></collision></link>
    <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint></robot>)",
               "link 'b'");
  expect_error(head + R"(<link name="b"/><joint name="jc" type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/></joint></robot>)",
               "joint 'jc': <limit> is required (velocity");
  expect_error(head + R"(<link name="b"/><joint name="jv" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="0" effort="1"/></joint></robot>)",
               "joint 'jv': velocity limit");
  expect_error(head + R"(<link name="b"/><joint name="f" type="fixed"><parent link="a"/><child link="b"/></joint></robot>)",
               "no revolute or prismatic joint");
  BaseModel massless;
  massless.type = BaseType::kFreeFloating;
  EXPECT_THROW(RobotModel::from_urdf(kChainUrdf, "c.urdf", Eigen::Isometry3d::Identity(), massless), RobotModelError);
}

TEST(RobotModel, ContinuousJointIsUnboundedRevolute) {
  const std::string urdf = R"(<robot name="r"><link name="a"/><link name="b"/>
    <joint name="wheel" type="continuous"><parent link="a"/><child link="b"/><origin xyz="0 0 0.1"/>
      <axis xyz="0 0 1"/><limit velocity="2" effort="1"/></joint></robot>)";
  const RobotModel m = RobotModel::from_urdf(urdf, "c.urdf", Eigen::Isometry3d::Identity(), {});
  ASSERT_EQ(m.n_joints(), 1);
  EXPECT_TRUE(m.joints()[0].continuous);
  EXPECT_EQ(m.joints()[0].type, JointType::kRevolute);
  EXPECT_EQ(m.lower_limits()[0], -std::numeric_limits<double>::infinity());
  EXPECT_EQ(m.upper_limits()[0], std::numeric_limits<double>::infinity());
  EXPECT_EQ(m.velocity_limits()[0], 2.0);
  // No wrap-around: 2 pi + 0.3 is a distinct coordinate with the pose of 0.3 (1e-12).
  RobotData d(m);
  Eigen::VectorXd q(1);
  q[0] = 2 * M_PI + 0.3;
  m.forward_kinematics(Eigen::Isometry3d::Identity(), q, d);
  const Eigen::Matrix3d R = d.X_WB[1].linear();
  EXPECT_NEAR(std::atan2(R(1, 0), R(0, 0)), 0.3, 1e-12);
}

TEST(RobotModel, LockedAndMimicJointsFoldIntoTheParent) {
  // A two-finger gripper as common descriptions write it: finger 2 mimics finger 1.
  const std::string urdf = R"(<robot name="g"><link name="a"/><link name="hand"/><link name="f1"/><link name="f2"/>
    <joint name="wrist" type="revolute"><parent link="a"/><child link="hand"/><axis xyz="0 0 1"/>
      <limit lower="-3" upper="3" velocity="1" effort="1"/></joint>
    <joint name="finger1" type="prismatic"><parent link="hand"/><child link="f1"/><axis xyz="0 1 0"/>
      <limit lower="0" upper="0.04" velocity="0.2" effort="1"/></joint>
    <joint name="finger2" type="prismatic"><parent link="hand"/><child link="f2"/><axis xyz="0 1 0"/>
      <limit lower="-0.04" upper="0" velocity="0.2" effort="1"/><mimic joint="finger1" multiplier="-1" offset="0"/></joint>
    </robot>)";
  try {
    RobotModel::from_urdf(urdf, "g.urdf", Eigen::Isometry3d::Identity(), {});
    FAIL() << "a mimic of a planned joint must be refused";
  } catch (const RobotModelError& e) {
    EXPECT_NE(std::string(e.what()).find("joint 'finger2' mimics joint 'finger1', which is planned"), std::string::npos)
        << e.what();
  }
  const RobotModel m = RobotModel::from_urdf(urdf, "g.urdf", Eigen::Isometry3d::Identity(), {}, {{"finger1", 0.03}});
  ASSERT_EQ(m.n_joints(), 1);
  EXPECT_EQ(m.joints()[0].name, "wrist");
  const int f1 = m.frame_index("f1"), f2 = m.frame_index("f2");
  ASSERT_GE(f1, 0);
  ASSERT_GE(f2, 0);
  EXPECT_EQ(m.frames()[f1].body, m.frames()[f2].body);
  EXPECT_NEAR(m.frames()[f1].X_BF.translation().y(), 0.03, 1e-15);
  EXPECT_NEAR(m.frames()[f2].X_BF.translation().y(), -0.03, 1e-15);
  EXPECT_THROW(RobotModel::from_urdf(urdf, "g.urdf", Eigen::Isometry3d::Identity(), {}, {{"finger1", 0.05}}),
               RobotModelError);
}

TEST(RobotModel, UrdfdomMessagesGoIntoTheOneLineError) {
  const std::string urdf = R"(<robot name="r"><link name="a"/>
    <joint name="j" type="revolute"><parent link="a"/><child link="missing"/><axis xyz="0 0 1"/>
      <limit lower="-1" upper="1" velocity="1" effort="1"/></joint></robot>)";
  try {
    RobotModel::from_urdf(urdf, "m.urdf", Eigen::Isometry3d::Identity(), {});
    FAIL() << "expected RobotModelError";
  } catch (const RobotModelError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("m.urdf: not a valid URDF (urdfdom: "), std::string::npos) << what;
    EXPECT_NE(what.find("missing"), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace trajlut
