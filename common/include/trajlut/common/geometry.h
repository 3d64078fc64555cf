#pragma once
// Shared geometry helpers of trajlut::common: collision shapes attached to a
// body, conversions between Eigen and the gpu_collision Pose, and the
// rotation-vector / quaternion maps used by the robot and target models.
//
// Conventions (one for the whole library):
//   * Quaternions are Eigen::Quaterniond, Hamilton product, q_AB rotates
//     vectors from B to A (R_AB = q_AB.toRotationMatrix()).  When written as 4
//     numbers the order is (qw, qx, qy, qz), as in CellResult::base_pose_via.
//   * Twists are [linear; angular] (6 rows), linear first.
//   * X_AB is the pose of frame B in frame A; p_AC is the point C in A.
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "trajlut/gpu_collision/primitives.h"
#include "trajlut/gpu_collision/vec.h"

namespace trajlut {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Matrix6Xd = Eigen::Matrix<double, 6, Eigen::Dynamic>;
using Matrix3Xd = Eigen::Matrix<double, 3, Eigen::Dynamic>;

// One collision primitive rigidly attached to a body (a robot link, the base,
// the target).  Its frame G is given in the body frame B:
//   sphere:  centre at G's origin, `radius`;
//   capsule: segment from -half_length to +half_length along G's z, `radius`;
//   obb:     box centred at G's origin, axes = G's axes, half extents `half`.
// AABB is not produced by the model (a body-attached box rotates with it).
struct CollisionShape {
  std::string name;  // unique within its body (URDF collision name, or "<link>#<k>")
  collision::ShapeType type = collision::ShapeType::kSphere;
  Eigen::Isometry3d X_BG = Eigen::Isometry3d::Identity();
  double radius = 0;
  double half_length = 0;
  Eigen::Vector3d half = Eigen::Vector3d::Zero();
  // false when the shape is a conservative stand-in for the described geometry
  // (a URDF cylinder replaced by its enclosing capsule); true otherwise.
  bool exact = true;
};

// Eigen isometry -> the flat pose record the collision batch consumes.
collision::Pose<double> to_collision_pose(const Eigen::Isometry3d& X_AB);
// And back.
Eigen::Isometry3d from_collision_pose(const collision::Pose<double>& X_AB);

// exp map: rotation vector (axis * angle [rad]) -> unit quaternion.  Exact
// for every input; uses the Taylor series below |r| = 1e-8 (no division by a
// zero angle).
Eigen::Quaterniond quaternion_from_rotation_vector(const Eigen::Vector3d& r);
// log map: unit quaternion -> rotation vector with angle in [0, pi].  The sign
// of q is normalised (qw >= 0) first, so q and -q give the same vector.
Eigen::Vector3d rotation_vector_from_quaternion(const Eigen::Quaterniond& q);
// Rotation from URDF roll-pitch-yaw (fixed axes X, then Y, then Z):
// R = Rz(yaw) * Ry(pitch) * Rx(roll).
Eigen::Matrix3d rotation_from_rpy(double roll, double pitch, double yaw);
// Skew-symmetric matrix [v]x with [v]x w = v x w.
Eigen::Matrix3d skew(const Eigen::Vector3d& v);

}  // namespace trajlut
