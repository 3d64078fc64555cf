// trajlut-bench-dynamics: microseconds per call of the free-floating base
// dynamics the planner runs in every evaluation, for a scenario's robot.
//
//   trajlut-bench-dynamics [SCENARIO] [--repeats R] [--help]   (SCENARIO: default examples/capture.yaml)
//
// Rows:
//   base_twist_local                  nu(q, qdot) alone
//   base_twist_local_derivatives      nu, d nu/dq, d nu/dqdot (one call per RK4 stage)
//   integrate_base                    the base path over the scenario's via points (1 RK4 step
//                                     per interval, as the planner)
//   integrate_base_with_sensitivity   the same with d(pose)/dz for m = n_joints * n_ctrl
//                                     decision variables (the planner's gradient evaluation)
// Inputs are fixed-seed random configurations within the joint limits and a smooth joint path
// in s in [0, 1] that is linear in z, shaped like the planner's B-spline (each joint depends
// on its own n_ctrl variables).  Each row: the median over R repeats of the mean over a batch.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "trajlut/common/scenario.h"

namespace {

using trajlut::BasePose;
using trajlut::Matrix6Xd;
using trajlut::RobotData;
using trajlut::RobotModel;
using trajlut::Vector6d;
using Clock = std::chrono::steady_clock;

// Median over `repeats` of the mean microseconds per call of fn(i) over `batch` calls.
template <class Fn>
double median_us(int repeats, int batch, Fn&& fn) {
  std::vector<double> us;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = Clock::now();
    for (int i = 0; i < batch; ++i) fn(i);
    us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count() / batch);
  }
  std::sort(us.begin(), us.end());
  return us[us.size() / 2];
}

// q_j(s) = q0_j + sum_i z_{j n_ctrl + i} sin((i + 1) pi s / 2): linear in z like the planner's
// spline, n_ctrl variables per joint.
struct HarmonicPath {
  Eigen::VectorXd q0, z;
  int n_ctrl;
  void fill(double s, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> qs,
            Eigen::MatrixXd* dq_dz, Eigen::MatrixXd* dqs_dz) const {
    for (int j = 0; j < q0.size(); ++j) {
      double v = q0[j], d = 0;
      for (int i = 0; i < n_ctrl; ++i) {
        const double w = (i + 1) * M_PI / 2;
        const double b = std::sin(w * s), db = w * std::cos(w * s);
        v += z[j * n_ctrl + i] * b;
        d += z[j * n_ctrl + i] * db;
        if (dq_dz) {
          (*dq_dz)(j, j * n_ctrl + i) = b;
          (*dqs_dz)(j, j * n_ctrl + i) = db;
        }
      }
      q[j] = v;
      qs[j] = d;
    }
  }
};

}  // namespace

int main(int argc, char** argv) {
  std::string path = "examples/capture.yaml";
  int repeats = 15;
  CLI::App app{"trajlut-bench-dynamics: microseconds per call of the free-floating base dynamics"};
  app.add_option("scenario", path, "scenario whose robot is measured")->capture_default_str()->check(CLI::ExistingFile);
  app.add_option("--repeats", repeats, "repeats per row (the median is printed)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);
  const trajlut::Scenario sc = trajlut::load_scenario(path);
  const RobotModel& robot = sc.robot;
  if (robot.base_type() != trajlut::BaseType::kFreeFloating) {
    std::fprintf(stderr, "%s: the base is fixed; nothing to measure\n", path.c_str());
    return 2;
  }
  const int n = robot.n_joints();
  const int m = n * sc.n_ctrl;
  RobotData data(robot);

  // Fixed-seed configurations within the limits, joint rates within the velocity limits.
  constexpr int kConfigs = 64;
  std::mt19937 rng(20261214);
  std::uniform_real_distribution<double> u(0, 1);
  const Eigen::VectorXd lo = robot.lower_limits(), hi = robot.upper_limits(), vmax = robot.velocity_limits();
  std::vector<Eigen::VectorXd> qs(kConfigs, Eigen::VectorXd(n)), qds(kConfigs, Eigen::VectorXd(n));
  for (int c = 0; c < kConfigs; ++c)
    for (int j = 0; j < n; ++j) {
      qs[c][j] = lo[j] + (hi[j] - lo[j]) * u(rng);
      qds[c][j] = vmax[j] * (2 * u(rng) - 1);
    }
  Matrix6Xd d_dq(6, n), d_dqdot(6, n);
  double sink = 0;  // keeps the results observable so the calls are not optimised away

  const double us_twist = median_us(repeats, 2000, [&](int i) {
    sink += robot.base_twist_local(qs[i % kConfigs], qds[i % kConfigs], data)[0];
  });
  const double us_deriv = median_us(repeats, 2000, [&](int i) {
    sink += robot.base_twist_local_derivatives(qs[i % kConfigs], qds[i % kConfigs], data, d_dq, d_dqdot)[0];
    sink += d_dq(0, 0);
  });

  HarmonicPath hp{sc.q0, Eigen::VectorXd(m), sc.n_ctrl};
  for (int k = 0; k < m; ++k) hp.z[k] = 0.1 * (2 * u(rng) - 1);
  const trajlut::JointTrajectoryFn plain = [&hp](double s, Eigen::Ref<Eigen::VectorXd> q,
                                                 Eigen::Ref<Eigen::VectorXd> qs_) {
    hp.fill(s, q, qs_, nullptr, nullptr);
  };
  Eigen::MatrixXd dq_dz = Eigen::MatrixXd::Zero(n, m), dqs_dz = Eigen::MatrixXd::Zero(n, m);
  const trajlut::JointTrajectorySensitivityFn sens =
      [&](double s, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> qs_, Eigen::Ref<Eigen::MatrixXd> a,
          Eigen::Ref<Eigen::MatrixXd> b) {
        hp.fill(s, q, qs_, &dq_dz, &dqs_dz);
        a = dq_dz;
        b = dqs_dz;
      };
  std::vector<double> s_via(sc.n_via);
  for (int k = 0; k < sc.n_via; ++k) s_via[k] = static_cast<double>(k) / (sc.n_via - 1);
  std::vector<BasePose> out;
  std::vector<Eigen::MatrixXd> d_out;
  const double us_integ = median_us(repeats, 20, [&](int) {
    trajlut::integrate_base(robot, data, sc.base_pose, plain, s_via, 1, out);
    sink += out.back().p_W[0];
  });
  const double us_sens = median_us(repeats, 20, [&](int) {
    trajlut::integrate_base_with_sensitivity(robot, data, sc.base_pose, sens, m, s_via, 1, out, d_out);
    sink += d_out.back()(0, 0);
  });

  std::printf("# trajlut-bench-dynamics %s: %d joints, %d bodies, %d via points, m = %d, %d repeats (median)\n",
              path.c_str(), n, robot.n_bodies(), sc.n_via, m, repeats);
  std::printf("%-34s %12s\n", "call", "us/call");
  std::printf("%-34s %12.2f\n", "base_twist_local", us_twist);
  std::printf("%-34s %12.2f\n", "base_twist_local_derivatives", us_deriv);
  std::printf("%-34s %12.2f\n", "integrate_base", us_integ);
  std::printf("%-34s %12.2f\n", "integrate_base_with_sensitivity", us_sens);
  std::printf("# checksum %.6e\n", sink);
  return 0;
}
