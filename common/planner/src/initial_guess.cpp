#include "trajlut/planner/initial_guess.h"

#include <algorithm>
#include <cmath>

namespace trajlut::planner {

double solve_ik(const Scenario& sc, const Eigen::Isometry3d& X_WBase, const Eigen::Isometry3d& X_WGoal,
                Eigen::VectorXd& q, int max_iterations) {
  const RobotModel& robot = sc.robot;
  RobotData data(robot);
  const int n = robot.n_joints();
  const int body = robot.frames()[sc.gripper_frame].body;
  const Eigen::VectorXd lo = robot.lower_limits(), hi = robot.upper_limits();
  Matrix6Xd J(6, n);
  double err = 0;
  // Damping 0.05: keeps steps bounded near singular configurations (a
  // stretched arm reaching for a far grasp) at a small loss of convergence rate.
  const double lambda2 = 0.05 * 0.05;
  for (int it = 0; it < max_iterations; ++it) {
    robot.forward_kinematics(X_WBase, q, data);
    const Eigen::Isometry3d X_WE = robot.frame_pose(sc.gripper_frame, data);
    Vector6d e;
    e.head<3>() = X_WGoal.translation() - X_WE.translation();
    e.tail<3>() = rotation_vector_from_quaternion(
        Eigen::Quaterniond(X_WGoal.rotation() * X_WE.rotation().transpose()));
    err = e.head<3>().norm() + e.tail<3>().norm();
    if (err < 1e-6) break;
    robot.point_jacobian(body, X_WE.translation(), data, J);
    const Eigen::MatrixXd JJt = J * J.transpose() + lambda2 * Eigen::MatrixXd::Identity(6, 6);
    Eigen::VectorXd dq = J.transpose() * JJt.ldlt().solve(e);
    // Steps of at most 0.3 rad per joint keep the linearisation meaningful.
    const double scale = std::max(1.0, dq.cwiseAbs().maxCoeff() / 0.3);
    q += dq / scale;
    // Stay a little inside the limits (1e-3 of the range) so the control
    // points that end there do not start on a bound.
    // A continuous joint (infinite range) is not clamped.
    for (int j = 0; j < n; ++j) {
      if (!std::isfinite(hi[j] - lo[j])) continue;
      const double margin = 1e-3 * (hi[j] - lo[j]);
      q[j] = std::clamp(q[j], lo[j] + margin, hi[j] - margin);
    }
  }
  return err;
}

std::vector<std::vector<double>> heuristic_guesses(const Scenario& sc, const TargetTrajectory& target,
                                                   const TrajectoryProblem& problem, int n) {
  std::vector<std::vector<double>> guesses;
  if (n <= 0) return guesses;
  // Fractions of [T_min, T_max]: middle first, then alternating around it.
  static const double fractions[] = {0.5, 0.25, 0.75, 0.1, 0.9, 0.375, 0.625, 0.0, 1.0};
  const int nf = sizeof(fractions) / sizeof(fractions[0]);
  const int nj = problem.n_joints(), nc = problem.n_ctrl();
  const auto& u = problem.basis().knots();
  const Eigen::Isometry3d X_WBase = sc.base_pose.isometry();
  const Eigen::VectorXd lo = sc.robot.lower_limits(), hi = sc.robot.upper_limits();
  for (int h = 0; h < n; ++h) {
    const double T = sc.T_min + fractions[h % nf] * (sc.T_max - sc.T_min);
    Eigen::VectorXd q = sc.q0;
    const TargetState ts = target.state_at(T);
    solve_ik(sc, X_WBase, ts.X_WG, q);
    std::vector<double> x(static_cast<size_t>(nj) * nc + 1);
    for (int i = 2; i < nc + 2; ++i) {
      const double xi = (u[i + 1] + u[i + 2] + u[i + 3]) / 3.0;  // Greville abscissa of P_i
      const double sigma = xi * xi * (3.0 - 2.0 * xi);
      for (int j = 0; j < nj; ++j) {
        x[j * nc + i - 2] = std::clamp(sc.q0[j] + (q[j] - sc.q0[j]) * sigma, lo[j], hi[j]);
      }
    }
    x.back() = T;
    guesses.push_back(std::move(x));
  }
  return guesses;
}

}  // namespace trajlut::planner
