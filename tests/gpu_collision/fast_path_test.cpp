// The certified fast paths of box_box_core and segment_box_core (a support-
// feature pair accepted against a proven lower bound, see box_box.h) against
// the full closest-pair searches they fall back to (closest_box_box_local,
// closest_segment_box_local), which enumerate every feature pair.  Separated
// configurations only: there both compute the unique closest distance.
// Random poses plus stacked boxes tilted by tiny angles (nearly parallel
// faces: support signs undecided, the fast path's free-coordinate branch).
// Tolerance 1e-12: both are exact to rounding at coordinates <= ~4
// (certificate_tol is 16 eps * scale ~ 1.4e-14); a wrong feature choice
// would be off by >= 1e-9 here.
#include <gtest/gtest.h>

#include "test_support.h"
#include <cstring>

#include "trajlut/gpu_collision/pairs/box_box.h"
#include "trajlut/gpu_collision/pairs/capsule_aabb.h"
#include "trajlut/gpu_collision/pairs/capsule_obb.h"
#include "trajlut/gpu_collision/pairs/obb_aabb.h"
#include "trajlut/gpu_collision/pairs/obb_obb.h"
#include "trajlut/gpu_collision/pairs/segment_box.h"

namespace trajlut::collision::test {
namespace {

// Full-search distance of two OBBs, in A's frame as box_box_core sets it up.
double full_search_box_box(const Obb<double>& a, const Obb<double>& b) {
  M R_AB;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R_AB.m[i][j] = dot(a.R.col(i), b.R.col(j));
  const V t = transpose_mul(a.R, b.center - a.center);
  const V u = norm(t) > 0 ? (1 / norm(t)) * t : V{1, 0, 0};
  return std::sqrt(pairs::closest_box_box_local(a.half, t, R_AB, b.half, u).dist2);
}

double full_search_segment_box(V p0, V p1, const Obb<double>& b) {
  const V q0 = transpose_mul(b.R, p0 - b.center), q1 = transpose_mul(b.R, p1 - b.center);
  return std::sqrt(pairs::closest_segment_box_local(q0, q1, b.half).dist2);
}

TEST(FastPath, BoxBoxEqualsFullSearchOnRandomPoses) {
  Rng rng(9100);
  int n_sep = 0;
  double worst = 0;
  for (int i = 0; i < 20000; ++i) {
    const Obb<double> a = random_obb(rng), b = random_obb(rng);
    const auto r = pairs::box_box_core(a.center, a.R, a.half, b.center, b.R, b.half);
    if (r.distance <= 0) continue;
    ++n_sep;
    worst = std::max(worst, std::fabs(r.distance - full_search_box_box(a, b)));
  }
  EXPECT_GT(n_sep, 5000);  // enough separated draws to mean something
  EXPECT_LE(worst, 1e-12);
}

TEST(FastPath, BoxBoxEqualsFullSearchOnNearlyParallelFaces) {
  Rng rng(9101);
  int n_sep = 0;
  double worst = 0;
  const double angles[] = {1e-3, 1e-6, 1e-9, 1e-12, 1e-15, 0.0};
  for (double angle : angles)
    for (int i = 0; i < 500; ++i) {
      const Obb<double> a{rng.vec(-0.5, 0.5), rng.rotation(), rng.vec(0.1, 1.0)};
      // B stacked on A's +z face with a small gap, shifted sideways so the
      // faces overlap partly, and tilted by `angle` about a random axis.
      const V hB = rng.vec(0.1, 1.0);
      const V offset{rng.uniform(-1.5, 1.5), rng.uniform(-1.5, 1.5), a.half.z + hB.z + rng.uniform(1e-6, 0.1)};
      const M tilt = rotation_axis_angle(rng.vec(-1, 1), angle);
      const Obb<double> b{a.center + a.R * offset, a.R * tilt, hB};
      const auto r = pairs::box_box_core(a.center, a.R, a.half, b.center, b.R, b.half);
      if (r.distance <= 0) continue;  // the tilt may close a small gap
      ++n_sep;
      worst = std::max(worst, std::fabs(r.distance - full_search_box_box(a, b)));
    }
  EXPECT_GT(n_sep, 2000);  // of 3000 draws
  EXPECT_LE(worst, 1e-12);
}

TEST(FastPath, SegmentBoxEqualsFullSearchOnRandomPoses) {
  Rng rng(9102);
  int n_sep = 0;
  double worst = 0;
  for (int i = 0; i < 20000; ++i) {
    const Capsule<double> c = random_capsule(rng);
    const Obb<double> b = random_obb(rng);
    const auto r = pairs::segment_box_core(c.p0, c.p1, b.center, b.R, b.half);
    if (r.distance <= 0) continue;
    ++n_sep;
    worst = std::max(worst, std::fabs(r.distance - full_search_segment_box(c.p0, c.p1, b)));
  }
  EXPECT_GT(n_sep, 5000);
  EXPECT_LE(worst, 1e-12);
}

TEST(FastPath, SegmentBoxEqualsFullSearchOnNearlyParallelSegments) {
  Rng rng(9103);
  int n_sep = 0;
  double worst = 0;
  const double angles[] = {1e-3, 1e-6, 1e-9, 1e-12, 1e-15, 0.0};
  for (double angle : angles)
    for (int i = 0; i < 500; ++i) {
      const Obb<double> b{rng.vec(-0.5, 0.5), rng.rotation(), rng.vec(0.1, 1.0)};
      // A segment just above B's +z face, along a random in-face direction
      // tilted by `angle` out of the face plane.
      const double phi = rng.uniform(0, 6.283185307179586);
      const V dir{std::cos(phi), std::sin(phi), std::sin(angle)};
      const V mid{rng.uniform(-1.5, 1.5), rng.uniform(-1.5, 1.5), b.half.z + rng.uniform(1e-6, 0.1)};
      const double len = rng.uniform(0.1, 1.0);
      const V p0 = b.center + b.R * (mid - len * dir), p1 = b.center + b.R * (mid + len * dir);
      const auto r = pairs::segment_box_core(p0, p1, b.center, b.R, b.half);
      if (r.distance <= 0) continue;  // a tilted long segment may dip into the box
      ++n_sep;
      worst = std::max(worst, std::fabs(r.distance - full_search_segment_box(p0, p1, b)));
    }
  EXPECT_GT(n_sep, 2000);  // of 3000 draws
  EXPECT_LE(worst, 1e-12);
}

// The fast-path-only variants (the GPU's first pass, gpu_collision/src/
// fast_path.cuh) must give, wherever they certify, the very bits of the whole
// pair function: the GPU's two-pass result equals the CPU's one-function
// result only so.  Exact comparison (memcmp), no tolerance.
template <class A, class B, class Fast, class Full>
void expect_fast_only_bitwise(const char* name, Rng& rng, const Fast& fast, const Full& full) {
  int deferred = 0, mismatched = 0;
  const int n = 50000;
  for (int i = 0; i < n; ++i) {
    const A a = random_shape<A>(rng);
    const B b = random_shape<B>(rng);
    DistanceResult<double> r_fast;
    if (!fast(a, b, r_fast)) {
      ++deferred;
      continue;
    }
    const DistanceResult<double> r_full = full(a, b);
    mismatched += std::memcmp(&r_fast, &r_full, sizeof r_full) != 0;
  }
  EXPECT_EQ(mismatched, 0) << name;
  EXPECT_LT(deferred, n / 100) << name << ": the fast path should certify nearly every random pair";
}

TEST(FastPath, FastOnlyVariantsEqualTheWholeFunctionBitwise) {
  Rng rng(9102);
  expect_fast_only_bitwise<Obb<double>, Obb<double>>("obb-obb", rng, pairs::obb_obb_fast<double>,
                                                    pairs::obb_obb<double>);
  expect_fast_only_bitwise<Obb<double>, Aabb<double>>("obb-aabb", rng, pairs::obb_aabb_fast<double>,
                                                     pairs::obb_aabb<double>);
  expect_fast_only_bitwise<Capsule<double>, Obb<double>>("capsule-obb", rng, pairs::capsule_obb_fast<double>,
                                                        pairs::capsule_obb<double>);
  expect_fast_only_bitwise<Capsule<double>, Aabb<double>>("capsule-aabb", rng, pairs::capsule_aabb_fast<double>,
                                                         pairs::capsule_aabb<double>);
}

}  // namespace
}  // namespace trajlut::collision::test
