#pragma once
// A scenario's collision model at random states, for the GPU programs of
// bench/collision (trajlut-gpu-check, trajlut-bench-gpu-call) and the
// frame-row kernel's emulation test.
#include <Eigen/Geometry>
#include <cstddef>
#include <vector>

#include "trajlut/test_support/random_scene.h"
#include "trajlut/common/robot.h"
#include "trajlut/common/scenario.h"
#include "trajlut/gpu_collision/batch.h"

namespace trajlut::collision::testing {

// n_frames states, frame-major body poses: joints uniform within their
// limits, the base near its initial pose, the target at a random attitude
// around its nominal place (so arm-target pairs come close).
inline std::vector<Pose<double>> scenario_frames(const Scenario& sc, const ScenarioCollision& col, int n_frames) {
  RandomScene rng(4242);
  RobotData data(sc.robot);
  const Eigen::VectorXd lo = sc.robot.lower_limits(), hi = sc.robot.upper_limits();
  const Eigen::Isometry3d X_W_Base0 = sc.base_pose.isometry();
  // Nominal target place: the arm mount's reach (examples/capture.yaml: COM
  // 1.45 m ahead of and 0.5 m above the mount); a random pose around it.
  const Eigen::Vector3d p_target_nominal = (X_W_Base0 * sc.robot.X_BaseRoot()).translation() +
                                           Eigen::Vector3d(1.45, 0, 0.5);
  std::vector<Pose<double>> X(static_cast<std::size_t>(n_frames) * col.model.n_bodies);
  Eigen::VectorXd q(sc.robot.n_joints());
  for (int f = 0; f < n_frames; ++f) {
    for (int j = 0; j < q.size(); ++j) q[j] = rng.uniform(lo[j], hi[j]);
    Eigen::Isometry3d X_WBase = X_W_Base0 * from_collision_pose(rng.pose(0.05));
    Eigen::Isometry3d X_WTarget = from_collision_pose(rng.pose(0.4));
    X_WTarget.translation() += p_target_nominal;
    sc.robot.forward_kinematics(X_WBase, q, data);
    sc.fill_collision_poses(data, data.X_WBase, X_WTarget, X.data() + static_cast<std::size_t>(f) * col.model.n_bodies);
  }
  return X;
}

}  // namespace trajlut::collision::testing
