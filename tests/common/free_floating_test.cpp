// Free-floating base: the integrated base motion conserves the system's
// (zero) linear and angular momentum and keeps its centre of mass fixed, the
// analytic twist derivatives match their finite-difference twin and the pose
// sensitivities match finite differences of the integrator.
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include <gtest/gtest.h>

#include "trajlut/common/robot.h"

namespace trajlut {
namespace {

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The iiwa-like arm on a LIGHT free-floating base (40 kg, offset COM, tilted
// mount), so that the base visibly moves: a sharper test than the 500 kg servicer.
RobotModel light_servicer() {
  BaseModel base;
  base.type = BaseType::kFreeFloating;
  base.inertia.mass = 40;
  base.inertia.p_BBcm = {0.05, -0.02, 0.1};
  base.inertia.I_com << 2.0, 0.1, 0.0, 0.1, 3.0, -0.2, 0.0, -0.2, 4.0;
  Eigen::Isometry3d mount = Eigen::Isometry3d::Identity();
  mount.translation() = Eigen::Vector3d(0.3, 0.1, 0.4);
  mount.linear() = Eigen::AngleAxisd(0.2, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  return RobotModel::from_urdf(read_text(std::string(TRAJLUT_EXAMPLES_DIR) + "/robots/servicer_iiwa.urdf"),
                               "servicer_iiwa.urdf", mount, base);
}

// q_j(t) = q0_j + a_j (sin(w_j t + phi_j) - sin(phi_j)): smooth, random, fixed seed.
struct SineTrajectory {
  Eigen::VectorXd q0, a, w, phi;
  explicit SineTrajectory(int n, unsigned seed) : q0(n), a(n), w(n), phi(n) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    for (int j = 0; j < n; ++j) {
      q0[j] = 0.6 * (2 * u(rng) - 1);
      a[j] = 0.3 + 0.5 * u(rng);
      w[j] = 0.8 + 1.7 * u(rng);
      phi[j] = 6.28 * u(rng);
    }
  }
  void operator()(double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> qdot) const {
    for (int j = 0; j < q0.size(); ++j) {
      q[j] = q0[j] + a[j] * (std::sin(w[j] * t + phi[j]) - std::sin(phi[j]));
      qdot[j] = a[j] * w[j] * std::cos(w[j] * t + phi[j]);
    }
  }
};

BasePose initial_pose() {
  BasePose p;
  p.p_W = {1.0, -0.5, 0.25};
  p.q_WBase = Eigen::Quaterniond(Eigen::AngleAxisd(0.6, Eigen::Vector3d(0.2, -1, 0.4).normalized()));
  return p;
}

// All bodies of the system (base first), for the independent momentum sum.
struct BodyState {
  double m;
  Eigen::Vector3d c_W;
  Eigen::Matrix3d R_W;
  Eigen::Matrix3d I_com_B;
};
std::vector<BodyState> body_states(const RobotModel& m, RobotData& d, const BasePose& base, const Eigen::VectorXd& q) {
  const Eigen::Isometry3d X_WBase = base.isometry();
  m.forward_kinematics(X_WBase, q, d);
  std::vector<BodyState> out;
  out.push_back({m.base().inertia.mass, X_WBase * m.base().inertia.p_BBcm, X_WBase.linear(), m.base().inertia.I_com});
  for (int k = 0; k < m.n_bodies(); ++k) {
    const auto& in = m.bodies()[k].inertia;
    out.push_back({in.mass, d.X_WB[k] * in.p_BBcm, d.X_WB[k].linear(), in.I_com});
  }
  return out;
}

TEST(FreeFloating, IntegratedBaseConservesMomentumAndCentreOfMass) {
  const RobotModel m = light_servicer();
  RobotData d(m);
  const SineTrajectory traj(m.n_joints(), 5);
  // Sample times: a 31-point via grid on [0, 3] s plus t +- h around four probe times,
  // for central differences of every body's motion (independent of H).
  const double h = 1e-4;
  std::vector<double> t_via;
  for (int k = 0; k <= 30; ++k) t_via.push_back(0.1 * k);
  const std::vector<double> probes = {0.55, 1.25, 2.05, 2.85};
  for (const double t : probes) {
    t_via.push_back(t - h);
    t_via.push_back(t);
    t_via.push_back(t + h);
  }
  std::sort(t_via.begin(), t_via.end());
  std::vector<BasePose> poses;
  integrate_base(m, d, initial_pose(), traj, t_via, 8, poses);
  ASSERT_EQ(poses.size(), t_via.size());

  Eigen::VectorXd q(m.n_joints()), qdot(m.n_joints());
  traj(0, q, qdot);
  const Eigen::Vector3d com0 = m.center_of_mass(initial_pose().isometry(), q, d);
  double max_com_drift = 0, max_base_shift = 0, max_base_turn = 0;
  for (std::size_t k = 0; k < t_via.size(); ++k) {
    traj(t_via[k], q, qdot);
    max_com_drift = std::max(max_com_drift, (m.center_of_mass(poses[k].isometry(), q, d) - com0).norm());
    max_base_shift = std::max(max_base_shift, (poses[k].p_W - initial_pose().p_W).norm());
    max_base_turn = std::max(max_base_turn, poses[k].q_WBase.angularDistance(initial_pose().q_WBase));
    EXPECT_NEAR(poses[k].q_WBase.norm(), 1.0, 1e-15);
  }
  // The base really moves (a 40 kg base under a 23 kg arm): centimetres and degrees.
  EXPECT_GT(max_base_shift, 0.02);
  EXPECT_GT(max_base_turn, 0.05);
  // The CoM is fixed up to the RK4 error (steps <= 12.5 ms, joint rates <= 2 rad/s):
  // observed 3.6e-11 m against 7.6 cm of base motion; bound 1e-9 m (~1e-8 relative).
  EXPECT_LT(max_com_drift, 1e-9);

  for (const double t : probes) {
    const auto at = [&](double tt) {
      const std::size_t k = static_cast<std::size_t>(std::find(t_via.begin(), t_via.end(), tt) - t_via.begin());
      traj(tt, q, qdot);
      return body_states(m, d, poses[k], q);
    };
    const auto minus = at(t - h), plus = at(t + h), now = at(t);
    Eigen::Vector3d P = Eigen::Vector3d::Zero(), L = Eigen::Vector3d::Zero();
    double scale_P = 0, scale_L = 0;
    for (std::size_t i = 0; i < now.size(); ++i) {
      const Eigen::Vector3d v = (plus[i].c_W - minus[i].c_W) / (2 * h);
      const Eigen::AngleAxisd aa(plus[i].R_W * minus[i].R_W.transpose());
      const Eigen::Vector3d w = aa.angle() * aa.axis() / (2 * h);
      const Eigen::Matrix3d I_W = now[i].R_W * now[i].I_com_B * now[i].R_W.transpose();
      P += now[i].m * v;
      L += now[i].c_W.cross(now[i].m * v) + I_W * w;
      scale_P += now[i].m * v.norm();
      scale_L += now[i].c_W.norm() * now[i].m * v.norm() + (I_W * w).norm();
    }
    // Relative to the sum of the bodies' momentum magnitudes.  The residual is the
    // central differences' truncation, (h w)^2 / 6 ~ 1e-9 at h = 1e-4 s (observed
    // <= 7e-10 for L, 7e-11 for P); the integrator adds less.  Bound 1e-8.
    EXPECT_LT(P.norm() / scale_P, 1e-8) << "t = " << t;
    EXPECT_LT(L.norm() / scale_L, 1e-8) << "t = " << t;
    // And the model's own momentum with its own base twist is zero to round-off.
    const Vector6d nu_W = m.base_twist(poses[0].isometry(), q, qdot, d);
    const Vector6d hm = m.momentum(poses[0].isometry(), nu_W, q, qdot, d);
    EXPECT_LT(hm.norm() / scale_P, 1e-12);
  }
}

// A branched tree with a prismatic joint, tilted axes and a massless link, so
// the subtree sums of the analytic d(twist)/dq meet every case the iiwa chain
// does not: two children on one body, a prismatic joint with revolute joints
// below it, a body contributing nothing.
const char* kTreeUrdf = R"(<?xml version="1.0"?>
<robot name="tree">
  <link name="root"><inertial><origin xyz="0 0 0.05"/><mass value="3"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.03"/></inertial></link>
  <link name="a"><inertial><origin xyz="0.1 0.02 0.2" rpy="0.3 0 0.2"/><mass value="4"/><inertia ixx="0.05" ixy="0.001" ixz="0" iyy="0.04" iyz="0.002" izz="0.02"/></inertial></link>
  <link name="b1"><inertial><origin xyz="0.2 0 0"/><mass value="2"/><inertia ixx="0.004" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>
  <link name="b2"><inertial><origin xyz="0 0.05 0.1"/><mass value="1.5"/><inertia ixx="0.01" ixy="0" ixz="0.001" iyy="0.01" iyz="0" izz="0.003"/></inertial></link>
  <link name="massless"/>
  <link name="c"><inertial><origin xyz="0 0 0.15"/><mass value="0.8"/><inertia ixx="0.003" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.001"/></inertial></link>
  <link name="d"><inertial><origin xyz="0.05 0 0"/><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="root"/><child link="a"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" velocity="2" effort="1"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b1"/>
    <origin xyz="0.1 0 0.3" rpy="0.4 -0.2 0.1"/><axis xyz="0 1 0.3"/><limit lower="-2" upper="2" velocity="2" effort="1"/></joint>
  <joint name="j3" type="prismatic"><parent link="a"/><child link="massless"/>
    <origin xyz="-0.1 0.05 0.25" rpy="0 0.5 0"/><axis xyz="0.2 0 1"/><limit lower="0" upper="0.3" velocity="0.5" effort="1"/></joint>
  <joint name="j4" type="revolute"><parent link="massless"/><child link="b2"/>
    <origin xyz="0 0 0.05"/><axis xyz="1 0 0"/><limit lower="-2" upper="2" velocity="2" effort="1"/></joint>
  <joint name="j5" type="revolute"><parent link="b1"/><child link="c"/>
    <origin xyz="0.4 0 0" rpy="0 0 0.7"/><axis xyz="0 0.6 0.8"/><limit lower="-2" upper="2" velocity="2" effort="1"/></joint>
  <joint name="j6" type="prismatic"><parent link="c"/><child link="d"/>
    <origin xyz="0 0 0.3"/><axis xyz="1 1 0"/><limit lower="-0.1" upper="0.1" velocity="0.3" effort="1"/></joint>
</robot>)";

RobotModel light_tree() {
  BaseModel base;
  base.type = BaseType::kFreeFloating;
  base.inertia.mass = 15;
  base.inertia.p_BBcm = {-0.05, 0.03, 0.02};
  base.inertia.I_com << 0.6, 0.02, 0.0, 0.02, 0.8, -0.05, 0.0, -0.05, 0.7;
  Eigen::Isometry3d mount = Eigen::Isometry3d::Identity();
  mount.translation() = Eigen::Vector3d(0.2, -0.1, 0.3);
  mount.linear() = Eigen::AngleAxisd(-0.3, Eigen::Vector3d(0.3, 1, 0.2).normalized()).toRotationMatrix();
  return RobotModel::from_urdf(kTreeUrdf, "tree.urdf", mount, base);
}

// The 500 kg servicer of examples/capture.yaml (its base and mount).
RobotModel capture_servicer() {
  BaseModel base;
  base.type = BaseType::kFreeFloating;
  base.inertia.mass = 500;
  base.inertia.I_com = 187.5 * Eigen::Matrix3d::Identity();
  Eigen::Isometry3d mount = Eigen::Isometry3d::Identity();
  mount.translation() = Eigen::Vector3d(0.45, 0, 0.75);
  return RobotModel::from_urdf(read_text(std::string(TRAJLUT_EXAMPLES_DIR) + "/robots/servicer_iiwa.urdf"),
                               "servicer_iiwa.urdf", mount, base);
}

// The finite-difference twin of the analytic d(twist)/dq: central differences
// of base_twist_local with steps h and h/2, Richardson-extrapolated
// (4 D(h/2) - D(h)) / 3, which cancels the h^2 term and leaves O(h^4).
Matrix6Xd twist_dq_fd(const RobotModel& m, const Eigen::VectorXd& q, const Eigen::VectorXd& qdot, RobotData& d,
                      double h) {
  const auto central = [&](int j, double step) {
    Eigen::VectorXd qp = q, qm = q;
    qp[j] += step;
    qm[j] -= step;
    return Vector6d((m.base_twist_local(qp, qdot, d) - m.base_twist_local(qm, qdot, d)) / (2 * step));
  };
  Matrix6Xd D(6, m.n_joints());
  for (int j = 0; j < m.n_joints(); ++j) D.col(j) = (4 * central(j, h / 2) - central(j, h)) / 3;
  return D;
}

// Worst errors of base_twist_local_derivatives against the twins over `trials`
// fixed-seed configurations within the joint limits and joint rates within
// the velocity limits, each relative to the Frobenius norm of the twin.
struct TwistDerivativeErrors {
  double dq = 0, dqdot = 0, min_scale = 1e300;
};
TwistDerivativeErrors twist_derivative_errors(const RobotModel& m, int trials, unsigned seed) {
  RobotData d(m);
  const int n = m.n_joints();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  const Eigen::VectorXd lo = m.lower_limits(), hi = m.upper_limits(), vmax = m.velocity_limits();
  TwistDerivativeErrors worst;
  for (int t = 0; t < trials; ++t) {
    Eigen::VectorXd q(n), qdot(n);
    for (int j = 0; j < n; ++j) {
      q[j] = lo[j] + (hi[j] - lo[j]) * u(rng);
      qdot[j] = vmax[j] * (2 * u(rng) - 1);
    }
    Matrix6Xd d_dq(6, n), d_dqdot(6, n);
    const Vector6d nu = m.base_twist_local_derivatives(q, qdot, d, d_dq, d_dqdot);
    EXPECT_EQ(nu, m.base_twist_local(q, qdot, d));  // the same computation, bit for bit
    // base_twist_local's composite-inertia H_bm against system_inertia's Jacobian sum: the
    // same matrix by two routes, so round-off only (entries of order 1-100 kg m: 1e-13 relative).
    const Matrix6Xd H_bm_composite = d.H_bm;
    m.system_inertia(d);
    EXPECT_LT((H_bm_composite - d.H_bm).norm(), 1e-13 * d.H_bm.norm());
    const Matrix6Xd fd_q = twist_dq_fd(m, q, qdot, d, 1e-3);
    // d/dqdot: the twist is linear in qdot, so a plain central difference is exact but for round-off.
    Matrix6Xd fd_v(6, n);
    for (int j = 0; j < n; ++j) {
      Eigen::VectorXd vp = qdot, vm = qdot;
      vp[j] += 1e-3;
      vm[j] -= 1e-3;
      fd_v.col(j) = (m.base_twist_local(q, vp, d) - m.base_twist_local(q, vm, d)) / 2e-3;
    }
    worst.min_scale = std::min(worst.min_scale, fd_q.norm());
    worst.dq = std::max(worst.dq, (d_dq - fd_q).norm() / fd_q.norm());
    worst.dqdot = std::max(worst.dqdot, (d_dqdot - fd_v).norm() / fd_v.norm());
  }
  return worst;
}

// Tolerances: the twin's error is truncation O(h^4) (h = 1e-3 rad: ~1e-12
// relative for derivatives of order one) plus round-off of the twist,
// ~eps / h ~ 1e-13 relative, amplified a few times by the extrapolation; the
// analytic derivative itself is exact up to round-off (~1e-15).  Observed worst
// over 20 configurations each: d/dq 3.4e-12 (light servicer), 1.3e-12 (capture
// servicer), 2.1e-12 (tree); d/dqdot <= 6.7e-13.  Bounds 1e-10 and 1e-11, ~30x
// above: a wrong sign or a missing term is an O(1) relative error.
TEST(FreeFloating, AnalyticTwistDerivativesMatchFiniteDifferenceTwin) {
  struct Case {
    const char* name;
    RobotModel model;
  };
  const Case cases[] = {{"light servicer", light_servicer()}, {"capture servicer", capture_servicer()},
                        {"tree", light_tree()}};
  for (const Case& c : cases) {
    const TwistDerivativeErrors e = twist_derivative_errors(c.model, 20, 29);
    EXPECT_GT(e.min_scale, 1e-4) << c.name;  // the twins are not trivially zero
    EXPECT_LT(e.dq, 1e-10) << c.name;
    EXPECT_LT(e.dqdot, 1e-11) << c.name;
  }
  // World twist = local twist rotated into W.
  const RobotModel m = light_servicer();
  RobotData d(m);
  Eigen::VectorXd q(m.n_joints()), qdot(m.n_joints());
  SineTrajectory(m.n_joints(), 9)(0.7, q, qdot);
  const Vector6d nu = m.base_twist_local(q, qdot, d);
  const BasePose p = initial_pose();
  const Vector6d nu_W = m.base_twist(p.isometry(), q, qdot, d);
  EXPECT_LT((nu_W.head<3>() - p.isometry().linear() * nu.head<3>()).norm(), 1e-15);
  EXPECT_LT((nu_W.tail<3>() - p.isometry().linear() * nu.tail<3>()).norm(), 1e-15);
}

TEST(FreeFloating, PoseSensitivityMatchesFiniteDifferences) {
  const RobotModel m = light_servicer();
  RobotData d(m);
  const int n = m.n_joints();
  const SineTrajectory base_traj(n, 13);
  // Decision variables z = the amplitudes a_j.
  const auto traj_with = [&](const Eigen::VectorXd& a) {
    SineTrajectory t = base_traj;
    t.a = a;
    return t;
  };
  const JointTrajectorySensitivityFn sens_fn = [&](double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> qdot,
                                                   Eigen::Ref<Eigen::MatrixXd> dq_dz, Eigen::Ref<Eigen::MatrixXd> dqdot_dz) {
    base_traj(t, q, qdot);
    dq_dz.setZero();
    dqdot_dz.setZero();
    for (int j = 0; j < n; ++j) {
      dq_dz(j, j) = std::sin(base_traj.w[j] * t + base_traj.phi[j]) - std::sin(base_traj.phi[j]);
      dqdot_dz(j, j) = base_traj.w[j] * std::cos(base_traj.w[j] * t + base_traj.phi[j]);
    }
  };
  std::vector<double> t_via;
  for (int k = 0; k <= 12; ++k) t_via.push_back(0.2 * k);
  std::vector<BasePose> poses;
  std::vector<Eigen::MatrixXd> dposes;
  integrate_base_with_sensitivity(m, d, initial_pose(), sens_fn, n, t_via, 3, poses, dposes);
  // Same poses as the plain integrator.
  std::vector<BasePose> plain;
  integrate_base(m, d, initial_pose(), base_traj, t_via, 3, plain);
  for (std::size_t k = 0; k < t_via.size(); ++k) {
    EXPECT_LT((poses[k].p_W - plain[k].p_W).norm(), 1e-15);
    EXPECT_LT(poses[k].q_WBase.angularDistance(plain[k].q_WBase), 1e-14);
  }
  const auto flat = [](const BasePose& p) {
    Eigen::Matrix<double, 7, 1> x;
    x << p.p_W, p.q_WBase.w(), p.q_WBase.x(), p.q_WBase.y(), p.q_WBase.z();
    return x;
  };
  double max_abs = 0;
  for (const auto& D : dposes) max_abs = std::max(max_abs, D.cwiseAbs().maxCoeff());
  ASSERT_GT(max_abs, 1e-3);
  const double h = 1e-6;
  for (int j = 0; j < n; ++j) {
    Eigen::VectorXd ap = base_traj.a, am = base_traj.a;
    ap[j] += h;
    am[j] -= h;
    std::vector<BasePose> pp, pm;
    integrate_base(m, d, initial_pose(), traj_with(ap), t_via, 3, pp);
    integrate_base(m, d, initial_pose(), traj_with(am), t_via, 3, pm);
    for (std::size_t k = 0; k < t_via.size(); ++k) {
      const Eigen::Matrix<double, 7, 1> fd = (flat(pp[k]) - flat(pm[k])) / (2 * h);
      // The sensitivity is the exact derivative of the discrete integrator (analytic twist
      // derivatives), so the residual is this central difference's: round-off eps |x| / h
      // ~ 2e-10 on poses of order 1 m, truncation h^2 ~ 1e-12.  Observed worst 1.2e-9 of
      // the scale; bound 1e-8 (was 1e-7 while the twist's d/dq was itself differenced).
      EXPECT_LT((dposes[k].col(j) - fd).norm(), 1e-8 * max_abs) << "z " << j << " via " << k;
    }
  }
  // Rate at a via point agrees with the twist.
  Eigen::VectorXd q(n), qdot(n);
  base_traj(t_via[5], q, qdot);
  const Eigen::Matrix<double, 7, 1> rate = base_pose_rate(poses[5], m.base_twist_local(q, qdot, d));
  EXPECT_LT((rate.head<3>() - poses[5].isometry().linear() * m.base_twist_local(q, qdot, d).head<3>()).norm(), 1e-15);
}

TEST(FreeFloating, FixedBaseStaysPut) {
  BaseModel fixed;
  const RobotModel m = RobotModel::from_urdf(
      read_text(std::string(TRAJLUT_EXAMPLES_DIR) + "/robots/servicer_iiwa.urdf"), "u", Eigen::Isometry3d::Identity(), fixed);
  RobotData d(m);
  std::vector<BasePose> poses;
  integrate_base(m, d, initial_pose(), SineTrajectory(7, 1), {0, 0.5, 1.0}, 4, poses);
  for (const auto& p : poses) {
    EXPECT_EQ(p.p_W, initial_pose().p_W);
    EXPECT_LT(p.q_WBase.angularDistance(initial_pose().q_WBase), 1e-15);
  }
  Eigen::VectorXd q = Eigen::VectorXd::Zero(7), qdot = Eigen::VectorXd::Ones(7);
  EXPECT_EQ(m.base_twist_local(q, qdot, d), Vector6d::Zero());
}

}  // namespace
}  // namespace trajlut
