// Clamped cubic B-spline basis: partition of unity, clamping, derivatives
// against finite differences, and the exact second-derivative Gram matrix.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "trajlut/planner/bspline.h"

namespace trajlut::planner {
namespace {

TEST(BSpline, PartitionOfUnityAndClamping) {
  for (int n = 4; n <= 12; ++n) {
    const CubicBSplineBasis basis(n);
    std::vector<double> N(n), dN(n), ddN(n);
    for (int k = 0; k <= 200; ++k) {
      const double s = k / 200.0;
      basis.evaluate(s, N.data(), dN.data(), ddN.data());
      double sum = 0, dsum = 0, ddsum = 0;
      for (int i = 0; i < n; ++i) {
        EXPECT_GE(N[i], -1e-15);
        sum += N[i];
        dsum += dN[i];
        ddsum += ddN[i];
      }
      // 1e-12: a handful of rounding steps of O(1) numbers, derivatives scaled by n^2.
      EXPECT_NEAR(sum, 1.0, 1e-12);
      EXPECT_NEAR(dsum, 0.0, 1e-10);
      EXPECT_NEAR(ddsum, 0.0, 1e-8);
    }
    basis.evaluate(0.0, N.data(), dN.data(), ddN.data());
    EXPECT_DOUBLE_EQ(N[0], 1.0);
    // q'(0) = c0 (P1 - P0): only the first two basis functions have slope at 0.
    EXPECT_NEAR(dN[0], -basis.velocity_factor(0), 1e-12);
    EXPECT_NEAR(dN[1], basis.velocity_factor(0), 1e-12);
    basis.evaluate(1.0, N.data(), dN.data(), ddN.data());
    EXPECT_DOUBLE_EQ(N[n - 1], 1.0);
  }
}

TEST(BSpline, DerivativesMatchFiniteDifferences) {
  const int n = 8;
  const CubicBSplineBasis basis(n);
  std::vector<double> N(n), dN(n), ddN(n), Np(n), Nm(n), dNp(n), dNm(n), tmp(n);
  const double h = 1e-6;
  for (int k = 1; k < 100; ++k) {
    const double s = k / 100.0 + 0.003;  // off the knots
    basis.evaluate(s, N.data(), dN.data(), ddN.data());
    basis.evaluate(s + h, Np.data(), dNp.data(), tmp.data());
    basis.evaluate(s - h, Nm.data(), dNm.data(), tmp.data());
    for (int i = 0; i < n; ++i) {
      // Central differences: truncation O(h^2 * N''') ~ 1e-12 * 1e3, roundoff 1e-16/h ~ 1e-10.
      EXPECT_NEAR(dN[i], (Np[i] - Nm[i]) / (2 * h), 1e-7);
      EXPECT_NEAR(ddN[i], (dNp[i] - dNm[i]) / (2 * h), 1e-5);
    }
  }
}

TEST(BSpline, VelocityHullBoundsTheDerivative) {
  const int n = 7;
  const CubicBSplineBasis basis(n);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-2, 2);
  std::vector<double> P(n), N(n), dN(n), ddN(n);
  for (int trial = 0; trial < 50; ++trial) {
    for (double& p : P) p = U(rng);
    double vmin = 1e300, vmax = -1e300;
    for (int i = 0; i + 1 < n; ++i) {
      const double v = basis.velocity_factor(i) * (P[i + 1] - P[i]);
      vmin = std::min(vmin, v);
      vmax = std::max(vmax, v);
    }
    for (int k = 0; k <= 300; ++k) {
      basis.evaluate(k / 300.0, N.data(), dN.data(), ddN.data());
      double d = 0;
      for (int i = 0; i < n; ++i) d += dN[i] * P[i];
      EXPECT_LE(d, vmax + 1e-12);
      EXPECT_GE(d, vmin - 1e-12);
    }
  }
}

TEST(BSpline, GramMatrixIsTheExactIntegral) {
  const int n = 9;
  const CubicBSplineBasis basis(n);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-1, 1);
  std::vector<double> P(n), N(n), dN(n), ddN(n);
  for (double& p : P) p = U(rng);
  double quad = 0;
  const auto& G = basis.second_derivative_gram();
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b) quad += P[a] * G[a * n + b] * P[b];
  // Midpoint rule with 200000 points: error ~ h^2/24 * max|(q''^2)''| ~ 1e-9 relative.
  const int M = 200000;
  double integral = 0;
  for (int k = 0; k < M; ++k) {
    basis.evaluate((k + 0.5) / M, N.data(), dN.data(), ddN.data());
    double dd = 0;
    for (int i = 0; i < n; ++i) dd += ddN[i] * P[i];
    integral += dd * dd / M;
  }
  EXPECT_NEAR(quad, integral, 1e-8 * std::abs(integral));
}

}  // namespace
}  // namespace trajlut::planner
