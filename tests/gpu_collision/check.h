#pragma once
// Checks shared by the named-configuration tests: one configuration is
// built in a canonical frame where the expected values are known by
// construction, moved by an arbitrary rigid transform X (applied to both
// primitives), and queried as (A, B) and (B, A), in double and in float.
#include <gtest/gtest.h>

#include <optional>
#include <string>
#include <type_traits>

#include "test_support.h"

namespace trajlut::collision::test {

// Tolerances of the named configurations (coordinates of size <= ~5):
// double: 1e-12, about 1000 ulp at that size: a rigid transform and a few
// dot products cost tens of ulps, and any geometric mistake is >= 1e-3.
// float: 8e-6, about 16 ulp of a coordinate of size 4 (inputs are rounded
// to float after the transform, so the float result answers a slightly
// different question; 16 ulp covers the rounding of inputs and arithmetic).
template <class T> constexpr double kNamedTol = 0;
template <> constexpr double kNamedTol<double> = 1e-12;
template <> constexpr double kNamedTol<float> = 8e-6;

struct Expected {
  Expected(double d_, std::optional<V> n_ = std::nullopt, bool fixed = false, std::optional<V> pA = std::nullopt,
           std::optional<V> pB = std::nullopt, std::optional<V> perp = std::nullopt)
      : d(d_), n(n_), n_fixed_in_world(fixed), p_A(pA), p_B(pB), n_perp_to(perp) {}
  double d;
  std::optional<V> n;   // expected n_AB in the canonical frame (rotated by X)
  bool n_fixed_in_world = false;  // tie-break conventions fixed in W (e.g. +z)
  std::optional<V> p_A, p_B;      // expected witnesses when unique (canonical frame)
  std::optional<V> n_perp_to;     // n must be perpendicular to this (canonical frame)
  // For a tie-break of a same-type pair, the (B, A) query applies the same
  // rule and returns the same n (not -n).
  bool same_type_tie = false;
  Expected symmetric_tie() const {
    Expected e = *this;
    e.same_type_tie = true;
    return e;
  }
};

// Invariants every result must satisfy: finite, |n| = 1, p_B - p_A = d n,
// and both witnesses on the surfaces of their primitives.
template <class T, class A, class B>
void expect_invariants(const DistanceResult<T>& r, const A& a_d, const B& b_d, double tol, const std::string& what) {
  const V n = to_double(r.n_AB_W), pA = to_double(r.p_WCa), pB = to_double(r.p_WCb);
  ASSERT_TRUE(std::isfinite(r.distance) && std::isfinite(n.x + n.y + n.z) && std::isfinite(pA.x + pA.y + pA.z) &&
              std::isfinite(pB.x + pB.y + pB.z))
      << what;
  EXPECT_NEAR(norm(n), 1.0, tol) << what;
  EXPECT_LE(max_abs(pB - pA - double(r.distance) * n), tol) << what;
  EXPECT_NEAR(point_sd(a_d, pA), 0.0, tol) << what << " p_A off A's surface";
  EXPECT_NEAR(point_sd(b_d, pB), 0.0, tol) << what << " p_B off B's surface";
}

template <class T, class A, class B>
void check_one(const A& a, const B& b, const Pose<double>& X, const Expected& e, const std::string& name) {
  const double tol = kNamedTol<T>;
  const auto aT = cast<T>(transformed(X, a));
  const auto bT = cast<T>(transformed(X, b));
  const auto aW = widen(aT);
  const auto bW = widen(bT);
  const DistanceResult<T> ab = signed_distance(aT, bT);
  const DistanceResult<T> ba = signed_distance(bT, aT);
  const std::string what = name + (sizeof(T) == 4 ? " [float]" : " [double]");
  expect_invariants(ab, aW, bW, tol, what + " (A,B)");
  expect_invariants(ba, bW, aW, tol, what + " (B,A)");
  EXPECT_NEAR(ab.distance, e.d, tol) << what;
  EXPECT_NEAR(ba.distance, e.d, tol) << what << " (B,A)";
  if (e.n) {
    const V n_W = e.n_fixed_in_world ? *e.n : X.R * *e.n;
    EXPECT_LE(max_abs(to_double(ab.n_AB_W) - n_W), tol) << what << " normal";
    const V n_ba = (e.same_type_tie && std::is_same_v<A, B>) ? n_W : -1.0 * n_W;
    EXPECT_LE(max_abs(to_double(ba.n_AB_W) - n_ba), tol) << what << " normal (B,A)";
  }
  if (e.n_perp_to) {
    const V axis = X.R * *e.n_perp_to;
    EXPECT_NEAR(dot(to_double(ab.n_AB_W), axis) / norm(axis), 0.0, tol) << what << " normal not perpendicular";
  }
  if (e.p_A) {
    EXPECT_LE(max_abs(to_double(ab.p_WCa) - X * *e.p_A), tol) << what << " p_A";
    EXPECT_LE(max_abs(to_double(ba.p_WCb) - X * *e.p_A), tol) << what << " p_A (B,A)";
  }
  if (e.p_B) {
    EXPECT_LE(max_abs(to_double(ab.p_WCb) - X * *e.p_B), tol) << what << " p_B";
    EXPECT_LE(max_abs(to_double(ba.p_WCa) - X * *e.p_B), tol) << what << " p_B (B,A)";
  }
}

// Runs a named configuration in double and float at an arbitrary pose (AABB pairs use a pose that keeps boxes axis-aligned).
template <class A, class B>
void check_named(const A& a, const B& b, const Expected& e, const std::string& name, bool axis_aligned = false) {
  const Pose<double> X = axis_aligned ? axis_preserving_pose() : arbitrary_pose();
  check_one<double>(a, b, X, e, name);
  check_one<float>(a, b, X, e, name);
}

}  // namespace trajlut::collision::test
