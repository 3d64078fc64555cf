#include "trajlut/planner/trajectory_check.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "trajlut/gpu_collision/batch.h"
#include "trajlut/planner/bspline.h"

namespace trajlut::planner {

TrajectoryCheck check_trajectory(const Scenario& sc, const std::vector<double>& cell_params,
                                 const CellResult& result, int refine) {
  const int nj = sc.robot.n_joints(), nc = result.n_ctrl, np = nc + 2;
  if (static_cast<int>(result.coefficients.size()) != nj * nc || result.n_via < 2 || refine < 1) {
    throw std::invalid_argument("check_trajectory: result has no trajectory of this scenario's shape");
  }
  const double T = result.T;
  const CubicBSplineBasis basis(np);
  Eigen::MatrixXd P(nj, np);
  for (int j = 0; j < nj; ++j) {
    P(j, 0) = P(j, 1) = sc.q0[j];
    for (int i = 0; i < nc; ++i) P(j, i + 2) = result.coefficients[j * nc + i];
  }
  std::vector<double> N(np), dN(np), ddN(np);
  auto eval = [&](double s, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> qs) {
    basis.evaluate(s, N.data(), dN.data(), ddN.data());
    for (int j = 0; j < nj; ++j) {
      q[j] = 0;
      qs[j] = 0;
      for (int i = 0; i < np; ++i) {
        q[j] += N[i] * P(j, i);
        qs[j] += dN[i] * P(j, i);
      }
    }
  };

  TrajectoryCheck c;
  const int nf = (result.n_via - 1) * refine + 1;
  c.n_points = nf;
  std::vector<double> s(nf), t(nf);
  for (int f = 0; f < nf; ++f) {
    s[f] = static_cast<double>(f) / (nf - 1);
    t[f] = s[f] * T;
  }
  // Base in physical time t (the planner integrates in s; the two agree up
  // to rounding since the base twist is linear in qdot).
  RobotData data(sc.robot);
  std::vector<BasePose> base;
  const JointTrajectoryFn traj_t = [&](double tt, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> qd) {
    eval(tt / T, q, qd);
    qd /= T;
  };
  integrate_base(sc.robot, data, sc.base_pose, traj_t, t, 1, base);

  const TargetTrajectory target(sc.target, sc.motion, sc.target_initial_state(cell_params), sc.T_max);
  const ScenarioCollision col = sc.collision();
  const int nb = col.model.n_bodies;
  std::vector<collision::Pose<double>> poses(static_cast<size_t>(nf) * nb);
  const Eigen::VectorXd lo = sc.robot.lower_limits(), hi = sc.robot.upper_limits(),
                        vmax = sc.robot.velocity_limits();
  Eigen::VectorXd q(nj), qs(nj);
  for (int f = 0; f < nf; ++f) {
    eval(s[f], q, qs);
    for (int j = 0; j < nj; ++j) {
      c.position_limit_excess = std::max({c.position_limit_excess, q[j] - hi[j], lo[j] - q[j]});
      c.velocity_limit_excess = std::max(c.velocity_limit_excess, std::abs(qs[j] / T) - vmax[j]);
    }
    if (f % refine == 0) {
      const int k = f / refine;
      for (int j = 0; j < nj; ++j) {
        c.max_q_difference = std::max(c.max_q_difference,
                                      std::abs(q[j] - result.q_via[static_cast<size_t>(k) * nj + j]));
      }
    }
    const Eigen::Isometry3d X_WBase = base[f].isometry();
    sc.robot.forward_kinematics(X_WBase, q, data);
    sc.fill_collision_poses(data, X_WBase, target.state_at(t[f]).X_WB(), &poses[static_cast<size_t>(f) * nb]);
  }
  std::vector<collision::DistanceResult<double>> out;
  auto evaluator = collision::make_evaluator(col.model, collision::Backend::kCpu, collision::Precision::kDouble);
  evaluator->evaluate(poses, nf, out);
  const int n_pairs = static_cast<int>(col.model.pairs.size());
  c.min_distance_at_via = c.min_distance_between = std::numeric_limits<double>::infinity();
  c.pair_min_distance.assign(n_pairs, std::numeric_limits<double>::infinity());
  double overall = std::numeric_limits<double>::infinity();
  for (int f = 0; f < nf; ++f) {
    for (int p = 0; p < n_pairs; ++p) {
      if (s[f] > col.enforce_until[p] + 1e-12) continue;  // exempt (same rule as the scenario's)
      const double d = out[static_cast<size_t>(f) * n_pairs + p].distance;
      double& slot = (f % refine == 0) ? c.min_distance_at_via : c.min_distance_between;
      slot = std::min(slot, d);
      c.pair_min_distance[p] = std::min(c.pair_min_distance[p], d);
      if (d < overall) {
        overall = d;
        c.closest_pair = col.geometry_names[col.model.pairs[p].first] + " vs " +
                         col.geometry_names[col.model.pairs[p].second];
        c.closest_s = s[f];
      }
    }
  }

  // Terminal errors at s = 1.
  eval(1.0, q, qs);
  const Eigen::VectorXd qd = qs / T;
  const Eigen::Isometry3d X_WBase = base.back().isometry();
  const Vector6d nu = sc.robot.base_twist(X_WBase, q, qd, data);  // runs its own kinematics
  sc.robot.forward_kinematics(X_WBase, q, data);
  const Eigen::Isometry3d X_WE = sc.robot.frame_pose(sc.gripper_frame, data);
  Matrix6Xd J(6, nj);
  sc.robot.point_jacobian(sc.robot.frames()[sc.gripper_frame].body, X_WE.translation(), data, J);
  const Vector6d twist_E = RobotModel::base_point_jacobian(X_WE.translation(), X_WBase.translation()) * nu +
                           J * qd;
  const TargetState ts = target.state_at(T);
  c.terminal_position_error = (X_WE.translation() - ts.X_WG.translation()).norm();
  c.terminal_angle_error = grasp_angle_error(sc.grasp.form, X_WE.rotation(), ts.X_WG.rotation());
  c.terminal_velocity_error = (twist_E.head<3>() - ts.v_WG).norm();
  return c;
}

}  // namespace trajlut::planner
