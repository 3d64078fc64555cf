// The segment-segment closest points (pairs/segment_segment.h) and the
// capsule-capsule pair built on them, in the cases where a clamped-parameter
// method can go wrong: parallel and anti-parallel overlapping segments
// (the minimum is not unique), zero-length segments, and nearly parallel
// segments (the lines' closest approach is ill-conditioned), against an
// independent high-resolution reference.
//
// Reference (shares no code with the pair functions): the distance from
// p(s) = p0 + s (p1 - p0) to segment B, by the textbook point-segment
// formula (test_support.h closest_on_segment), is convex in s; it is
// sampled on 1024 + 1 points of [0, 1], then the bracket around the best
// sample is narrowed by 200 ternary-search steps (to the resolution of
// double in s); the same is done with the roles of A and B exchanged and the
// smaller value kept.  Its error is the rounding of one point-segment
// distance, a few ulps of the coordinates.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <utility>

#include "check.h"

namespace trajlut::collision::test {
namespace {

double distance_along(V p0, V p1, V q0, V q1) {
  const auto g = [&](double s) {
    const V p = p0 + s * (p1 - p0);
    return norm(p - closest_on_segment(q0, q1, p));
  };
  constexpr int kSamples = 1024;
  int best_i = 0;
  double best = g(0);
  for (int i = 1; i <= kSamples; ++i) {
    const double v = g(double(i) / kSamples);
    if (v < best) best = v, best_i = i;
  }
  double lo = std::max(0.0, double(best_i - 1) / kSamples), hi = std::min(1.0, double(best_i + 1) / kSamples);
  for (int it = 0; it < 200; ++it) {
    const double m1 = lo + (hi - lo) / 3, m2 = hi - (hi - lo) / 3;
    if (g(m1) < g(m2)) hi = m2;
    else lo = m1;
  }
  return std::min(best, g(0.5 * (lo + hi)));
}
double reference_distance(V p0, V p1, V q0, V q1) {
  return std::min(distance_along(p0, p1, q0, q1), distance_along(q0, q1, p0, p1));
}

// Separation of the segments (double) against the reference: 1e-13.
// Coordinates stay below ~6 (ulp 8.9e-16); both sides round a handful of
// products and one square root, measured worst about 2e-15; a wrong choice
// of closest points in these configurations is off by >= 1e-9 (the
// nearly-parallel offsets) or by a segment length.
constexpr double kSegmentTol = 1e-13;
// Witness and invariant tolerance of the capsule results (as in properties_test.cpp).
constexpr double kInvariantTol = 1e-10;

double closest_distance(V p0, V p1, V q0, V q1) {
  return std::sqrt(pairs::closest_segment_segment(p0, p1, q0, q1).dist2);
}

// Checks one segment pair: closest_segment_segment and segment_segment_core in
// both argument orders against the reference (when expected < 0) or against
// the distance known by construction; the capsule results' invariants.
void check_segments(V p0, V p1, V q0, V q1, double expected, const char* what, double& worst) {
  const double ref = expected >= 0 ? expected : reference_distance(p0, p1, q0, q1);
  const double d_ab = closest_distance(p0, p1, q0, q1), d_ba = closest_distance(q0, q1, p0, p1);
  const auto core = pairs::segment_segment_core(p0, p1, q0, q1);
  worst = std::max({worst, std::fabs(d_ab - ref), std::fabs(d_ba - ref), std::fabs(core.distance - ref)});
  ASSERT_NEAR(d_ab, ref, kSegmentTol) << what;
  ASSERT_NEAR(d_ba, ref, kSegmentTol) << what << " (B,A)";
  ASSERT_NEAR(core.distance, ref, kSegmentTol) << what << " core";
  const Capsule<double> a{p0, p1, 0.1}, b{q0, q1, 0.2};
  const auto r = signed_distance(a, b);
  ASSERT_NO_FATAL_FAILURE(expect_invariants(r, a, b, kInvariantTol, what));
  ASSERT_NO_FATAL_FAILURE(expect_invariants(signed_distance(b, a), b, a, kInvariantTol, what));
  ASSERT_NEAR(r.distance, ref - 0.3, kSegmentTol) << what << " capsule";
}

// Parallel and anti-parallel segments whose projections overlap: the
// distance is the lines' offset h by construction (built on the x axis,
// exactly parallel, then also at random poses, where rounding makes them
// nearly parallel).  The witnesses then differ by h along the offset.
TEST(SegmentSegment, ParallelAndAntiParallelOverlapping) {
  Rng rng(11000);
  double worst = 0;
  for (int i = 0; i < 20000; ++i) {
    const double L = rng.uniform(0.1, 2), M = rng.uniform(0.1, 2);
    // Every tenth pair touching (h = 0: collinear, overlapping), the rest apart.
    const double h = i % 10 == 0 ? 0.0 : rng.uniform(0, 1.5), phi = rng.uniform(0, 6.283185307179586);
    // B's x range [u, u + M] overlaps A's [0, L].
    const double u = rng.uniform(-M + 0.01, L - 0.01);
    const V off{0, h * std::cos(phi), h * std::sin(phi)};
    const V p0{0, 0, 0}, p1{L, 0, 0};
    V q0 = off + V{u, 0, 0}, q1 = off + V{u + M, 0, 0};
    if (i % 2) std::swap(q0, q1);  // anti-parallel
    const double d = norm(off);   // the offset as rounded into q0, q1
    ASSERT_NO_FATAL_FAILURE(check_segments(p0, p1, q0, q1, d, "parallel overlapping", worst));
    const auto r = pairs::segment_segment_core(p0, p1, q0, q1);
    if (d > 1e-6) {
      ASSERT_LE(max_abs(r.n_AB_W - (1 / d) * off), 1e-12) << "parallel: n along the offset";
    } else {
      ASSERT_NEAR(dot(r.n_AB_W, V{1, 0, 0}), 0.0, 1e-12) << "parallel touching: n perpendicular to the axis";
    }
    const Pose<double> X = rng.pose();
    ASSERT_NO_FATAL_FAILURE(check_segments(X * p0, X * p1, X * q0, X * q1, -1, "parallel overlapping, posed", worst));
  }
  std::printf("parallel / anti-parallel overlapping: worst |d - ref| %.2e\n", worst);
}

// A zero-length segment is its point: against a segment, the point-segment
// distance; two zero-length segments, the point distance.  At random poses
// and with the zero-length segment as A and as B.
TEST(SegmentSegment, ZeroLength) {
  Rng rng(12000);
  double worst = 0;
  for (int i = 0; i < 20000; ++i) {
    const V p = rng.vec(-2, 2), q0 = rng.vec(-2, 2), q1 = rng.vec(-2, 2);
    const double point_segment = norm(p - closest_on_segment(q0, q1, p));
    ASSERT_NO_FATAL_FAILURE(check_segments(p, p, q0, q1, point_segment, "zero-length A", worst));
    ASSERT_NO_FATAL_FAILURE(check_segments(q0, q1, p, p, point_segment, "zero-length B", worst));
    ASSERT_NO_FATAL_FAILURE(check_segments(p, p, q0, q0, norm(q0 - p), "both zero-length", worst));
    // The point on the segment: distance 0, n perpendicular to the segment.
    const V on = q0 + rng.uniform(0, 1) * (q1 - q0);
    const auto r = pairs::segment_segment_core(on, on, q0, q1);
    ASSERT_LE(r.distance, 1e-15);
    ASSERT_NEAR(norm(r.n_AB_W), 1.0, 1e-15);
    ASSERT_NEAR(dot(r.n_AB_W, q1 - q0) / norm(q1 - q0), 0.0, 1e-12);
  }
  // Both zero-length and coincident: the sphere-sphere convention, +z.
  const auto r = pairs::segment_segment_core(V{1, 2, 3}, V{1, 2, 3}, V{1, 2, 3}, V{1, 2, 3});
  EXPECT_EQ(r.distance, 0.0);
  EXPECT_EQ(max_abs(r.n_AB_W - V{0, 0, 1}), 0.0);
  std::printf("zero-length: worst |d - ref| %.2e\n", worst);
}

// Nearly parallel segments: B is A's direction turned by an angle of 1e-12 to
// 1e-4 rad (mostly about 1e-8) about a random axis, offset by up to 1, with
// random lengths, overlapping or not, in both directions; plus the same
// configurations in float against double on the float-rounded input (2e-6,
// the bound of properties_test.cpp FloatAgreesWithDouble).
// A random unit direction d and dB at `angle` from it (about a random axis).
std::pair<V, V> directions_at_angle(Rng& rng, double angle) {
  const V d = rng.unit();
  const V axis = cross(d, rng.unit());
  return {d, rotation_axis_angle(axis, angle) * d};
}

// Nearly parallel segments whose lines meet just before A's start (s* in
// (-0.05, 0)), B's interior there: the closest pair is A's end p0 against B,
// at about |s*| |dA| sin(angle) (1e-10 to 1e-7).  Projecting back onto A
// leaves s a few ulps inside A by rounding; the core must still not report
// the lines' distance (about 0): before the fix such cases were off by up
// to a few 1e-9.
TEST(SegmentSegment, NearlyParallelLinesMeetJustOutsideA) {
  Rng rng(13500);
  const double angles[] = {1.5e-8, 1e-7, 1e-6};
  double worst = 0;
  for (const double angle : angles) {
    for (int i = 0; i < 3000; ++i) {
      const auto [d, dB] = directions_at_angle(rng, angle);
      const V p0 = rng.vec(-1, 1);
      const double length = rng.uniform(0.5, 2);
      const V p1 = p0 + length * d;
      const V meet = p0 + rng.uniform(-0.05, -1e-4) * length * d;
      const V q0 = meet - rng.uniform(0.2, 2) * dB, q1 = meet + rng.uniform(0.2, 2) * dB;
      ASSERT_NO_FATAL_FAILURE(check_segments(p0, p1, q0, q1, -1, "lines meet just outside A", worst));
      const double ref = reference_distance(p0, p1, q0, q1);
      ASSERT_NEAR(pairs::segment_segment_core(q0, q1, p0, p1).distance, ref, kSegmentTol) << "core (B,A)";
    }
  }
  std::printf("nearly parallel, lines meeting just outside A: worst |d - ref| %.2e\n", worst);
}

TEST(SegmentSegment, NearlyParallel) {
  Rng rng(13000);
  const double angles[] = {1e-4, 1e-6, 1e-8, 1e-8, 1e-8, 3e-9, 1e-10, 1e-12};
  double worst = 0, worst_f = 0;
  for (const double angle : angles) {
    for (int i = 0; i < 2000; ++i) {
      const auto [d, dB] = directions_at_angle(rng, angle);
      const V p0 = rng.vec(-1, 1);
      const V p1 = p0 + rng.uniform(0.1, 2) * d;
      const V q0 = p0 + rng.vec(-1, 1) + rng.uniform(-2, 2) * d;
      const V q1 = q0 + (i % 2 ? -1.0 : 1.0) * rng.uniform(0.1, 2) * dB;
      ASSERT_NO_FATAL_FAILURE(check_segments(p0, p1, q0, q1, -1, "nearly parallel", worst));
      const Capsule<float> af{cast<float>(p0), cast<float>(p1), 0.1f}, bf{cast<float>(q0), cast<float>(q1), 0.2f};
      worst_f = std::max(worst_f, std::fabs(double(signed_distance(af, bf).distance) -
                                            signed_distance(widen(af), widen(bf)).distance));
    }
  }
  std::printf("nearly parallel: worst |d - ref| %.2e, float vs double %.2e\n", worst, worst_f);
  EXPECT_LE(worst_f, 2e-6);
}

// Random and exactly degenerate configurations (endpoints on a small integer
// grid: shared endpoints, collinear, parallel, crossing, zero length) against
// the reference, 100,000 in all.
TEST(SegmentSegment, RandomAndGridConfigurations) {
  Rng rng(14000);
  double worst = 0;
  const auto grid_point = [&] {
    return V{std::floor(rng.uniform(-2, 3)), std::floor(rng.uniform(-2, 3)), std::floor(rng.uniform(-2, 3))};
  };
  for (int i = 0; i < 50000; ++i) {
    ASSERT_NO_FATAL_FAILURE(
        check_segments(rng.vec(-2, 2), rng.vec(-2, 2), rng.vec(-2, 2), rng.vec(-2, 2), -1, "random", worst));
    ASSERT_NO_FATAL_FAILURE(check_segments(grid_point(), grid_point(), grid_point(), grid_point(), -1, "grid", worst));
  }
  std::printf("random and grid: worst |d - ref| %.2e\n", worst);
}

}  // namespace
}  // namespace trajlut::collision::test
