#include "trajlut/planner/preconditioned_problem.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <Eigen/LU>

namespace trajlut::planner {

PreconditionedProblem::PreconditionedProblem(TrajectoryProblem& inner)
    : inner_(inner), nj_(inner.n_joints()), nc_(inner.n_ctrl()) {
  const std::vector<double>& G = inner.basis().second_derivative_gram();
  const int np = nc_ + 2;  // the first two control points are fixed (q0, qdot(0) = 0)
  Eigen::MatrixXd G_free(nc_, nc_);
  for (int a = 0; a < nc_; ++a)
    for (int b = 0; b < nc_; ++b) G_free(a, b) = G[static_cast<size_t>(a + 2) * np + (b + 2)];
  const Eigen::LLT<Eigen::MatrixXd> llt(G_free);
  if (llt.info() != Eigen::Success) {
    throw std::runtime_error("PreconditionedProblem: the acceleration Gram is not positive definite");
  }
  const Eigen::MatrixXd L = llt.matrixL();
  double log_det = 0;
  for (int i = 0; i < nc_; ++i) log_det += std::log(L(i, i));
  const double c = std::exp(log_det / nc_);  // det(c L^-T) = 1: the shape only
  A_ = c * L.transpose().triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(nc_, nc_));
  A_inv_ = A_.inverse();

  const int n = inner.n_x(), nz = n - 1;
  lb_.assign(n, -HUGE_VAL);  // NLopt's SLSQP leaves infinite bounds out of its subproblem
  ub_.assign(n, HUGE_VAL);
  lb_[nz] = inner.lower_bounds()[nz];
  ub_[nz] = inner.upper_bounds()[nz];
  for (int k = 0; k < nz; ++k) {
    if (std::isfinite(inner.upper_bounds()[k])) bound_rows_.push_back({k, +1});
    if (std::isfinite(inner.lower_bounds()[k])) bound_rows_.push_back({k, -1});
  }
  ineq_tol_ = inner.ineq_tolerance();
  ineq_tol_.resize(ineq_tol_.size() + bound_rows_.size(), 0.0);
  x_.resize(n);
  row_scratch_.resize(nc_);
}

std::string PreconditionedProblem::ineq_name(int i) const {
  if (i < inner_.n_ineq()) return inner_.ineq_name(i);
  const BoundRow& r = bound_rows_.at(static_cast<size_t>(i - inner_.n_ineq()));
  return std::string(r.sign > 0 ? "upper" : "lower") + " bound of control point " + std::to_string(r.k);
}

void PreconditionedProblem::map(const double* in, double* out, const Eigen::MatrixXd& B) const {
  for (int j = 0; j < nj_; ++j) {
    for (int a = 0; a < nc_; ++a) {
      double v = 0;
      for (int b = 0; b < nc_; ++b) v += B(a, b) * in[j * nc_ + b];
      out[j * nc_ + a] = v;
    }
  }
  out[nj_ * nc_] = in[nj_ * nc_];  // T
}

void PreconditionedProblem::to_y_row(double* row) const {
  double* t = row_scratch_.data();
  for (int j = 0; j < nj_; ++j) {
    double* g = row + j * nc_;
    for (int b = 0; b < nc_; ++b) {
      double v = 0;
      for (int a = 0; a < nc_; ++a) v += g[a] * A_(a, b);
      t[b] = v;
    }
    std::copy(t, t + nc_, g);
  }
}

std::vector<double> PreconditionedProblem::to_y(const std::vector<double>& x) const {
  std::vector<double> y(x.size());
  map(x.data(), y.data(), A_inv_);
  return y;
}

std::vector<double> PreconditionedProblem::to_x_within_bounds(const std::vector<double>& y) const {
  std::vector<double> x(y.size());
  map(y.data(), x.data(), A_);
  for (size_t i = 0; i < x.size(); ++i) x[i] = std::clamp(x[i], inner_.lower_bounds()[i], inner_.upper_bounds()[i]);
  return x;
}

void PreconditionedProblem::evaluate(const double* y, bool with_gradient, Evaluation& out) {
  const int n = n_x(), m0 = inner_.n_ineq();
  map(y, x_.data(), A_);
  inner_.evaluate(x_.data(), with_gradient, out);  // rows [0, m0) of out, sized for this problem
  for (size_t r = 0; r < bound_rows_.size(); ++r) {
    const int k = bound_rows_[r].k;
    out.ineq[m0 + r] = bound_rows_[r].sign > 0 ? x_[k] - inner_.upper_bounds()[k] : inner_.lower_bounds()[k] - x_[k];
  }
  if (!with_gradient) return;
  to_y_row(out.cost_grad.data());
  for (int r = 0; r < m0; ++r) to_y_row(out.ineq_jac.data() + static_cast<size_t>(r) * n);
  for (int r = 0; r < inner_.n_eq(); ++r) to_y_row(out.eq_jac.data() + static_cast<size_t>(r) * n);
  for (size_t r = 0; r < bound_rows_.size(); ++r) {
    double* row = out.ineq_jac.data() + (m0 + r) * n;
    std::fill(row, row + n, 0.0);
    const int k = bound_rows_[r].k, j = k / nc_, a = k % nc_;
    for (int b = 0; b < nc_; ++b) row[j * nc_ + b] = bound_rows_[r].sign * A_(a, b);
  }
}

}  // namespace trajlut::planner
