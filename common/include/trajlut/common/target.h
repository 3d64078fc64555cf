#pragma once
// The target: one rigid body (a tumbling satellite, a thrown ball) with mass,
// inertia, collision primitives and a grasp frame, and its motion.
//
// Frames: B is the target's body frame, ORIGIN AT ITS CENTRE OF MASS (the
// scenario gives shapes and the grasp frame in B).  G is the grasp frame in B.
//
// Motion models (both deterministic, no decision variable enters them):
//   kTumbling:  torque-free rotation (Euler's equations I w_dot = -w x I w in
//               B, attitude as a unit quaternion) and a COM moving uniformly
//               (p = p0 + v0 t).  Orbital relative motion is neglected: over
//               the ~10 s of a capture at LEO (mean motion ~1.1e-3 rad/s) it
//               moves the target by millimetres.
//   kBallistic: the same rotation, COM under constant gravity
//               (p = p0 + v0 t + g t^2 / 2, exact).
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "trajlut/common/geometry.h"

namespace trajlut {

struct TargetModel {
  std::string name;
  double mass = 0;                                   // [kg], > 0
  Eigen::Matrix3d I_B = Eigen::Matrix3d::Identity(); // about the COM, B's axes [kg m^2], SPD
  std::vector<CollisionShape> shapes;                // in B; names unique
  Eigen::Isometry3d X_BG = Eigen::Isometry3d::Identity();  // grasp frame
  std::string grasp_feature;  // name of the shape the gripper closes on ("" if none)
  int shape_index(const std::string& name) const;    // -1 when absent
};

enum class MotionType { kTumbling, kBallistic };

struct MotionModel {
  MotionType type = MotionType::kTumbling;
  Eigen::Vector3d gravity_W = Eigen::Vector3d::Zero();  // used by kBallistic only [m/s^2]
};

// State at t = 0.  w_B is the angular velocity in the BODY frame.
struct TargetInitialState {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();   // COM position
  Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();   // COM velocity
  Eigen::Vector3d w_B = Eigen::Vector3d::Zero();   // angular velocity, in B [rad/s]
};

// Full state at time t, with first derivatives for d/dT of terminal constraints.
struct TargetState {
  double t = 0;
  // Body (COM) quantities, in W.
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();       // COM velocity
  Eigen::Vector3d a_W = Eigen::Vector3d::Zero();       // COM acceleration (gravity or 0)
  Eigen::Vector3d w_W = Eigen::Vector3d::Zero();       // angular velocity
  Eigen::Vector3d w_B = Eigen::Vector3d::Zero();       // the same, in B
  Eigen::Vector3d alpha_W = Eigen::Vector3d::Zero();   // angular acceleration
  // Grasp frame quantities, in W.  d/dt of the grasp pose is (v_WG, w_W);
  // d/dt of v_WG is a_WG.
  Eigen::Isometry3d X_WG = Eigen::Isometry3d::Identity();
  Eigen::Vector3d v_WG = Eigen::Vector3d::Zero();     // velocity of G's origin
  Eigen::Vector3d a_WG = Eigen::Vector3d::Zero();     // acceleration of G's origin

  Eigen::Isometry3d X_WB() const;
};

// The target's motion from one initial state, propagated once on a fine grid.
// Construction integrates the rotation with classical RK4 at `step` up to
// t_max and stores the grid states; state_at(t) takes one RK4 step of length
// t - t_k from the grid point t_k <= t, so every query costs one RK4 step and
// agrees with a direct integration at that step size.  Default step 5 ms: at
// |w| <= 0.2 rad/s the RK4 local error (w h)^5 is ~1e-15, so the result is
// integration-exact for the planner's purposes (tests bound energy and
// momentum drift over 60 s).  Translation is evaluated in closed form.
class TargetTrajectory {
 public:
  TargetTrajectory(const TargetModel& model, const MotionModel& motion,
                   const TargetInitialState& initial, double t_max, double step = 5e-3);
  // t in [0, t_max]; throws std::out_of_range outside (no extrapolation).
  TargetState state_at(double t) const;
  void state_at(double t, TargetState& out) const;  // allocation-free variant
  double t_max() const { return t_max_; }

  // Rotational kinetic energy 1/2 w_B^T I w_B and angular momentum about the
  // COM in W (R I w_B), for tests of the integrator.
  double kinetic_energy(const TargetState& s) const;
  Eigen::Vector3d angular_momentum_W(const TargetState& s) const;

 private:
  Eigen::Matrix3d I_B_;
  Eigen::Matrix3d I_B_inv_;
  Eigen::Isometry3d X_B_G_;
  MotionModel motion_;
  TargetInitialState initial_;
  double t_max_;
  double step_;
  std::vector<Eigen::Quaterniond> q_grid_;
  std::vector<Eigen::Vector3d> w_grid_;
};

}  // namespace trajlut
