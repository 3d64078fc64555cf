#include "trajlut/planner/bspline.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace trajlut::planner {

CubicBSplineBasis::CubicBSplineBasis(int n_points) : n_points_(n_points) {
  if (n_points < 4) {
    throw std::invalid_argument("CubicBSplineBasis: need at least 4 control points, got " +
                                std::to_string(n_points));
  }
  const int m = n_segments();
  knots_.resize(n_points + 4);
  for (int i = 0; i < n_points + 4; ++i) {
    const int k = std::clamp(i - 3, 0, m);
    knots_[i] = static_cast<double>(k) / m;
  }
  velocity_factor_.resize(n_points - 1);
  for (int i = 0; i < n_points - 1; ++i) {
    velocity_factor_[i] = 3.0 / (knots_[i + 4] - knots_[i + 1]);  // > 0: spans of a clamped knot vector
  }
  // Gram matrix of second derivatives: Simpson per segment (exact for the
  // quadratic product of two linear pieces).
  gram_.assign(static_cast<size_t>(n_points) * n_points, 0.0);
  std::vector<double> N(n_points), dN(n_points), a(n_points), b(n_points), c(n_points);
  for (int seg = 0; seg < m; ++seg) {
    const double s0 = static_cast<double>(seg) / m, s1 = static_cast<double>(seg + 1) / m;
    const double h = s1 - s0;
    // Evaluate just inside the span so the span's own polynomial is used at
    // its ends (q'' is continuous at simple knots anyway).
    const double eps = 1e-14;
    evaluate(s0 + eps, N.data(), dN.data(), a.data());
    evaluate(0.5 * (s0 + s1), N.data(), dN.data(), b.data());
    evaluate(s1 - eps, N.data(), dN.data(), c.data());
    for (int i = 0; i < n_points; ++i) {
      for (int j = 0; j < n_points; ++j) {
        gram_[i * n_points + j] += h / 6.0 * (a[i] * a[j] + 4.0 * b[i] * b[j] + c[i] * c[j]);
      }
    }
  }
}

void CubicBSplineBasis::evaluate(double s, double* N, double* dN, double* ddN) const {
  const int n = n_points_;
  const int m = n_segments();
  s = std::clamp(s, 0.0, 1.0);
  // Span index: knots_[span] <= s < knots_[span + 1], with s = 1 in the last span.
  const int span = 3 + std::min(static_cast<int>(s * m), m - 1);
  const std::vector<double>& u = knots_;
  // Triangular table of non-zero basis functions of degree 0..3 on this span
  // (The NURBS Book, A2.2): B[d][r] is N_{span-d+r, d}(s).
  double B[4][4] = {};
  B[0][0] = 1.0;
  for (int d = 1; d <= 3; ++d) {
    for (int r = 0; r <= d; ++r) {
      const int i = span - d + r;
      double v = 0.0;
      if (r > 0) {  // N_{i,d-1} term, i.e. B[d-1][r-1]
        const double den = u[i + d] - u[i];
        if (den > 0) v += (s - u[i]) / den * B[d - 1][r - 1];
      }
      if (r < d) {  // N_{i+1,d-1} term, i.e. B[d-1][r]
        const double den = u[i + d + 1] - u[i + 1];
        if (den > 0) v += (u[i + d + 1] - s) / den * B[d - 1][r];
      }
      B[d][r] = v;
    }
  }
  std::fill(N, N + n, 0.0);
  std::fill(dN, dN + n, 0.0);
  std::fill(ddN, ddN + n, 0.0);
  // Derivative of a degree-d basis function from degree d-1 ones:
  // N'_{i,d} = d/(u_{i+d}-u_i) N_{i,d-1} - d/(u_{i+d+1}-u_{i+1}) N_{i+1,d-1}.
  auto lower = [&](int d, int i) {  // N_{i,d}(s) from the table (zero outside it)
    const int r = i - (span - d);
    return (r >= 0 && r <= d) ? B[d][r] : 0.0;
  };
  auto d_lower = [&](int d, int i) {  // N'_{i,d}(s)
    double v = 0.0;
    const double den0 = u[i + d] - u[i];
    if (den0 > 0) v += d / den0 * lower(d - 1, i);
    const double den1 = u[i + d + 1] - u[i + 1];
    if (den1 > 0) v -= d / den1 * lower(d - 1, i + 1);
    return v;
  };
  for (int r = 0; r <= 3; ++r) {
    const int i = span - 3 + r;
    N[i] = B[3][r];
    dN[i] = d_lower(3, i);
    double v = 0.0;
    const double den0 = u[i + 3] - u[i];
    if (den0 > 0) v += 3.0 / den0 * d_lower(2, i);
    const double den1 = u[i + 4] - u[i + 1];
    if (den1 > 0) v -= 3.0 / den1 * d_lower(2, i + 1);
    ddN[i] = v;
  }
}

}  // namespace trajlut::planner
