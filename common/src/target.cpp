#include "trajlut/common/target.h"

#include <cmath>
#include <sstream>

namespace trajlut {
namespace {

struct RotState {
  Eigen::Vector4d q4;  // (qw, qx, qy, qz) of q_WB
  Eigen::Vector3d w_B;
};

// Euler's equations, torque free: I w_dot = -w x (I w), in B.
Eigen::Vector3d euler_rate(const Eigen::Matrix3d& I, const Eigen::Matrix3d& I_inv, const Eigen::Vector3d& w) {
  return -I_inv * w.cross(I * w);
}

// q_dot = 1/2 q (x) (0, w_B): body-frame angular velocity on the right.
Eigen::Vector4d quat_rate(const Eigen::Vector4d& q, const Eigen::Vector3d& w) {
  const Eigen::Vector3d u = q.tail<3>();
  Eigen::Vector4d d;
  d[0] = -0.5 * u.dot(w);
  d.tail<3>() = 0.5 * (q[0] * w + u.cross(w));
  return d;
}

RotState rk4_step(const Eigen::Matrix3d& I, const Eigen::Matrix3d& I_inv, const RotState& s, double h) {
  auto f = [&](const RotState& x, Eigen::Vector4d& dq, Eigen::Vector3d& dw) {
    dq = quat_rate(x.q4, x.w_B);
    dw = euler_rate(I, I_inv, x.w_B);
  };
  Eigen::Vector4d dq1, dq2, dq3, dq4;
  Eigen::Vector3d dw1, dw2, dw3, dw4;
  f(s, dq1, dw1);
  f({s.q4 + 0.5 * h * dq1, s.w_B + 0.5 * h * dw1}, dq2, dw2);
  f({s.q4 + 0.5 * h * dq2, s.w_B + 0.5 * h * dw2}, dq3, dw3);
  f({s.q4 + h * dq3, s.w_B + h * dw3}, dq4, dw4);
  RotState out{s.q4 + (h / 6) * (dq1 + 2 * dq2 + 2 * dq3 + dq4), s.w_B + (h / 6) * (dw1 + 2 * dw2 + 2 * dw3 + dw4)};
  out.q4.normalize();  // |q4| stays ~1; renormalising removes the O(h^5) drift off the unit sphere
  return out;
}

}  // namespace

int TargetModel::shape_index(const std::string& n) const {
  for (std::size_t k = 0; k < shapes.size(); ++k)
    if (shapes[k].name == n) return static_cast<int>(k);
  return -1;
}

Eigen::Isometry3d TargetState::X_WB() const {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = q_WB.toRotationMatrix();
  X.translation() = p_W;
  return X;
}

TargetTrajectory::TargetTrajectory(const TargetModel& model, const MotionModel& motion,
                                   const TargetInitialState& initial, double t_max, double step)
    : I_B_(model.I_B), X_B_G_(model.X_BG), motion_(motion), initial_(initial), t_max_(t_max), step_(step) {
  if (!(t_max >= 0) || !std::isfinite(t_max)) throw std::invalid_argument("TargetTrajectory: t_max must be finite and >= 0");
  if (!(step > 0)) throw std::invalid_argument("TargetTrajectory: step must be > 0");
  const Eigen::LLT<Eigen::Matrix3d> llt(I_B_);
  if (llt.info() != Eigen::Success) throw std::invalid_argument("TargetTrajectory: inertia is not positive definite");
  I_B_inv_ = I_B_.inverse();
  const std::size_t n_steps = static_cast<std::size_t>(std::ceil(t_max / step)) + 1;
  q_grid_.reserve(n_steps + 1);
  w_grid_.reserve(n_steps + 1);
  const Eigen::Quaterniond q0 = initial.q_WB.normalized();
  RotState s{Eigen::Vector4d(q0.w(), q0.x(), q0.y(), q0.z()), initial.w_B};
  for (std::size_t k = 0; k <= n_steps; ++k) {
    q_grid_.emplace_back(s.q4[0], s.q4[1], s.q4[2], s.q4[3]);
    w_grid_.push_back(s.w_B);
    s = rk4_step(I_B_, I_B_inv_, s, step_);
  }
}

TargetState TargetTrajectory::state_at(double t) const {
  TargetState s;
  state_at(t, s);
  return s;
}

void TargetTrajectory::state_at(double t, TargetState& out) const {
  // 1e-9 s slack: a caller's T_max computed as s * T may round a ulp past t_max.
  if (!(t >= 0 && t <= t_max_ + 1e-9)) {
    std::ostringstream os;
    os << "TargetTrajectory::state_at: t = " << t << " outside [0, " << t_max_ << "]";
    throw std::out_of_range(os.str());
  }
  const std::size_t k = std::min(static_cast<std::size_t>(std::floor(t / step_)), q_grid_.size() - 1);
  const double dt = t - static_cast<double>(k) * step_;
  const Eigen::Quaterniond& qk = q_grid_[k];
  RotState r{Eigen::Vector4d(qk.w(), qk.x(), qk.y(), qk.z()), w_grid_[k]};
  if (dt > 0) r = rk4_step(I_B_, I_B_inv_, r, dt);

  out.t = t;
  out.q_WB = Eigen::Quaterniond(r.q4[0], r.q4[1], r.q4[2], r.q4[3]);
  const Eigen::Matrix3d R = out.q_WB.toRotationMatrix();
  out.w_B = r.w_B;
  out.w_W = R * r.w_B;
  out.alpha_W = R * euler_rate(I_B_, I_B_inv_, r.w_B);  // d/dt (R w_B) = R (w_B x w_B + w_B_dot)
  const Eigen::Vector3d g = motion_.type == MotionType::kBallistic ? motion_.gravity_W : Eigen::Vector3d::Zero();
  out.p_W = initial_.p_W + t * initial_.v_W + 0.5 * t * t * g;
  out.v_W = initial_.v_W + t * g;
  out.a_W = g;
  const Eigen::Vector3d r_W = R * X_B_G_.translation();  // COM -> grasp origin, in W
  out.X_WG.linear() = R * X_B_G_.linear();
  out.X_WG.translation() = out.p_W + r_W;
  out.v_WG = out.v_W + out.w_W.cross(r_W);
  out.a_WG = out.a_W + out.alpha_W.cross(r_W) + out.w_W.cross(out.w_W.cross(r_W));
}

double TargetTrajectory::kinetic_energy(const TargetState& s) const { return 0.5 * s.w_B.dot(I_B_ * s.w_B); }

Eigen::Vector3d TargetTrajectory::angular_momentum_W(const TargetState& s) const {
  return s.q_WB.toRotationMatrix() * (I_B_ * s.w_B);
}

}  // namespace trajlut
