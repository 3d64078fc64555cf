#pragma once
// One table cell as a smooth nonlinear program (docs/planner.md).
//
// Decision vector x = [P (n_joints * n_ctrl, joint-major), T]:
//   q_j(s) = sum_i N_i(s) P_{j,i},  s = t / T in [0, 1],  P_{j,0} = P_{j,1} = q0_j
//   (so q(0) = q0 and qdot(0) = 0), x holds P_{j,2..n_ctrl+1}.
//   qdot = q'(s) / T, qddot = q''(s) / T^2.
//
// Cost  w_acc * T^-3 * sum_j P_j^T G P_j   (= integral |qddot|^2 dt, exact: G is
//       the Gram matrix of the basis' second derivatives)
//     + w_att * |log(q_WBase(T) q_WBase(0)^-1)|^2   (free-floating base only).
//
// Bounds  joint position limits on every free control point (convex hull of
//         a B-spline: conservative and exact, no constraint rows needed);
//         T in [T_min, T_max].
// Inequalities g(x) <= 0:
//   velocity: |c_i (P_{j,i+1} - P_{j,i})| / vmax_j - T <= 0 for the derivative
//     spline's control points (again the convex hull: qdot within limits on
//     all of [0, T], not only at via points); 2 * n_joints * n_ctrl rows.
//   collision at via points s_k = k / (n_via - 1), k >= 1 (k = 0 is q0 and
//     the target's initial pose: no variable moves it; the re-check covers
//     it): margin - d <= 0, one row per (pair, via point) or one row per pair
//     with a soft-min over its via points (CollisionLayout).  Pairs exempt
//     after a fraction of T (gripper vs handle) are not enforced there.
// Terminal conditions at s = 1 on the errors
//   e_p = p_gripper - p_grasp (3), e_R = 1/2 vee(M - M^T) with
//   M = R_gripper R_grasp^T (= sin(angle) * axis, 3), e_v = v_gripper - v_grasp (3),
//   as equalities or as norm inequalities (TerminalForm), the latter after
//   the collision rows.
//
// The base of a free-floating robot follows from zero momentum.  The base
// twist is linear in qdot, so the base path as a function of s does not
// depend on T: it is integrated in s (H3's integrate_base_with_sensitivity),
// and d(base)/dT = 0 exactly.
//
// Gradients are exact for the discretised problem (the base twist's
// derivatives are analytic: RobotModel::base_twist_local_derivatives).  A
// collision row's gradient is n . (v_B - v_A) of the witness points as
// material points of their bodies, chained through the link point
// Jacobians, the base pose sensitivity and (for the target) t_k = s_k T.
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "trajlut/common/scenario.h"
#include "trajlut/common/target.h"
#include "trajlut/gpu_collision/batch.h"
#include "trajlut/planner/bspline.h"
#include "trajlut/planner/collision_chain.h"
#include "trajlut/planner/smooth_problem.h"

namespace trajlut::planner {

enum class CollisionLayout {
  kPerViaPoint,     // one row per enforced (pair, via point)
  kSoftMinPerPair,  // one row per pair: margin - softmin_k d_k (a lower bound of min_k d_k)
};

// How the terminal conditions enter the NLP.
enum class TerminalForm {
  // Nine equalities e = 0 (NLopt tolerance tol / sqrt(3) per component):
  // drives the errors to zero, so a cell where only |e| <= tol is reachable
  // (e.g. a velocity the arm cannot match exactly) ends infeasible.
  kEquality,
  // Three inequalities |e|^2 / tol^2 - 1 <= 0 (position, orientation with
  // tol -> sin(tol), velocity): exactly the scenario's "within tolerance".
  // On spread capture cells it converged in fewer cells than the equality
  // form, and slower: SLSQP ends on the tolerance boundary, slightly outside
  // (docs/decisions.md).
  // Not the default; kept for
  // scenarios whose exact match is unreachable but |e| <= tol is not.
  kNormInequality,
};

struct ProblemOptions {
  CollisionLayout layout = CollisionLayout::kSoftMinPerPair;
  TerminalForm terminal = TerminalForm::kEquality;
  // Soft-min sharpness beta [1/m]: softmin = -1/beta log sum_k exp(-beta d_k)
  // lies in [min d - log(K)/beta, min d], so the row is conservative by at most
  // log(K)/beta (5 mm at K = 40, beta = 750).
  double softmin_beta = 750.0;
  int base_substeps = 1;  // RK4 steps per via interval for the free-floating base
  // The collision call is begun as soon as the poses are known and finished
  // after the CPU work that does not need its results (base sensitivity
  // layout, cost, velocity and terminal rows, the joints' lanes), so a GPU
  // computes while the CPU works.  false: finished right after it is begun
  // (the call's whole latency in the wait; same results, bit for bit: the
  // reference of PlannerOverlap.* and the comparison of trajlut-bench-planner eval).
  bool overlap_collision = true;
  // Gradient evaluations hand the soft-min rows to the evaluator when it
  // computes them (the CUDA backend in double: BatchEvaluator::
  // supports_softmin_rows, softmin_rows.h) and the problem has a fixed base
  // (the device rows leave out a free base's sensitivity): the rows then
  // cross PCIe instead of every pair's full result, and the CPU does not
  // chain them.  Same bits as the CPU rows.  false: the CPU always chains.
  bool softmin_rows_on_device = true;
};

// Time spent inside evaluate(), by kind (accumulated until reset).
struct ProblemTimers {
  double collision_s = 0;   // the batch call (begin_evaluate + finish) + lanes, rows and chaining
  double gpu_wait_s = 0;    // part of collision_s blocked in a CUDA finish() (the call's time not hidden)
  double batch_s = 0;       // part of collision_s in begin_evaluate + finish, any backend (the rest: rows, chaining)
  double overlap_s = 0;     // CPU work between begin_evaluate and finish (in dynamics_s and collision_s):
                            // the window in which a GPU computes the call (0 without overlap_collision)
  double dynamics_s = 0;    // spline, base integration, FK, target, cost, velocity and terminal terms
  long long distance_gradients = 0;  // (pair, via point) distance gradients chained into rows
  void reset() { *this = ProblemTimers{}; }
};

class TrajectoryProblem final : public SmoothProblem {
 public:
  // scenario, collision and evaluator must outlive the problem.  Call
  // set_target() before evaluate().
  TrajectoryProblem(const Scenario& scenario, const ScenarioCollision& collision,
                    collision::BatchEvaluator& evaluator, const ProblemOptions& options);
  ~TrajectoryProblem() override;

  // The target's motion for the current cell (must cover [0, T_max]).
  void set_target(const TargetTrajectory* target) { target_ = target; }

  int n_x() const override { return n_x_; }
  int n_ineq() const override { return n_ineq_; }
  int n_eq() const override { return n_eq_; }
  const std::vector<double>& lower_bounds() const override { return lb_; }
  const std::vector<double>& upper_bounds() const override { return ub_; }
  const std::vector<double>& ineq_tolerance() const override { return ineq_tol_; }
  const std::vector<double>& eq_tolerance() const override { return eq_tol_; }
  std::string ineq_name(int i) const override;
  std::string eq_name(int i) const override;
  void evaluate(const double* x, bool with_gradient, Evaluation& out) override;

  // Layout helpers.
  int n_joints() const { return nj_; }
  int n_ctrl() const { return nc_; }
  int n_via() const { return nv_; }
  const CubicBSplineBasis& basis() const { return basis_; }
  const std::vector<double>& s_via() const { return s_via_; }
  int n_velocity_rows() const { return 2 * nj_ * nc_; }
  int n_terminal_rows() const { return options_.terminal == TerminalForm::kEquality ? 0 : 3; }
  int n_collision_rows() const { return n_ineq_ - n_velocity_rows() - n_terminal_rows(); }
  const ProblemOptions& options() const { return options_; }
  // Gradient evaluations take their soft-min rows from the evaluator
  // (ProblemOptions::softmin_rows_on_device and what it needs).
  bool rows_on_device() const { return device_rows_; }
  // The collision evaluator (benchmarks read a CUDA evaluator's call profile).
  collision::BatchEvaluator& evaluator() const { return evaluator_; }

  // Results of the last evaluate(), for result assembly.
  const std::vector<Eigen::VectorXd>& q_via() const { return q_; }
  const std::vector<BasePose>& base_via() const { return base_; }
  // Sensitivity of the base pose at via k to the spline variables (6 x nz, T
  // does not move the base), rows [dp_W; dtheta_W] (dtheta a world-frame
  // rotation), of the last evaluate() with gradient on a free-floating base.
  // For tests.
  void base_sensitivity(int k, Matrix6Xd& D) const;
  // Clearance each pair must keep beyond the safety margin at the via points
  // (one value per collision pair, >= 0; all zero after construction).
  // CellSolver raises a pair's where the trajectory between via points comes
  // closer than the margin, so the via points keep it away there.
  void set_margin_raise(const std::vector<double>& raise);
  const std::vector<double>& margin_raise() const { return margin_raise_; }
  // Smallest signed distance over enforced (pair, via point), k = 0 included.
  double min_enforced_distance() const { return min_distance_; }
  // Terminal errors of the last evaluate(): |dp| [m], angle [rad], |dv| [m/s].
  double terminal_position_error() const { return terminal_position_; }
  double terminal_angle_error() const { return terminal_angle_; }
  double terminal_velocity_error() const { return terminal_velocity_; }

  ProblemTimers& timers() { return timers_; }

  // Spline control points of joint j (n_ctrl + 2 values) from x.
  void control_points(const double* x, int j, double* P) const;

 private:
  struct Scratch;
  // The constructor's steps, in its order (each reads what the earlier set).
  void set_bounds();
  void set_via_basis();       // s_via_, N_, dN_
  void set_collision_rows();  // row maps, n_ineq_, n_eq_
  void set_tolerances();
  void size_scratch();
  void set_chain_layout();    // joint ancestry, lane masks, pair sides, basis support
  void set_joint_path();      // the base integration's callbacks
  void set_device_rows();     // registers the soft-min rows with the evaluator when it computes them
  // The parts of evaluate(), in the order it runs them (see overlap_collision).
  void base_chain_layout();
  void evaluate_cost_and_velocity(double T, bool with_gradient, Evaluation& out);
  void chain_lanes();
  void finish_collision(bool with_gradient);
  void collision_rows(bool with_gradient, Evaluation& out);
  // The rows of collision_rows by layout; each takes the smallest distance so
  // far and returns it lowered by the distances its rows enforce.
  double per_via_rows(bool with_gradient, double dmin, Evaluation& out);
  double softmin_rows(bool with_gradient, double dmin, Evaluation& out);
  // Per via k in [1, k_end) the soft-min's terms exp(-beta (d_k - m)) into
  // Scratch::soft_e (k_min: the minimum m's via), and their sum.
  double softmin_weights(const double* d, int k_min, int k_end, double m);
  // Sets the chaining term up for pair p: its sides on arm bodies (the
  // per-term fields follow in add_distance_gradient).
  void start_pair(int p);
  // Adds weight * d(distance)/dx of pair p at via k (after start_pair(p)):
  // the spline columns to Scratch::acc (i-major, collision_chain.h), the T
  // column to row_T.  d(distance) = n . (dp_B - dp_A) for witness points
  // moving with their bodies: through the joints that move each body and the
  // spline basis (only the <= 4 functions nonzero at s_k), the rigid motion of
  // the whole robot with the base, and for the target t_k = s_k T.
  void add_distance_gradient(int k, int p, double weight, double& row_T);
  // A row's spline columns from Scratch::acc (which then starts over at +0).
  void write_chained_row(double* row);
  void collision_rows_from_device(Evaluation& out);
  void write_spline_columns(const double* acc, double* row) const;
  void target_lanes();
  void evaluate_terminal(const double* x, bool with_gradient, Evaluation& out);
  void terminal_jacobian(double T, const TargetState& ts, const Eigen::Matrix3d& M, const Eigen::Vector3d& v_E,
                         const Eigen::Vector3d& r_E, const Vector6d& nu_local);
  void write_terminal_rows(bool with_gradient, Evaluation& out) const;

  const Scenario& sc_;
  const ScenarioCollision& col_;
  collision::BatchEvaluator& evaluator_;
  ProblemOptions options_;
  const TargetTrajectory* target_ = nullptr;
  CubicBSplineBasis basis_;
  int nj_, nc_, np_, nv_, nz_, n_x_, n_ineq_, n_eq_;
  bool free_base_;
  std::vector<double> lb_, ub_, ineq_tol_, eq_tol_;
  std::vector<double> s_via_;
  // Basis rows at the via points: N_[k * np + i], and first derivatives.
  std::vector<double> N_, dN_;
  // Per via point: the free control points' basis functions nonzero there are i in [lo, hi).
  std::vector<int> basis_lo_, basis_hi_;
  // Collision rows: per-via layout maps (k, pair) -> row; soft-min maps pair -> row.
  std::vector<int> row_of_;          // per-via layout: nv * n_pairs, -1 when not enforced
  std::vector<int> pair_of_row_, via_of_row_;  // per collision row (via = -1 for soft-min)
  // Soft-min row c covers via points k in [1, via_end_[c]) (enforcement ends at a fraction of T).
  std::vector<int> via_end_;
  // Chaining kernel (collision_chain.h): joints padded to its lanes, the i-major
  // row length n_ctrl * njp, and lane masks: revolute joints; per arm body the
  // joints that move it.
  int njp_, chain_ld_;
  bool device_rows_ = false;  // gradient evaluations' soft-min rows computed by the evaluator
  int device_rows_id_ = 0;    // the evaluator's id of this problem's rows
  // Column of free control point i (>= 2) of joint j: in a row of n_x (joint-major, as
  // SLSQP sees it) and in the chaining kernel's layout (i-major, collision_chain.h).
  int spline_col(int j, int i) const { return j * nc_ + i - 2; }
  int chain_col(int j, int i) const { return (i - 2) * njp_ + j; }
  LaneArray<long long> revolute_lanes_;  // njp
  LaneArray<long long> moves_lanes_;     // n_bodies * njp
  // Per pair and side (A, B): what carries the geometry, and its body.
  enum class SideKind : char { kArm, kBase, kTarget, kStatic };
  std::vector<SideKind> pair_side_kind_;   // 2 * n_pairs
  std::vector<int> pair_side_body_;
  // Per-evaluation results.
  std::vector<Eigen::VectorXd> q_, qs_;  // q and q' = dq/ds at the via points
  std::vector<BasePose> base_;
  std::vector<Eigen::MatrixXd> dbase_;   // 7 x nz per via point (free-floating base, with gradient only)
  double min_distance_ = 0;
  std::vector<double> margin_raise_;  // per pair, added to the safety margin
  double terminal_scale_[3] = {1, 1, 1};  // position, sin(orientation), velocity tolerances
  double terminal_position_ = 0, terminal_angle_ = 0, terminal_velocity_ = 0;
  std::unique_ptr<Scratch> scratch_;
  ProblemTimers timers_;
};

}  // namespace trajlut::planner
