#pragma once
// Clamped uniform cubic B-spline basis on normalized time s in [0, 1].
//
// A joint trajectory is q(s) = sum_i N_i(s) P_i with n_points = n_ctrl + 2
// control points.  Clamping makes q(0) = P_0 and q'(0) = 3 (P_1 - P_0) / h,
// so P_0 = P_1 = q0 fixes both q(0) = q0 and qdot(0) = 0; P_2 .. P_{n-1}
// are the free control points ("coefficients" of a CellResult).
//
// Everything the optimizer needs is linear in the control points, so the
// basis is evaluated once per via point and kept as dense rows.
#include <vector>

namespace trajlut::planner {

class CubicBSplineBasis {
 public:
  // n_points >= 4 (a single polynomial segment at least).
  explicit CubicBSplineBasis(int n_points);

  int n_points() const { return n_points_; }
  int n_segments() const { return n_points_ - 3; }
  const std::vector<double>& knots() const { return knots_; }

  // Basis values and their first and second derivatives at s (s is clamped
  // to [0, 1]; s = 1 belongs to the last segment).  Each output has n_points
  // entries.
  void evaluate(double s, double* N, double* dN, double* ddN) const;

  // Exact integral over [0, 1] of N_a''(s) N_b''(s), row-major n_points^2.
  // q'' is piecewise linear, so Simpson's rule per knot span is exact.
  const std::vector<double>& second_derivative_gram() const { return gram_; }

  // Control points of q'(s), a quadratic B-spline: V_i = c_i (P_{i+1} - P_i)
  // with c_i = 3 / (u_{i+4} - u_{i+1}), i = 0 .. n_points - 2.  By the convex
  // hull property q'(s) lies between min V_i and max V_i.
  double velocity_factor(int i) const { return velocity_factor_[i]; }

 private:
  int n_points_;
  std::vector<double> knots_;
  std::vector<double> gram_;
  std::vector<double> velocity_factor_;
};

}  // namespace trajlut::planner
