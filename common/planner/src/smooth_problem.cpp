#include "trajlut/planner/smooth_problem.h"

#include <algorithm>
#include <cmath>

namespace trajlut::planner {

Evaluation SmoothProblem::make_evaluation() const {
  Evaluation e;
  const size_t n = n_x();
  e.cost_grad.assign(n, 0.0);
  e.ineq.assign(n_ineq(), 0.0);
  e.ineq_jac.assign(n_ineq() * n, 0.0);
  e.eq.assign(n_eq(), 0.0);
  e.eq_jac.assign(n_eq() * n, 0.0);
  return e;
}

void finite_difference_gradients(SmoothProblem& problem, const std::vector<double>& x,
                                 double step, Evaluation& out) {
  const int n = problem.n_x();
  const auto& lb = problem.lower_bounds();
  const auto& ub = problem.upper_bounds();
  Evaluation plus = problem.make_evaluation(), minus = problem.make_evaluation();
  std::vector<double> xp = x, xm = x;
  for (int i = 0; i < n; ++i) {
    const double h = step * std::max(1.0, std::abs(x[i]));
    const double hi = std::min(h, ub[i] - x[i]);
    const double lo = std::min(h, x[i] - lb[i]);
    xp[i] = x[i] + hi;
    xm[i] = x[i] - lo;
    problem.evaluate(xp.data(), false, plus);
    problem.evaluate(xm.data(), false, minus);
    const double span = hi + lo;  // > 0 unless the box is a point (then the gradient is 0)
    const double inv = span > 0 ? 1.0 / span : 0.0;
    out.cost_grad[i] = (plus.cost - minus.cost) * inv;
    for (int r = 0; r < problem.n_ineq(); ++r) {
      out.ineq_jac[r * n + i] = (plus.ineq[r] - minus.ineq[r]) * inv;
    }
    for (int r = 0; r < problem.n_eq(); ++r) {
      out.eq_jac[r * n + i] = (plus.eq[r] - minus.eq[r]) * inv;
    }
    xp[i] = x[i];
    xm[i] = x[i];
  }
}

double max_violation(const SmoothProblem& problem, const std::vector<double>& x,
                     const Evaluation& e) {
  double v = 0.0;
  for (double g : e.ineq) v = std::max(v, g);
  for (double h : e.eq) v = std::max(v, std::abs(h));
  const auto& lb = problem.lower_bounds();
  const auto& ub = problem.upper_bounds();
  for (size_t i = 0; i < x.size(); ++i) v = std::max({v, lb[i] - x[i], x[i] - ub[i]});
  return v;
}

bool is_feasible(const SmoothProblem& problem, const std::vector<double>& x, const Evaluation& e) {
  const auto& ti = problem.ineq_tolerance();
  const auto& te = problem.eq_tolerance();
  for (size_t r = 0; r < e.ineq.size(); ++r) {
    if (!(e.ineq[r] <= ti[r])) return false;  // also rejects NaN
  }
  for (size_t r = 0; r < e.eq.size(); ++r) {
    if (!(std::abs(e.eq[r]) <= te[r])) return false;
  }
  const auto& lb = problem.lower_bounds();
  const auto& ub = problem.upper_bounds();
  for (size_t i = 0; i < x.size(); ++i) {
    if (!(x[i] >= lb[i] && x[i] <= ub[i])) return false;
  }
  return true;
}

}  // namespace trajlut::planner
