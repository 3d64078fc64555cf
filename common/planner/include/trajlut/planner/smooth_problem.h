#pragma once
// A smooth nonlinear program  min f(x)  s.t.  g(x) <= 0,  h(x) = 0,  lb <= x <= ub,
// the shape NLopt's SLSQP wants, with a finite-difference twin of its
// gradients (Crocoddyl's numdiff idea) for the gradient tests.
#include <string>
#include <vector>

namespace trajlut::planner {

// One evaluation of f, g, h and (when asked) their gradients.  Jacobians are
// row-major m x n_x, NLopt's layout.  Pre-sized by the problem; evaluate()
// only writes into it.
struct Evaluation {
  double cost = 0;
  std::vector<double> cost_grad;  // n_x
  std::vector<double> ineq;       // n_ineq
  std::vector<double> ineq_jac;   // n_ineq * n_x
  std::vector<double> eq;         // n_eq
  std::vector<double> eq_jac;     // n_eq * n_x
};

class SmoothProblem {
 public:
  virtual ~SmoothProblem() = default;
  virtual int n_x() const = 0;
  virtual int n_ineq() const = 0;
  virtual int n_eq() const = 0;
  virtual const std::vector<double>& lower_bounds() const = 0;
  virtual const std::vector<double>& upper_bounds() const = 0;
  // Per-row feasibility tolerances: |h_i| <= eq_tolerance[i], g_i <= ineq_tolerance[i].
  virtual const std::vector<double>& ineq_tolerance() const = 0;
  virtual const std::vector<double>& eq_tolerance() const = 0;
  // Name of constraint row i ("ineq" or "eq" group), for messages and tests.
  virtual std::string ineq_name(int i) const = 0;
  virtual std::string eq_name(int i) const = 0;
  // Fills out (sized by make_evaluation()); gradients only when with_gradient.
  virtual void evaluate(const double* x, bool with_gradient, Evaluation& out) = 0;

  Evaluation make_evaluation() const;
};

// Central differences of every row (cost, g, h) at x with step h_i =
// step * max(1, |x_i|), clipped so x +- h stays inside the bounds where the
// problem's functions are defined (one-sided at a bound).  Fills only the
// gradient fields of out.
void finite_difference_gradients(SmoothProblem& problem, const std::vector<double>& x,
                                 double step, Evaluation& out);

// Worst violation of the constraints (>= 0): max(g_i, |h_i| - 0 ...) measured
// raw, not relative to tolerances, and the bounds.
double max_violation(const SmoothProblem& problem, const std::vector<double>& x,
                     const Evaluation& e);
// True when every constraint is within its tolerance and x is inside its bounds.
bool is_feasible(const SmoothProblem& problem, const std::vector<double>& x, const Evaluation& e);

}  // namespace trajlut::planner
