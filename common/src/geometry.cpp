#include "trajlut/common/geometry.h"

#include <cmath>

namespace trajlut {

collision::Pose<double> to_collision_pose(const Eigen::Isometry3d& X_AB) {
  collision::Pose<double> out{};
  const Eigen::Matrix3d R = X_AB.linear();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out.R.m[i][j] = R(i, j);
  out.p = {X_AB.translation().x(), X_AB.translation().y(), X_AB.translation().z()};
  return out;
}

Eigen::Isometry3d from_collision_pose(const collision::Pose<double>& X_AB) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out.linear()(i, j) = X_AB.R.m[i][j];
  out.translation() = Eigen::Vector3d(X_AB.p.x, X_AB.p.y, X_AB.p.z);
  return out;
}

Eigen::Quaterniond quaternion_from_rotation_vector(const Eigen::Vector3d& r) {
  const double angle = r.norm();
  // sin(a/2)/a = 1/2 - a^2/48 + ...: below 1e-8 the second term is < 1e-17
  // relative, so the truncated series is exact in double and avoids 0/0.
  const double half_sinc = angle < 1e-8 ? 0.5 - angle * angle / 48.0 : std::sin(0.5 * angle) / angle;
  Eigen::Quaterniond q(std::cos(0.5 * angle), half_sinc * r.x(), half_sinc * r.y(), half_sinc * r.z());
  q.normalize();
  return q;
}

Eigen::Vector3d rotation_vector_from_quaternion(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in.normalized();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const double s = q.vec().norm();
  // angle = 2 atan2(s, w); angle / s -> 2 / w as s -> 0 (w -> 1): no division by zero.
  const double angle = 2.0 * std::atan2(s, q.w());
  const double scale = s < 1e-12 ? 2.0 / q.w() : angle / s;
  return scale * q.vec();
}

Eigen::Matrix3d rotation_from_rpy(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

}  // namespace trajlut
