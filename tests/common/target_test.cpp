// Target motion: torque-free tumbling conserves energy and inertial angular
// momentum, matches the closed form of a symmetric top; ballistic matches the
// closed form; the reported derivatives match finite differences.
#include <cmath>

#include <gtest/gtest.h>

#include "trajlut/common/target.h"

namespace trajlut {
namespace {

TargetModel satellite() {
  TargetModel t;
  t.name = "sat";
  t.mass = 250;
  t.I_B = Eigen::Vector3d(118.75, 45.63, 127.71).asDiagonal();  // the capture example's target
  t.X_BG.translation() = Eigen::Vector3d(-0.7, 0, 0);
  t.X_BG.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  return t;
}

TEST(Target, TumblingConservesEnergyAndAngularMomentumOver60s) {
  const TargetModel t = satellite();
  TargetInitialState s0;
  s0.q_WB = Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()));
  // Mostly about the intermediate axis (x), which is unstable: the body flips, a hard case.
  s0.w_B = {0.3, 0.01, 0.02};
  const TargetTrajectory tr(t, MotionModel{}, s0, 60.0);
  const TargetState first = tr.state_at(0);
  const double E0 = tr.kinetic_energy(first);
  const Eigen::Vector3d L0 = tr.angular_momentum_W(first);
  double max_dE = 0, max_dL = 0, min_wx = 1;
  for (int k = 0; k <= 6000; ++k) {
    const double time = 0.01 * k + 0.0013;  // off the 5 ms grid: exercises the partial step
    if (time > 60.0) break;
    const TargetState s = tr.state_at(time);
    max_dE = std::max(max_dE, std::abs(tr.kinetic_energy(s) - E0) / E0);
    max_dL = std::max(max_dL, (tr.angular_momentum_W(s) - L0).norm() / L0.norm());
    min_wx = std::min(min_wx, s.w_B.x());
    EXPECT_NEAR(s.q_WB.norm(), 1.0, 1e-15);
  }
  EXPECT_LT(min_wx, 0) << "the intermediate-axis flip should occur within 60 s";
  // RK4 at 5 ms with |w| <= 0.3 rad/s: local error ~(w h)^5 ~ 1e-17 per step, so
  // 12000 steps of round-off dominate: observed 1.3e-14 (E) and 2e-14 (L).  Bound 1e-12.
  EXPECT_LT(max_dE, 1e-12);
  EXPECT_LT(max_dL, 1e-12);
}

TEST(Target, SymmetricTopMatchesClosedForm) {
  TargetModel t = satellite();
  t.I_B = Eigen::Vector3d(50, 50, 80).asDiagonal();
  TargetInitialState s0;
  s0.w_B = {0.05, -0.02, 0.07};
  const TargetTrajectory tr(t, MotionModel{}, s0, 30.0);
  // Axisymmetric body: w_z const, (w_x, w_y) rotates at Omega = (I3 - I1) / I1 * w_z (about -z in B).
  const double Omega = (80.0 - 50.0) / 50.0 * 0.07;
  for (const double time : {0.0, 1.2345, 7.5, 29.999}) {
    const TargetState s = tr.state_at(time);
    const double c = std::cos(Omega * time), sn = std::sin(Omega * time);
    const Eigen::Vector3d w_expected(0.05 * c + 0.02 * sn, -0.02 * c + 0.05 * sn, 0.07);
    // RK4 global error ~ (Omega h)^4 * Omega t ~ 1e-16: bound 1e-12 rad/s.
    EXPECT_LT((s.w_B - w_expected).norm(), 1e-12) << "t = " << time;
  }
}

TEST(Target, BallisticMatchesClosedForm) {
  TargetModel ball;
  ball.mass = 0.18;
  ball.I_B = Eigen::Matrix3d::Identity() * 1.8e-4;
  MotionModel motion{MotionType::kBallistic, {0, 0, -9.81}};
  TargetInitialState s0;
  s0.p_W = {1.35, 0.1, 0.3};
  s0.v_W = {-1.0, 0.05, 5.0};
  const TargetTrajectory tr(ball, motion, s0, 1.5);
  for (const double time : {0.0, 0.3, 0.777, 1.5}) {
    const TargetState s = tr.state_at(time);
    const Eigen::Vector3d p = s0.p_W + time * s0.v_W + 0.5 * time * time * motion.gravity_W;
    const Eigen::Vector3d v = s0.v_W + time * motion.gravity_W;
    EXPECT_LT((s.p_W - p).norm(), 1e-14);  // same closed form: round-off only
    EXPECT_LT((s.v_W - v).norm(), 1e-14);
    EXPECT_EQ(s.a_W, motion.gravity_W);
    EXPECT_LT((s.X_WG.translation() - p).norm(), 1e-14);  // grasp frame at the centre
  }
  EXPECT_THROW(tr.state_at(1.6), std::out_of_range);
  EXPECT_THROW(tr.state_at(-0.1), std::out_of_range);
}

TEST(Target, GraspFrameDerivativesMatchFiniteDifferences) {
  const TargetModel t = satellite();
  TargetInitialState s0;
  s0.p_W = {1.9, 0, 1.25};
  s0.v_W = {0.01, -0.02, 0.0};
  s0.w_B = {0.0698, -0.0698, 0.0698};
  const TargetTrajectory tr(t, MotionModel{}, s0, 12.0);
  const double h = 1e-4;
  for (const double time : {0.5, 4.321, 11.0}) {
    const TargetState s = tr.state_at(time), sp = tr.state_at(time + h), sm = tr.state_at(time - h);
    const Eigen::Vector3d v_fd = (sp.X_WG.translation() - sm.X_WG.translation()) / (2 * h);
    const Eigen::Vector3d a_fd = (sp.v_WG - sm.v_WG) / (2 * h);
    const Eigen::Vector3d alpha_fd = (sp.w_W - sm.w_W) / (2 * h);
    const Eigen::AngleAxisd aa(sp.X_WG.linear() * sm.X_WG.linear().transpose());
    const Eigen::Vector3d w_fd = aa.angle() * aa.axis() / (2 * h);
    // Central differences at h = 1e-4 s, |w| ~ 0.12 rad/s: truncation (w h)^2 ~ 1e-10 relative.
    EXPECT_LT((v_fd - s.v_WG).norm(), 1e-10);
    EXPECT_LT((a_fd - s.a_WG).norm(), 1e-9);
    EXPECT_LT((alpha_fd - s.alpha_W).norm(), 1e-9);
    EXPECT_LT((w_fd - s.w_W).norm(), 1e-10);
  }
}

TEST(Target, QueryAgreesWithFinerIntegration) {
  const TargetModel t = satellite();
  TargetInitialState s0;
  s0.w_B = {0.05, 0.06, -0.07};
  const TargetTrajectory coarse(t, MotionModel{}, s0, 12.0);          // 5 ms grid
  const TargetTrajectory fine(t, MotionModel{}, s0, 12.0, 1e-3);      // 1 ms grid
  for (const double time : {0.0031, 3.14159, 9.87654, 12.0}) {
    const TargetState a = coarse.state_at(time), b = fine.state_at(time);
    // Both are RK4-accurate far below this: (w h)^4 ~ 1e-14 over 12 s.
    EXPECT_LT(a.q_WB.angularDistance(b.q_WB), 1e-12);
    EXPECT_LT((a.w_B - b.w_B).norm(), 1e-13);
  }
}

}  // namespace
}  // namespace trajlut
