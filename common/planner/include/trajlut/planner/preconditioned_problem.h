#pragma once
// A TrajectoryProblem seen through the linear change of variables x = M y
// that makes SLSQP's first quasi-Newton matrix fit the problem.
//
// NLopt's SLSQP starts every run with the identity as its Hessian estimate
// and takes no other (no warm start), so each run spends its iterations
// learning the curvature, also from a seed next to the optimum.  The cost's
// Hessian in the control points is known exactly: 2 w_acc T^-3 blockdiag_j(G)
// with G the Gram matrix of the basis' second derivatives (trajectory_problem.h),
// whose condition number grows fast with the number of control points.  With
// M = blockdiag_j(c L^-T), L L^T = G (the free control points' block) and
// c = det(L)^(1/n_ctrl), the cost's Hessian in y is a multiple of the identity:
// its shape is right from the first iteration, its size (T, the weight, the
// constraints' curvature) is left for the updates to learn.  T is not mapped.
// So cold and seeded capture cells take far fewer SLSQP iterations (catch,
// whose Hessian is better conditioned, about the same); figures in
// docs/performance.md, trajlut-bench-planner cells (--plain runs in x).
//
// In y the control points' bounds are not boxes: they become linear rows
// (+-(M y)_k - bound <= 0, appended after the problem's own inequality rows,
// tolerance 0), and the mapped variables are unbounded.  A run ends within
// SLSQP's accuracy of those rows, so its x is clamped into the bounds
// (to_x_within_bounds) before the caller evaluates it.
#include <string>
#include <vector>

#include <Eigen/Core>

#include "trajlut/planner/smooth_problem.h"
#include "trajlut/planner/trajectory_problem.h"

namespace trajlut::planner {

class PreconditionedProblem final : public SmoothProblem {
 public:
  // Throws std::runtime_error if the Gram is not positive definite (cannot
  // happen for a cubic B-spline basis with its first two points fixed).
  explicit PreconditionedProblem(TrajectoryProblem& inner);

  int n_x() const override { return inner_.n_x(); }
  int n_ineq() const override { return inner_.n_ineq() + static_cast<int>(bound_rows_.size()); }
  int n_eq() const override { return inner_.n_eq(); }
  const std::vector<double>& lower_bounds() const override { return lb_; }
  const std::vector<double>& upper_bounds() const override { return ub_; }
  const std::vector<double>& ineq_tolerance() const override { return ineq_tol_; }
  const std::vector<double>& eq_tolerance() const override { return inner_.eq_tolerance(); }
  std::string ineq_name(int i) const override;
  std::string eq_name(int i) const override { return inner_.eq_name(i); }
  void evaluate(const double* y, bool with_gradient, Evaluation& out) override;

  std::vector<double> to_y(const std::vector<double>& x) const;
  // x = M y, clamped into the problem's bounds.
  std::vector<double> to_x_within_bounds(const std::vector<double>& y) const;
  // The control-point block of M (n_ctrl x n_ctrl, the same for every joint).
  const Eigen::MatrixXd& block() const { return A_; }

 private:
  struct BoundRow {
    int k;     // the mapped variable
    int sign;  // +1: x_k - ub_k <= 0, -1: lb_k - x_k <= 0
  };
  void map(const double* in, double* out, const Eigen::MatrixXd& B) const;
  void to_y_row(double* row) const;  // row <- row M (a gradient of x as one of y)

  TrajectoryProblem& inner_;
  int nj_, nc_;
  Eigen::MatrixXd A_, A_inv_;
  std::vector<BoundRow> bound_rows_;
  std::vector<double> lb_, ub_, ineq_tol_, x_;
  mutable std::vector<double> row_scratch_;
};

}  // namespace trajlut::planner
