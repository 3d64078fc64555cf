#include "trajlut/planner/trajectory_problem.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace trajlut::planner {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// A soft-min row's value from its minimum m and sum of exps (>= 1: the
// minimum's own term), for the CPU's rows and the evaluator's alike.
double softmin_row_value(double margin, double m, double sum, double beta) {
  return margin - (m - std::log(sum) / beta);
}

// vee of the antisymmetric part: 1/2 vee(M - M^T).
Eigen::Vector3d half_vee_antisym(const Eigen::Matrix3d& M) {
  return 0.5 * Eigen::Vector3d(M(2, 1) - M(1, 2), M(0, 2) - M(2, 0), M(1, 0) - M(0, 1));
}

// World-frame rotation perturbation of a quaternion: q + dq = exp(dtheta/2) q
// to first order gives dtheta = 2 vec(dq (x) q^*).
Eigen::Vector3d rotation_perturbation(const Eigen::Quaterniond& q, const Eigen::Vector4d& dq_wxyz) {
  const Eigen::Vector3d qv(q.x(), q.y(), q.z());
  const Eigen::Vector3d dqv = dq_wxyz.tail<3>();
  return 2.0 * (q.w() * dqv - dq_wxyz[0] * qv - dqv.cross(qv));
}

}  // namespace

struct TrajectoryProblem::Scratch {
  Scratch(const RobotModel& model, int nz) : data_term(model, nz) {}
  std::vector<RobotData> data;           // per via point: kinematics at (base_k, q_k)
  RobotData data_term;                   // base integration (sized for nz) and twist derivatives
  std::vector<TargetState> target;       // per via point
  std::vector<collision::Pose<double>> poses;
  std::vector<collision::DistanceResult<double>> results;  // with gradient
  std::vector<double> distances;                            // nv * n_pairs, frame-major
  Eigen::MatrixXd P;                     // nj x np control points
  std::vector<double> Ns, dNs, ddNs;     // basis at an arbitrary s (integration callback)
  // The base's sensitivity [dp_W; dtheta_W] (dtheta a world-frame rotation) to the nz
  // spline variables: at T (D_base_T, 6 x nz, joint-major columns z = j * nc + i - 2) for
  // the cost and terminal rows, and per via in the chaining kernel's layout (6 rows of
  // chain_ld, i-major columns, see collision_chain.h) with base_cols[k] its leading
  // columns that are not exactly zero (the rest: control points starting after s_k).
  Matrix6Xd D_base_T;
  LaneArray<double> D_chain;                // nv * 6 * chain_ld
  std::vector<int> base_cols;               // per via
  // Per via, the joints' axes and origins in the kernel's lanes ([c * njp + j]).
  LaneArray<double> axis_lanes, origin_lanes;  // nv * 3 * njp
  LaneArray<double> acc;                    // one collision row's spline columns, i-major (chain_ld)
  std::vector<double> target_lanes;         // device rows: per via the target's p_W, v_W, w_W
  collision::SoftminRows device_rows;       // device rows: the evaluator's output (softmin_rows.h)
  ChainTerm term;                           // the kernel's input, constant fields set once
  std::vector<double> dist;                 // soft-min: per pair the distances at via 0 .. nv-1
  std::vector<double> soft_e;               // per via: exp(-beta (d_k - min)) of the current soft-min row
  Matrix6Xd J, d_dq, d_dqdot;
  double e[9];                           // terminal errors e_p, e_R, e_v
  Eigen::Vector3d z_E, z_G;              // approach axes of the gripper and grasp frames at T
  std::vector<double> e_jac;             // 9 x n_x
  TwistSensitivityChainFn chain;            // d(base twist)/d(q, q') -> d/dz (base integration)
  std::vector<std::vector<char>> supports;  // supports[i][j]: joint i moves joint j's body
  Eigen::VectorXd qd, vmax;
  Matrix3Xd Dq, Dqd;
  JointTrajectoryFn plain;                  // the same path without sensitivities
};

namespace {
// Slack grasp tolerances (Scenario::grasp) are the norm-inequality terminal rows.
ProblemOptions with_grasp_tolerances(ProblemOptions options, const Scenario& scenario) {
  if (scenario.grasp.slack) options.terminal = TerminalForm::kNormInequality;
  return options;
}
}  // namespace

TrajectoryProblem::TrajectoryProblem(const Scenario& scenario, const ScenarioCollision& collision,
                                     collision::BatchEvaluator& evaluator,
                                     const ProblemOptions& options)
    : sc_(scenario),
      col_(collision),
      evaluator_(evaluator),
      options_(with_grasp_tolerances(options, scenario)),
      basis_(scenario.n_ctrl + 2),
      nj_(scenario.robot.n_joints()),
      nc_(scenario.n_ctrl),
      np_(scenario.n_ctrl + 2),
      nv_(scenario.n_via),
      nz_(nj_ * nc_),
      n_x_(nz_ + 1),
      free_base_(scenario.robot.base_type() == BaseType::kFreeFloating),
      njp_(chain_lanes_pad(nj_)),
      chain_ld_(nc_ * njp_),
      scratch_(std::make_unique<Scratch>(scenario.robot, nz_)) {
  if (nv_ < 2) throw std::invalid_argument("TrajectoryProblem: n_via must be >= 2");
  if (scenario.q0.size() != nj_) throw std::invalid_argument("TrajectoryProblem: q0 size != n_joints");
  if (options_.softmin_beta <= 0) throw std::invalid_argument("TrajectoryProblem: softmin_beta must be > 0");
  if (options_.base_substeps < 1) throw std::invalid_argument("TrajectoryProblem: base_substeps must be >= 1");

  margin_raise_.assign(collision.model.pairs.size(), 0.0);
  set_bounds();
  set_via_basis();
  set_collision_rows();
  set_tolerances();
  size_scratch();
  set_chain_layout();
  set_joint_path();
  set_device_rows();
}

void TrajectoryProblem::set_bounds() {
  // Joint limits on every free control point, T in [T_min, T_max].
  const Eigen::VectorXd lo = sc_.robot.lower_limits(), hi = sc_.robot.upper_limits();
  lb_.resize(n_x_);
  ub_.resize(n_x_);
  for (int j = 0; j < nj_; ++j) {
    for (int i = 0; i < nc_; ++i) {
      lb_[j * nc_ + i] = lo[j];
      ub_[j * nc_ + i] = hi[j];
    }
  }
  lb_[nz_] = sc_.T_min;
  ub_[nz_] = sc_.T_max;
}

void TrajectoryProblem::set_via_basis() {
  s_via_.resize(nv_);
  N_.resize(static_cast<size_t>(nv_) * np_);
  dN_.resize(static_cast<size_t>(nv_) * np_);
  std::vector<double> dd(np_);
  for (int k = 0; k < nv_; ++k) {
    s_via_[k] = static_cast<double>(k) / (nv_ - 1);
    basis_.evaluate(s_via_[k], &N_[k * np_], &dN_[k * np_], dd.data());
  }
}

void TrajectoryProblem::set_collision_rows() {
  const int n_pairs = static_cast<int>(col_.model.pairs.size());
  row_of_.assign(static_cast<size_t>(nv_) * n_pairs, -1);
  int row = 2 * nj_ * nc_;
  // Enforced iff t_k <= enforce_until * T, i.e. s_k <= enforce_until; the 1e-12
  // keeps s = 1 enforced for enforce_until = 1 despite rounding of k / (n - 1).
  auto enforced = [&](int k, int p) { return s_via_[k] <= col_.enforce_until[p] + 1e-12; };
  if (options_.layout == CollisionLayout::kPerViaPoint) {
    for (int k = 1; k < nv_; ++k) {
      for (int p = 0; p < n_pairs; ++p) {
        if (!enforced(k, p)) continue;
        row_of_[k * n_pairs + p] = row++;
        pair_of_row_.push_back(p);
        via_of_row_.push_back(k);
      }
    }
  } else {
    for (int p = 0; p < n_pairs; ++p) {
      // Enforced via points are a prefix (s_k grows with k): 1 .. end - 1.
      int end = 1;
      while (end < nv_ && enforced(end, p)) ++end;
      if (end == 1) continue;
      pair_of_row_.push_back(p);
      via_of_row_.push_back(-1);
      via_end_.push_back(end);
      ++row;
    }
  }
  const bool eq_form = options_.terminal == TerminalForm::kEquality;
  n_ineq_ = row + (eq_form ? 0 : 3);
  n_eq_ = eq_form ? 9 : 0;
}

void TrajectoryProblem::set_tolerances() {
  // Tolerances.  The terminal equalities: each component within tol / sqrt(3),
  // so the norm is within the scenario's tolerance (orientation rows are
  // sin(angle) * axis).
  // Velocity rows (|V|/vmax - T, seconds): 1e-6 s lets qdot exceed its limit
  // by 1e-6 / T relative (2 ppm at T = 0.5 s), SLSQP's usual constraint
  // accuracy.  Collision rows: 1e-6 m.  Normalised terminal rows
  // (|e|^2 / tol^2 - 1): 1e-6, half a ppm of the tolerance.
  ineq_tol_.assign(n_ineq_, 1e-6);
  const double inv_sqrt3 = 1.0 / std::sqrt(3.0);
  const Tolerances& tol = sc_.tolerances;
  const bool eq_form = options_.terminal == TerminalForm::kEquality;
  if (!(tol.orientation > 0 && tol.orientation < 1.5 && tol.position > 0 && tol.velocity > 0)) {
    // sin(angle) is monotonic below pi/2: the orientation row needs tol < pi/2.
    throw std::invalid_argument("TrajectoryProblem: tolerances must be > 0 and orientation < 1.5 rad");
  }
  terminal_scale_[0] = tol.position;
  terminal_scale_[1] = std::sin(tol.orientation);
  terminal_scale_[2] = tol.velocity;
  if (eq_form) {
    eq_tol_ = {tol.position * inv_sqrt3, tol.position * inv_sqrt3, tol.position * inv_sqrt3,
               std::sin(tol.orientation) * inv_sqrt3, std::sin(tol.orientation) * inv_sqrt3,
               std::sin(tol.orientation) * inv_sqrt3, tol.velocity * inv_sqrt3,
               tol.velocity * inv_sqrt3, tol.velocity * inv_sqrt3};
  }
}

void TrajectoryProblem::size_scratch() {
  Scratch& S = *scratch_;
  S.data.reserve(nv_);
  for (int k = 0; k < nv_; ++k) S.data.emplace_back(sc_.robot);
  S.target.resize(nv_);
  S.poses.resize(static_cast<size_t>(nv_) * col_.model.n_bodies);
  S.P.resize(nj_, np_);
  S.Ns.resize(np_);
  S.dNs.resize(np_);
  S.ddNs.resize(np_);
  S.D_base_T = Matrix6Xd::Zero(6, nz_);
  S.D_chain.assign(static_cast<size_t>(nv_) * 6 * chain_ld_, 0.0);
  S.base_cols.assign(nv_, 0);
  S.axis_lanes.assign(static_cast<size_t>(nv_) * 3 * njp_, 0.0);
  S.origin_lanes.assign(static_cast<size_t>(nv_) * 3 * njp_, 0.0);
  S.acc.assign(chain_ld_, 0.0);
  S.distances.assign(static_cast<size_t>(nv_) * col_.model.pairs.size(), 0.0);
  S.dist.assign(static_cast<size_t>(col_.model.pairs.size()) * nv_, 0.0);
  S.soft_e.assign(nv_, 0.0);
  S.J.resize(6, nj_);
  S.d_dq.resize(6, nj_);
  S.d_dqdot.resize(6, nj_);
  S.e_jac.assign(9 * static_cast<size_t>(n_x_), 0.0);
  S.qd.resize(nj_);
  S.vmax = sc_.robot.velocity_limits();
  S.Dq.resize(3, nj_);
  S.Dqd.resize(3, nj_);
  q_.assign(nv_, Eigen::VectorXd::Zero(nj_));
  qs_.assign(nv_, Eigen::VectorXd::Zero(nj_));
  base_.assign(nv_, sc_.base_pose);
  dbase_.assign(nv_, Eigen::MatrixXd::Zero(7, nz_));
}

void TrajectoryProblem::set_chain_layout() {
  Scratch& S = *scratch_;
  const int n_pairs = static_cast<int>(col_.model.pairs.size());
  // Joint ancestry: joint i supports joint j when i's body is j's body or an
  // ancestor of it.
  const auto& bodies = sc_.robot.bodies();
  const auto& joints = sc_.robot.joints();
  S.supports.assign(nj_, std::vector<char>(nj_, 0));
  for (int j = 0; j < nj_; ++j) {
    for (int b = joints[j].body; b >= 0; b = bodies[b].parent) {
      if (bodies[b].joint >= 0) S.supports[bodies[b].joint][j] = 1;
    }
  }
  // Chaining kernel lane masks.
  revolute_lanes_.assign(njp_, 0);
  for (int j = 0; j < nj_; ++j) revolute_lanes_[j] = joints[j].type == JointType::kRevolute ? -1 : 0;
  moves_lanes_.assign(static_cast<size_t>(sc_.robot.n_bodies()) * njp_, 0);
  for (int b = 0; b < sc_.robot.n_bodies(); ++b) {
    for (const int j : sc_.robot.supporting_joints(b)) moves_lanes_[static_cast<size_t>(b) * njp_ + j] = -1;
  }
  S.term.njp = njp_;
  S.term.revolute = revolute_lanes_.data();
  S.term.ld = chain_ld_;
  pair_side_kind_.resize(2 * n_pairs);
  pair_side_body_.resize(2 * n_pairs);
  for (int p = 0; p < n_pairs; ++p) {
    const int geoms[2] = {col_.model.pairs[p].first, col_.model.pairs[p].second};
    for (int side = 0; side < 2; ++side) {
      const int body = col_.model.geometries[geoms[side]].body;
      pair_side_body_[2 * p + side] = body;
      pair_side_kind_[2 * p + side] = body < sc_.robot.n_bodies() ? SideKind::kArm
                                      : body == col_.base_body   ? SideKind::kBase
                                      : body == col_.target_body ? SideKind::kTarget
                                                                 : SideKind::kStatic;
    }
  }
  // Local support of the cubic basis: at most 4 of the free control points'
  // functions are nonzero at a via point; the chaining loops run over those.
  basis_lo_.assign(nv_, np_);
  basis_hi_.assign(nv_, 2);
  for (int k = 0; k < nv_; ++k) {
    for (int i = 2; i < np_; ++i) {
      if (N_[k * np_ + i] == 0.0) continue;
      basis_lo_[k] = std::min(basis_lo_[k], i);
      basis_hi_[k] = i + 1;
    }
  }
}

void TrajectoryProblem::set_joint_path() {
  Scratch& S = *scratch_;
  // The joint path in s for the base integration (q(s), q'(s)), and the
  // chaining of the base twist's derivatives to the free control points:
  // dq_j/dP_{j,i} = N_i(s), dq'_j/dP_{j,i} = N_i'(s), nonzero only for the
  // <= 4 basis functions whose span holds s.
  S.chain = [this](double s, const Matrix6Xd& nu_dq, const Matrix6Xd& nu_dqs, Eigen::Ref<Eigen::MatrixXd> U) {
    Scratch& T = *scratch_;
    basis_.evaluate(s, T.Ns.data(), T.dNs.data(), T.ddNs.data());
    U.setZero();
    for (int i = 2; i < np_; ++i) {
      if (T.Ns[i] == 0.0 && T.dNs[i] == 0.0) continue;
      for (int j = 0; j < nj_; ++j) {
        U.col(spline_col(j, i)) = nu_dq.col(j) * T.Ns[i] + nu_dqs.col(j) * T.dNs[i];
      }
    }
  };
  S.plain = [this](double s, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> qs) {
    Scratch& T = *scratch_;
    basis_.evaluate(s, T.Ns.data(), T.dNs.data(), T.ddNs.data());
    for (int j = 0; j < nj_; ++j) {
      double v = 0, d = 0;
      for (int i = 0; i < np_; ++i) {
        v += T.Ns[i] * T.P(j, i);
        d += T.dNs[i] * T.P(j, i);
      }
      q[j] = v;
      qs[j] = d;
    }
  };
}

void TrajectoryProblem::set_device_rows() {
  Scratch& S = *scratch_;
  const int n_pairs = static_cast<int>(col_.model.pairs.size());
  // Soft-min rows on the evaluator (ProblemOptions::softmin_rows_on_device).
  device_rows_ = options_.softmin_rows_on_device && options_.layout == CollisionLayout::kSoftMinPerPair &&
                 !free_base_ && !pair_of_row_.empty() && evaluator_.supports_softmin_rows();
  if (device_rows_) {
    collision::SoftminRowSpec spec;
    spec.n_frames = nv_;
    spec.n_pairs = n_pairs;
    spec.njp = njp_;
    spec.n_points = np_;
    spec.beta = options_.softmin_beta;
    spec.row_pair = pair_of_row_;
    spec.row_via_end = via_end_;
    spec.side.resize(2 * n_pairs);
    spec.side_body.assign(2 * n_pairs, -1);
    for (int i = 0; i < 2 * n_pairs; ++i) {
      spec.side[i] = pair_side_kind_[i] == SideKind::kArm      ? collision::RowSide::kArm
                     : pair_side_kind_[i] == SideKind::kTarget ? collision::RowSide::kTarget
                                                               : collision::RowSide::kNone;  // fixed base, static
      if (pair_side_kind_[i] == SideKind::kArm) spec.side_body[i] = pair_side_body_[i];
    }
    spec.moves.assign(moves_lanes_.data(), moves_lanes_.data() + moves_lanes_.size());
    spec.revolute.assign(revolute_lanes_.data(), revolute_lanes_.data() + revolute_lanes_.size());
    spec.N = N_;
    spec.basis_lo = basis_lo_;
    spec.basis_hi = basis_hi_;
    spec.s_via = s_via_;
    device_rows_id_ = evaluator_.set_softmin_rows(spec);
    S.target_lanes.assign(static_cast<size_t>(nv_) * 9, 0.0);
  }
}

TrajectoryProblem::~TrajectoryProblem() = default;

void TrajectoryProblem::control_points(const double* x, int j, double* P) const {
  P[0] = P[1] = sc_.q0[j];
  for (int i = 0; i < nc_; ++i) P[i + 2] = x[j * nc_ + i];
}

std::string TrajectoryProblem::ineq_name(int r) const {
  const int nvel = 2 * nj_ * nc_;
  if (r < nvel) {
    const int side = r % 2, ji = r / 2;
    return "velocity " + sc_.robot.joints()[ji / nc_].name + " derivative control point " +
           std::to_string(ji % nc_ + 1) + (side == 0 ? " upper" : " lower");
  }
  if (options_.terminal == TerminalForm::kNormInequality && r >= n_ineq_ - 3) {
    static const char* names[3] = {"terminal position |e|^2/tol^2 - 1", "terminal orientation |e|^2/sin(tol)^2 - 1",
                                   "terminal velocity |e|^2/tol^2 - 1"};
    return names[r - (n_ineq_ - 3)];
  }
  const int c = r - nvel;
  const auto& pr = col_.model.pairs[pair_of_row_[c]];
  const std::string pair = col_.geometry_names[pr.first] + " vs " + col_.geometry_names[pr.second];
  return via_of_row_[c] < 0 ? "collision " + pair + " (soft-min over via points)"
                            : "collision " + pair + " at via " + std::to_string(via_of_row_[c]);
}

std::string TrajectoryProblem::eq_name(int i) const {
  static const char* names[9] = {"terminal position x", "terminal position y", "terminal position z",
                                 "terminal orientation x", "terminal orientation y",
                                 "terminal orientation z", "terminal velocity x",
                                 "terminal velocity y", "terminal velocity z"};
  return names[i];
}

void TrajectoryProblem::evaluate(const double* x, bool with_gradient, Evaluation& out) {
  if (!target_) throw std::logic_error("TrajectoryProblem::evaluate: set_target() was not called");
  const auto t_dyn0 = Clock::now();
  Scratch& S = *scratch_;
  const double T = x[nz_];
  for (int j = 0; j < nj_; ++j) {
    S.P(j, 0) = S.P(j, 1) = sc_.q0[j];
    for (int i = 0; i < nc_; ++i) S.P(j, i + 2) = x[j * nc_ + i];
  }
  for (int k = 0; k < nv_; ++k) {
    for (int j = 0; j < nj_; ++j) {
      double v = 0, d = 0;
      for (int i = 0; i < np_; ++i) {
        v += N_[k * np_ + i] * S.P(j, i);
        d += dN_[k * np_ + i] * S.P(j, i);
      }
      q_[k][j] = v;
      qs_[k][j] = d;
    }
  }

  // Base path (in s; see the header), with its sensitivity when asked.
  if (free_base_) {
    if (with_gradient) {
      integrate_base_with_sensitivity(sc_.robot, S.data_term, sc_.base_pose, S.plain, S.chain, nz_, s_via_,
                                      options_.base_substeps, base_, dbase_);
    } else {
      integrate_base(sc_.robot, S.data_term, sc_.base_pose, S.plain, s_via_, options_.base_substeps, base_);
    }
  }

  // Kinematics and target at every via point, then the batch's body poses.
  const int nb = col_.model.n_bodies;
  for (int k = 0; k < nv_; ++k) {
    const Eigen::Isometry3d X_WBase = base_[k].isometry();
    sc_.robot.forward_kinematics(X_WBase, q_[k], S.data[k]);
    target_->state_at(s_via_[k] * T, S.target[k]);
    sc_.fill_collision_poses(S.data[k], X_WBase, S.target[k].X_WB(), &S.poses[static_cast<size_t>(k) * nb]);
  }
  timers_.dynamics_s += seconds_since(t_dyn0);

  // The collision call starts as soon as the poses are known; on a GPU it runs
  // while the CPU does everything below that does not need its results (the
  // base sensitivity's chaining layout, cost, velocity and terminal rows, the
  // joints' lanes).  From here until finish, S.poses must not change (the CPU
  // evaluator reads them in finish) and S.results / S.distances are not read.
  // The work in between is arithmetic on presized buffers, but the terminal
  // rows call argument-checking robot functions: if one throws, the call is
  // finished before the exception leaves, so the evaluator (reused for every
  // start and cell) is not left pending.
  // Device rows need the joints' lanes and the target's states up front (the
  // evaluator reads them in begin_softmin_rows).
  const bool rows_on_device = device_rows_ && with_gradient;
  const auto t_begin0 = Clock::now();
  if (rows_on_device) {
    chain_lanes();
    target_lanes();
    evaluator_.begin_softmin_rows(S.poses, nv_,
                                  {S.axis_lanes.data(), S.origin_lanes.data(), S.target_lanes.data(), device_rows_id_});
  } else {
    evaluator_.begin_evaluate(S.poses, nv_, with_gradient ? collision::ResultMode::kFull
                                                          : collision::ResultMode::kDistances);
  }
  const double begin_s = seconds_since(t_begin0);
  timers_.batch_s += begin_s;
  timers_.collision_s += begin_s;
  if (!options_.overlap_collision) finish_collision(with_gradient);

  const auto t_cpu0 = Clock::now();
  try {
    if (free_base_ && with_gradient) base_chain_layout();
    evaluate_cost_and_velocity(T, with_gradient, out);
    evaluate_terminal(x, with_gradient, out);
  } catch (...) {
    if (evaluator_.pending()) finish_collision(with_gradient);
    throw;
  }
  timers_.dynamics_s += seconds_since(t_cpu0);
  if (with_gradient && !rows_on_device) {
    const auto t_lanes0 = Clock::now();
    chain_lanes();
    timers_.collision_s += seconds_since(t_lanes0);
  }
  if (options_.overlap_collision) {
    timers_.overlap_s += seconds_since(t_cpu0);
    finish_collision(with_gradient);
  }
  if (rows_on_device) {
    collision_rows_from_device(out);
  } else {
    collision_rows(with_gradient, out);
  }
}

void TrajectoryProblem::base_chain_layout() {
  Scratch& S = *scratch_;
  for (int k = 0; k < nv_; ++k) {
    double* D = &S.D_chain[static_cast<size_t>(k) * 6 * chain_ld_];
    int i_end = 2;  // free control points [2, i_end) move the base at s_k
    for (int j = 0; j < nj_; ++j) {
      for (int i = 2; i < np_; ++i) {
        const int z = spline_col(j, i), zc = chain_col(j, i);
        Vector6d d;
        d.head<3>() = dbase_[k].block<3, 1>(0, z);
        d.tail<3>() = rotation_perturbation(base_[k].q_WBase, dbase_[k].block<4, 1>(3, z));
        for (int c = 0; c < 6; ++c) D[c * chain_ld_ + zc] = d[c];
        if (!(d.array() == 0.0).all()) i_end = std::max(i_end, i + 1);
        if (k == nv_ - 1) S.D_base_T.col(z) = d;
      }
    }
    S.base_cols[k] = (i_end - 2) * njp_;
  }
}

void TrajectoryProblem::evaluate_cost_and_velocity(double T, bool with_gradient, Evaluation& out) {
  Scratch& S = *scratch_;
  // Cost: joint accelerations (exact) and base attitude.
  const double w_acc = sc_.weights.joint_acceleration;
  const auto& G = basis_.second_derivative_gram();
  double acc = 0;
  if (with_gradient) std::fill(out.cost_grad.begin(), out.cost_grad.end(), 0.0);
  for (int j = 0; j < nj_; ++j) {
    for (int a = 0; a < np_; ++a) {
      double GP = 0;
      for (int b = 0; b < np_; ++b) GP += G[a * np_ + b] * S.P(j, b);
      acc += S.P(j, a) * GP;
      if (with_gradient && a >= 2) out.cost_grad[j * nc_ + a - 2] = 2.0 * w_acc * GP / (T * T * T);
    }
  }
  out.cost = w_acc * acc / (T * T * T);
  if (with_gradient) out.cost_grad[nz_] = -3.0 * out.cost / T;
  if (free_base_ && sc_.weights.base_attitude > 0) {
    const Eigen::Vector3d r =
        rotation_vector_from_quaternion(base_[nv_ - 1].q_WBase * sc_.base_pose.q_WBase.conjugate());
    out.cost += sc_.weights.base_attitude * r.squaredNorm();
    // d|r|^2 = 2 r^T J_l^-1(r) dtheta = 2 r^T dtheta (r is an eigenvector of J_l^-1).
    if (with_gradient) {
      for (int z = 0; z < nz_; ++z) {
        out.cost_grad[z] += 2.0 * sc_.weights.base_attitude * r.dot(S.D_base_T.block<3, 1>(3, z));
      }
    }
  }

  // Velocity rows (linear).  The whole inequality Jacobian starts at zero here:
  // the collision rows add their T column into it.
  const Eigen::VectorXd& vmax = S.vmax;
  if (with_gradient) std::fill(out.ineq_jac.begin(), out.ineq_jac.end(), 0.0);
  for (int j = 0; j < nj_; ++j) {
    for (int i = 1; i <= nc_; ++i) {
      const double c = basis_.velocity_factor(i) / vmax[j];
      const double V = c * (S.P(j, i + 1) - S.P(j, i));
      const int r = 2 * (j * nc_ + i - 1);
      out.ineq[r] = V - T;
      out.ineq[r + 1] = -V - T;
      if (with_gradient) {
        double* g0 = &out.ineq_jac[static_cast<size_t>(r) * n_x_];
        double* g1 = g0 + n_x_;
        // P_{i+1} is free for i >= 1; P_i is free for i >= 2.
        g0[j * nc_ + i - 1] += c;
        g1[j * nc_ + i - 1] -= c;
        if (i >= 2) {
          g0[j * nc_ + i - 2] -= c;
          g1[j * nc_ + i - 2] += c;
        }
        g0[nz_] = -1.0;
        g1[nz_] = -1.0;
      }
    }
  }
}

void TrajectoryProblem::chain_lanes() {
  Scratch& S = *scratch_;
  // The joints' axes and origins per via point in the kernel's lanes.
  for (int k = 0; k < nv_; ++k) {
    const RobotData& data = S.data[k];
    double* axis = &S.axis_lanes[static_cast<size_t>(k) * 3 * njp_];
    double* origin = &S.origin_lanes[static_cast<size_t>(k) * 3 * njp_];
    for (int j = 0; j < nj_; ++j) {
      for (int c = 0; c < 3; ++c) {
        axis[c * njp_ + j] = data.axis_W(c, j);
        origin[c * njp_ + j] = data.p_WJ(c, j);
      }
    }
  }
}

void TrajectoryProblem::target_lanes() {
  Scratch& S = *scratch_;
  for (int k = 0; k < nv_; ++k) {
    const TargetState& ts = S.target[k];
    double* t = &S.target_lanes[static_cast<size_t>(k) * 9];
    for (int c = 0; c < 3; ++c) {
      t[c] = ts.p_W[c];
      t[3 + c] = ts.v_W[c];
      t[6 + c] = ts.w_W[c];
    }
  }
}

void TrajectoryProblem::finish_collision(bool with_gradient) {
  Scratch& S = *scratch_;
  const auto t0 = Clock::now();
  // A value-only evaluation needs no witness points: distances alone (the same
  // bits as the full results' distances, tests/collision_batch; a tenth of the
  // bytes from a GPU).
  if (device_rows_ && with_gradient) {
    evaluator_.finish(S.device_rows);
  } else if (with_gradient) {
    evaluator_.finish(S.results);
  } else {
    evaluator_.finish(S.distances);
  }
  const double wait_s = seconds_since(t0);
  timers_.batch_s += wait_s;
  timers_.collision_s += wait_s;
  // Time blocked until a GPU's results are there (what the CPU work since
  // begin_evaluate did not hide).  The CPU evaluator computes in finish: that
  // is collision work, not waiting.
  if (evaluator_.backend() == collision::Backend::kCuda) timers_.gpu_wait_s += wait_s;
}

void TrajectoryProblem::collision_rows(bool with_gradient, Evaluation& out) {
  Scratch& S = *scratch_;
  const auto t0 = Clock::now();
  if (with_gradient) {
    for (size_t i = 0; i < S.results.size(); ++i) S.distances[i] = S.results[i].distance;
  }
  const int n_pairs = static_cast<int>(col_.model.pairs.size());
  double dmin = std::numeric_limits<double>::infinity();
  for (int p = 0; p < n_pairs; ++p) dmin = std::min(dmin, S.distances[p]);  // via 0: always enforced
  if (options_.layout == CollisionLayout::kPerViaPoint) {
    dmin = per_via_rows(with_gradient, dmin, out);
  } else {
    dmin = softmin_rows(with_gradient, dmin, out);
  }
  min_distance_ = dmin;
  timers_.collision_s += seconds_since(t0);
}

void TrajectoryProblem::set_margin_raise(const std::vector<double>& raise) {
  if (raise.size() != margin_raise_.size()) {
    throw std::invalid_argument("TrajectoryProblem::set_margin_raise: " + std::to_string(raise.size()) +
                                " values, the model has " + std::to_string(margin_raise_.size()) + " pairs");
  }
  margin_raise_ = raise;
}

double TrajectoryProblem::per_via_rows(bool with_gradient, double dmin, Evaluation& out) {
  const Scratch& S = *scratch_;
  const int n_pairs = static_cast<int>(col_.model.pairs.size());
  const double margin = sc_.safety_margin;
  for (int k = 1; k < nv_; ++k) {
    for (int p = 0; p < n_pairs; ++p) {
      const int r = row_of_[k * n_pairs + p];
      if (r < 0) continue;
      const double d = S.distances[static_cast<size_t>(k) * n_pairs + p];
      dmin = std::min(dmin, d);
      out.ineq[r] = margin + margin_raise_[p] - d;
      if (with_gradient) {
        double* row = &out.ineq_jac[static_cast<size_t>(r) * n_x_];
        start_pair(p);
        add_distance_gradient(k, p, -1.0, row[nz_]);
        write_chained_row(row);
      }
    }
  }
  return dmin;
}

double TrajectoryProblem::softmin_rows(bool with_gradient, double dmin, Evaluation& out) {
  Scratch& S = *scratch_;
  const int n_pairs = static_cast<int>(col_.model.pairs.size());
  const double margin = sc_.safety_margin;
  const int row0 = 2 * nj_ * nc_;
  // Distances per pair, contiguous over the via points.
  for (int k = 0; k < nv_; ++k) {
    for (int p = 0; p < n_pairs; ++p) {
      S.dist[static_cast<size_t>(p) * nv_ + k] = S.distances[static_cast<size_t>(k) * n_pairs + p];
    }
  }
  // softmin = dmin_p - 1/beta log sum_k exp(-beta (d_k - dmin_p)): shifted by the
  // pair's own minimum so no exponent is positive (no overflow).
  const double beta = options_.softmin_beta;
  for (int c = 0; c < static_cast<int>(pair_of_row_.size()); ++c) {
    const int p = pair_of_row_[c];
    const int r = row0 + c;
    const int k_end = via_end_[c];
    const double* d = &S.dist[static_cast<size_t>(p) * nv_];
    double m = std::numeric_limits<double>::infinity();
    int k_min = 1;
    for (int k = 1; k < k_end; ++k) {
      if (d[k] < m) {
        m = d[k];
        k_min = k;
      }
    }
    const double sum = softmin_weights(d, k_min, k_end, m);
    dmin = std::min(dmin, m);
    out.ineq[r] = softmin_row_value(margin + margin_raise_[p], m, sum, beta);
    if (with_gradient) {
      double* row = &out.ineq_jac[static_cast<size_t>(r) * n_x_];
      start_pair(p);
      for (int k = 1; k < k_end; ++k) {
        const double w = S.soft_e[k] / sum;
        // Weights below 1e-12 change the row by less than 1e-12 of a distance gradient.
        if (w < 1e-12) continue;
        add_distance_gradient(k, p, -w, row[nz_]);
      }
      write_chained_row(row);
    }
  }
  return dmin;
}

double TrajectoryProblem::softmin_weights(const double* d, int k_min, int k_end, double m) {
  Scratch& S = *scratch_;
  const double beta = options_.softmin_beta;
  // The minimum's own term (exp(0) = 1) first, then the others in order:
  // with the sum >= 1 from the start, every term below 2^-53 leaves it
  // unchanged (round to nearest; e^-37 = 8.5e-17 < 2^-53 = 1.1e-16,
  // softmin_exp within 2 ulp) and has a gradient weight below 1e-12 (skipped
  // in softmin_rows), so none of them needs its exp call (summing in via order
  // computed those before the minimum's via: about half of them).
  double sum = 1.0;
  S.soft_e[k_min] = 1.0;
  for (int k = 1; k < k_end; ++k) {
    if (k == k_min) continue;
    const double x = -beta * (d[k] - m);
    if (x < -37.0) {
      S.soft_e[k] = 0.0;
      continue;
    }
    S.soft_e[k] = collision::softmin_exp(x);  // the device rows' exp (same bits)
    sum += S.soft_e[k];
  }
  return sum;
}

void TrajectoryProblem::start_pair(int p) {
  ChainTerm& t = scratch_->term;
  t.n_sides = 0;
  for (int side = 0; side < 2; ++side) {
    if (pair_side_kind_[2 * p + side] != SideKind::kArm) continue;
    ChainSide& cs = t.side[t.n_sides++];
    cs.moves = &moves_lanes_[static_cast<size_t>(pair_side_body_[2 * p + side]) * njp_];
    cs.sign = side == 0 ? -1.0 : 1.0;
  }
}

void TrajectoryProblem::add_distance_gradient(int k, int p, double weight, double& row_T) {
  Scratch& S = *scratch_;
  const int n_pairs = static_cast<int>(col_.model.pairs.size());
  ++timers_.distance_gradients;
  const auto& r = S.results[static_cast<size_t>(k) * n_pairs + p];
  const double n[3] = {r.n_AB_W.x, r.n_AB_W.y, r.n_AB_W.z};
  const Eigen::Vector3d& p_base = base_[k].p_W;
  ChainTerm& t = S.term;
  t.axis_W = &S.axis_lanes[static_cast<size_t>(k) * 3 * njp_];
  t.p_WJ = &S.origin_lanes[static_cast<size_t>(k) * 3 * njp_];
  for (int c = 0; c < 3; ++c) t.n_W[c] = n[c];
  t.weight = weight;
  t.N = &N_[static_cast<size_t>(k) * np_];
  t.basis_lo = basis_lo_[k];
  t.basis_hi = basis_hi_[k];
  // [sum sign n; sum sign (w - p_base) x n], element by element as Eigen's
  // g.head<3>() += sign * n; g.tail<3>() += sign * (w - p_base).cross(n).
  double g_base[6] = {0, 0, 0, 0, 0, 0};
  bool base_moves = false;
  int arm_side = 0;
  for (int side = 0; side < 2; ++side) {
    const SideKind kind = pair_side_kind_[2 * p + side];
    const double sign = side == 0 ? -1.0 : 1.0;
    const collision::Vec3<double>& wv = side == 0 ? r.p_WCa : r.p_WCb;
    const double w[3] = {wv.x, wv.y, wv.z};
    if (kind == SideKind::kArm) {
      double* w_W = t.side[arm_side++].w_W;
      for (int c = 0; c < 3; ++c) w_W[c] = w[c];
    }
    if (kind == SideKind::kArm || kind == SideKind::kBase) {
      base_moves = true;
      if (!free_base_) continue;
      const double d[3] = {w[0] - p_base[0], w[1] - p_base[1], w[2] - p_base[2]};
      const double dxn[3] = {d[1] * n[2] - d[2] * n[1], d[2] * n[0] - d[0] * n[2], d[0] * n[1] - d[1] * n[0]};
      for (int c = 0; c < 3; ++c) {
        g_base[c] += sign * n[c];
        g_base[3 + c] += sign * dxn[c];
      }
    } else if (kind == SideKind::kTarget) {
      // t_k = s_k T moves the target: its rate at the witness point along n
      // (softmin_rows.h's order, which the device rows repeat).
      const TargetState& ts = S.target[k];
      row_T += sign * weight * collision::softmin_target_rate(n, w, ts.p_W.data(), ts.v_W.data(), ts.w_W.data()) *
               s_via_[k];
    }
  }
  // Rigid motion of the whole robot: dp = dp_base + dtheta x (p - p_base).
  double wg[6];
  t.base_cols = 0;
  t.wg = nullptr;  // wg lives only for this term
  t.D_base = nullptr;
  if (free_base_ && base_moves) {
    for (int c = 0; c < 6; ++c) wg[c] = weight * g_base[c];
    t.wg = wg;
    t.D_base = &S.D_chain[static_cast<size_t>(k) * 6 * chain_ld_];
    t.base_cols = S.base_cols[k];
  }
  add_chain_term(t, S.acc.data());
}

void TrajectoryProblem::write_chained_row(double* row) {
  Scratch& S = *scratch_;
  write_spline_columns(S.acc.data(), row);
  std::fill(S.acc.data(), S.acc.data() + chain_ld_, 0.0);
}

// A collision row's spline columns (joint-major, as SLSQP sees them) from the
// chaining layout's (i-major, collision_chain.h).
void TrajectoryProblem::write_spline_columns(const double* acc, double* row) const {
  for (int j = 0; j < nj_; ++j) {
    for (int i = 2; i < np_; ++i) row[spline_col(j, i)] = acc[chain_col(j, i)];
  }
}

// The soft-min rows as the evaluator computed them (softmin_rows.h): the
// value from m and sum as collision_rows forms it, the T column and the
// spline columns as they are.
void TrajectoryProblem::collision_rows_from_device(Evaluation& out) {
  Scratch& S = *scratch_;
  const auto t0 = Clock::now();
  const int n_rows = static_cast<int>(pair_of_row_.size());
  const int row_len = collision::softmin_row_stride(np_, njp_);
  const double* R = S.device_rows.data.data();
  const int row0 = 2 * nj_ * nc_;
  const double margin = sc_.safety_margin, beta = options_.softmin_beta;
  double dmin = R[static_cast<size_t>(n_rows) * row_len];  // via 0
  for (int c = 0; c < n_rows; ++c) {
    const double* h = R + static_cast<size_t>(c) * row_len;
    const double m = h[0], sum = h[1];
    const int r = row0 + c;
    dmin = std::min(dmin, m);
    out.ineq[r] = softmin_row_value(margin + margin_raise_[pair_of_row_[c]], m, sum, beta);
    double* row = &out.ineq_jac[static_cast<size_t>(r) * n_x_];
    row[nz_] = h[2];
    timers_.distance_gradients += static_cast<long long>(h[3]);
    write_spline_columns(h + collision::kSoftminRowHead, row);
  }
  min_distance_ = dmin;
  timers_.collision_s += seconds_since(t0);
}

void TrajectoryProblem::base_sensitivity(int k, Matrix6Xd& D) const {
  if (k < 0 || k >= nv_) throw std::out_of_range("TrajectoryProblem::base_sensitivity: via " + std::to_string(k));
  const Scratch& S = *scratch_;
  D.resize(6, nz_);
  const double* Dk = &S.D_chain[static_cast<size_t>(k) * 6 * chain_ld_];
  for (int j = 0; j < nj_; ++j) {
    for (int i = 2; i < np_; ++i) {
      for (int c = 0; c < 6; ++c) D(c, spline_col(j, i)) = Dk[c * chain_ld_ + chain_col(j, i)];
    }
  }
}

void TrajectoryProblem::evaluate_terminal(const double* x, bool with_gradient, Evaluation& out) {
  Scratch& S = *scratch_;
  const double T = x[nz_];
  const int k = nv_ - 1;
  const RobotData& data = S.data[k];
  const Eigen::Isometry3d X_WE = sc_.robot.frame_pose(sc_.gripper_frame, data);
  const int body_E = sc_.robot.frames()[sc_.gripper_frame].body;
  const Eigen::Vector3d p_E = X_WE.translation();
  sc_.robot.point_jacobian(body_E, p_E, data, S.J);
  Eigen::VectorXd& qd = S.qd;
  qd = qs_[k] / T;
  const Eigen::Vector3d p_base = base_[k].p_W;
  const Eigen::Matrix3d R_base = base_[k].q_WBase.toRotationMatrix();
  const Eigen::Vector3d r_E = p_E - p_base;

  Eigen::Vector3d v_E = S.J.topRows<3>() * qd;
  Vector6d nu_local = Vector6d::Zero();
  if (free_base_) {
    nu_local = sc_.robot.base_twist_local_derivatives(q_[k], qd, S.data_term, S.d_dq, S.d_dqdot);
    const Eigen::Vector3d v_b = R_base * nu_local.head<3>(), w_b = R_base * nu_local.tail<3>();
    v_E += v_b + w_b.cross(r_E);
  }

  TargetState ts;
  target_->state_at(T, ts);
  const Eigen::Vector3d p_G = ts.X_WG.translation();
  const Eigen::Matrix3d M = X_WE.rotation() * ts.X_WG.rotation().transpose();
  // Orientation rows by grasp form: sin(angle) * axis of M (full pose); z_E x z_G,
  // sin of the angle between the approach axes (approach axis); none (position).
  const Eigen::Vector3d z_E = X_WE.rotation().col(2), z_G = ts.X_WG.rotation().col(2);
  const Eigen::Vector3d e_R = sc_.grasp.form == GraspForm::kFullPose       ? half_vee_antisym(M)
                              : sc_.grasp.form == GraspForm::kApproachAxis ? Eigen::Vector3d(z_E.cross(z_G))
                                                                            : Eigen::Vector3d::Zero();
  S.z_E = z_E;
  S.z_G = z_G;
  const Eigen::Vector3d e_p = p_E - p_G, e_v = v_E - ts.v_WG;
  for (int i = 0; i < 3; ++i) {
    S.e[i] = e_p[i];
    S.e[3 + i] = e_R[i];
    S.e[6 + i] = e_v[i];
  }
  terminal_position_ = e_p.norm();
  terminal_velocity_ = e_v.norm();
  terminal_angle_ = sc_.grasp.form == GraspForm::kFullPose
                       ? std::atan2(e_R.norm(), 0.5 * (M.trace() - 1.0))  // in [0, pi], no division
                       : grasp_angle_error(sc_.grasp.form, X_WE.rotation(), ts.X_WG.rotation());
  if (with_gradient) terminal_jacobian(T, ts, M, v_E, r_E, nu_local);
  write_terminal_rows(with_gradient, out);
}

void TrajectoryProblem::write_terminal_rows(bool with_gradient, Evaluation& out) const {
  const Scratch& S = *scratch_;
  if (options_.terminal == TerminalForm::kEquality) {
    std::copy(S.e, S.e + 9, out.eq.begin());
    if (with_gradient) std::copy(S.e_jac.begin(), S.e_jac.end(), out.eq_jac.begin());
    return;
  }
  const int r0 = n_ineq_ - 3;
  for (int g = 0; g < 3; ++g) {
    const double inv2 = 1.0 / (terminal_scale_[g] * terminal_scale_[g]);  // scales > 0 (checked)
    double sq = 0;
    for (int c = 0; c < 3; ++c) sq += S.e[3 * g + c] * S.e[3 * g + c];
    out.ineq[r0 + g] = sq * inv2 - 1.0;
    if (!with_gradient) continue;
    double* row = &out.ineq_jac[static_cast<size_t>(r0 + g) * n_x_];
    for (int i = 0; i < n_x_; ++i) {
      double d = 0;
      for (int c = 0; c < 3; ++c) d += S.e[3 * g + c] * S.e_jac[static_cast<size_t>(3 * g + c) * n_x_ + i];
      row[i] = 2.0 * d * inv2;
    }
  }
}

void TrajectoryProblem::terminal_jacobian(double T, const TargetState& ts, const Eigen::Matrix3d& M,
                                          const Eigen::Vector3d& v_E, const Eigen::Vector3d& r_E,
                                          const Vector6d& nu_local) {
  Scratch& S = *scratch_;
  const int k = nv_ - 1;
  const RobotData& data = S.data[k];
  const Eigen::Matrix3d R_base = base_[k].q_WBase.toRotationMatrix();
  const Eigen::VectorXd& qd = S.qd;

  // Orientation rows: de = L_E w_E + L_G w_G for angular perturbations of the
  // gripper (dM = [w_E] M) and the grasp frame (dM = -M [w_G]); linear in w,
  // so the columns are exact.
  Eigen::Matrix3d L_E, L_G;
  if (sc_.grasp.form == GraspForm::kFullPose) {
    for (int c = 0; c < 3; ++c) {
      const Eigen::Matrix3d W = skew(Eigen::Vector3d::Unit(c));
      L_E.col(c) = half_vee_antisym(W * M);
      L_G.col(c) = half_vee_antisym(-M * W);
    }
  } else if (sc_.grasp.form == GraspForm::kApproachAxis) {
    // e = z_E x z_G with dz_E = w_E x z_E, dz_G = w_G x z_G.
    L_E = skew(S.z_G) * skew(S.z_E);
    L_G = -skew(S.z_E) * skew(S.z_G);
  } else {
    L_E.setZero();
    L_G.setZero();
  }

  // Velocity rows: derivatives of v_E with respect to q and qdot.
  Matrix3Xd& Dq = S.Dq;
  Matrix3Xd& Dqd = S.Dqd;
  Dq.setZero();
  Dqd = S.J.topRows<3>();
  const auto& joints = sc_.robot.joints();
  for (int i = 0; i < nj_; ++i) {
    // d(J_v qdot)/dq_i for a tree of revolute/prismatic joints: joint i turning
    // rotates J_vj (i supports j), or moves the point that joint j's column
    // measures (j supports i): z_j x J_vi.
    for (int j = 0; j < nj_; ++j) {
      if (qd[j] == 0.0) continue;
      const Eigen::Vector3d Jvj = S.J.block<3, 1>(0, j), Jvi = S.J.block<3, 1>(0, i);
      if (S.supports[i][j]) {
        if (joints[i].type == JointType::kRevolute) Dq.col(i) += qd[j] * data.axis_W.col(i).cross(Jvj);
      } else if (S.supports[j][i]) {
        if (joints[j].type == JointType::kRevolute) Dq.col(i) += qd[j] * data.axis_W.col(j).cross(Jvi);
      }
    }
  }
  if (free_base_) {
    const Eigen::Vector3d w_b = R_base * nu_local.tail<3>();
    for (int i = 0; i < nj_; ++i) {
      Dq.col(i) += R_base * S.d_dq.block<3, 1>(0, i) + (R_base * S.d_dq.block<3, 1>(3, i)).cross(r_E) +
                   w_b.cross(S.J.block<3, 1>(0, i));
      Dqd.col(i) += R_base * S.d_dqdot.block<3, 1>(0, i) + (R_base * S.d_dqdot.block<3, 1>(3, i)).cross(r_E);
    }
  }

  std::fill(S.e_jac.begin(), S.e_jac.end(), 0.0);
  auto jac = [&](int row, int col) -> double& { return S.e_jac[static_cast<size_t>(row) * n_x_ + col]; };
  for (int j = 0; j < nj_; ++j) {
    const Eigen::Vector3d Jv = S.J.block<3, 1>(0, j), Jw = S.J.block<3, 1>(3, j);
    const Eigen::Vector3d dR = L_E * Jw;
    for (int i = 2; i < np_; ++i) {
      const int z = spline_col(j, i);
      const double Nq = N_[k * np_ + i], Nd = dN_[k * np_ + i] / T;
      for (int c = 0; c < 3; ++c) {
        jac(c, z) += Jv[c] * Nq;
        jac(3 + c, z) += dR[c] * Nq;
        jac(6 + c, z) += Dq(c, j) * Nq + Dqd(c, j) * Nd;
      }
    }
  }
  if (free_base_) {
    // Whole robot moved rigidly by (dp_base, dtheta): p_E moves by
    // dp + dtheta x r_E, the gripper turns by dtheta, v_E turns by dtheta.
    const Eigen::Matrix3d Dth_p = -skew(r_E), Dth_v = -skew(v_E);
    for (int z = 0; z < nz_; ++z) {
      const Eigen::Vector3d dp = S.D_base_T.block<3, 1>(0, z), dth = S.D_base_T.block<3, 1>(3, z);
      const Eigen::Vector3d gp = dp + Dth_p * dth, gR = L_E * dth, gv = Dth_v * dth;
      for (int c = 0; c < 3; ++c) {
        jac(c, z) += gp[c];
        jac(3 + c, z) += gR[c];
        jac(6 + c, z) += gv[c];
      }
    }
  }
  // T: the grasp frame moves (v_G, w), its velocity changes (a_G), and
  // qdot = q'/T scales.
  const Eigen::Vector3d gT_p = -ts.v_WG, gT_R = L_G * ts.w_W, gT_v = -ts.a_WG - Dqd * qd / T;
  for (int c = 0; c < 3; ++c) {
    jac(c, nz_) = gT_p[c];
    jac(3 + c, nz_) = gT_R[c];
    jac(6 + c, nz_) = gT_v[c];
  }
}

}  // namespace trajlut::planner
