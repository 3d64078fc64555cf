// The SAT's axis choice without a square root or division per cross axis
// (sat.h: cross axes compared as sq(r) < sq(kept overlap) |c|^2, only the
// winner normalised) against every axis' overlap r / |c| recomputed in long
// double (x87, 64-bit mantissa, exponent range to 1e-4932: no underflow of
// the squares here) from the same inputs.  Checked for box_box_sat and
// segment_box_sat, float and double, on random poses, on exact ties (axis
// permutations with +-0 entries, identity, congruent and concentric boxes,
// cubes) and on nearly parallel edges down to angles of 1e-150 (double) and
// 1e-18 (float), where |c|^2 approaches the smallest normal number:
//  * the kept axis' overlap exceeds the least overlap by at most
//    16 eps * scale (scale = |t|_max + the half extents: the rounding of r
//    in S is a few eps * scale * |c|, and a choice between axes whose
//    overlaps differ by more than that must be the right one);
//  * the returned overlap (sat_overlap) equals the kept axis' own overlap
//    to the same tolerance.
// split_normal (the exact split |c|^2 = m 2^e the comparison uses) over the
// normal range.  And the pair functions at those tiny angles against the brute-force
// signed distance (test_support.h), 1e-9 as in Properties.NearlyParallelEdges.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "test_support.h"
#include "trajlut/gpu_collision/pairs/box_box.h"
#include "trajlut/gpu_collision/pairs/segment_box.h"
#include "trajlut/gpu_collision/signed_distance.h"

namespace trajlut::collision::test {
namespace {

using LD = long double;

struct AxisOverlaps {
  std::vector<LD> overlap;  // normalised overlap of each considered axis
  std::vector<int> id;
};

// Every axis of box_box_sat (faces, and the cross axes box_box_sat does not
// skip: the same |c|^2 test on the same S values), in long double.
template <class S>
AxisOverlaps box_box_axes(const Mat3<S>& R, Vec3<S> t, Vec3<S> hA, Vec3<S> hB) {
  AxisOverlaps out;
  const auto radius = [&](LD ux, LD uy, LD uz) {
    LD r = hA.x * std::fabs(ux) + hA.y * std::fabs(uy) + hA.z * std::fabs(uz);
    for (int m = 0; m < 3; ++m)
      r += hB[m] * std::fabs(LD(R.m[0][m]) * ux + LD(R.m[1][m]) * uy + LD(R.m[2][m]) * uz);
    return r;
  };
  for (int i = 0; i < 3; ++i) {
    const LD u[3] = {LD(i == 0), LD(i == 1), LD(i == 2)};
    out.overlap.push_back(radius(u[0], u[1], u[2]) - std::fabs(LD(t[i])));
    out.id.push_back(i);
  }
  for (int j = 0; j < 3; ++j) {
    // B's axes are unit only to rounding: box_box_sat projects them as they are.
    const LD u[3] = {R.m[0][j], R.m[1][j], R.m[2][j]};
    out.overlap.push_back(radius(u[0], u[1], u[2]) - std::fabs(u[0] * t.x + u[1] * t.y + u[2] * t.z));
    out.id.push_back(3 + j);
  }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const Vec3<S> c = pairs::cross_unit_axis(i, R.col(j));
      if (!pairs::sat_cross_axis_ok(squared_norm(c))) continue;
      const LD cx = c.x, cy = c.y, cz = c.z;
      const LD len = std::sqrt(cx * cx + cy * cy + cz * cz);
      out.overlap.push_back((radius(cx, cy, cz) - std::fabs(cx * t.x + cy * t.y + cz * t.z)) / len);
      out.id.push_back(6 + 3 * i + j);
    }
  return out;
}

template <class S>
AxisOverlaps segment_box_axes(Vec3<S> d, Vec3<S> t, Vec3<S> h) {
  AxisOverlaps out;
  const auto radius = [&](LD ux, LD uy, LD uz) {
    return LD(0.5) * std::fabs(ux * d.x + uy * d.y + uz * d.z) + h.x * std::fabs(ux) + h.y * std::fabs(uy) +
           h.z * std::fabs(uz);
  };
  for (int k = 0; k < 3; ++k) {
    out.overlap.push_back(radius(k == 0, k == 1, k == 2) - std::fabs(LD(t[k])));
    out.id.push_back(k);
  }
  for (int k = 0; k < 3; ++k) {
    const Vec3<S> c = -pairs::cross_unit_axis(k, d);
    if (!pairs::sat_cross_axis_ok(squared_norm(c))) continue;
    const LD cx = c.x, cy = c.y, cz = c.z;
    const LD len = std::sqrt(cx * cx + cy * cy + cz * cz);
    out.overlap.push_back((radius(cx, cy, cz) - std::fabs(cx * t.x + cy * t.y + cz * t.z)) / len);
    out.id.push_back(3 + k);
  }
  return out;
}

struct Worst {
  double choice = 0, value = 0;
  int n = 0, cross_kept = 0;
};

// The checks of the header on one SAT result.
template <class S>
void check_choice(const AxisOverlaps& axes, const pairs::SatBest<S>& best, int first_cross_id, double scale,
                  Worst& w) {
  const double tol = 16 * double(pairs::ScalarTraits<S>::kEps) * scale;
  LD least = axes.overlap[0];
  for (const LD o : axes.overlap) least = std::min(least, o);
  int k = -1;
  for (std::size_t a = 0; a < axes.id.size(); ++a)
    if (axes.id[a] == best.id) k = static_cast<int>(a);
  ASSERT_GE(k, 0) << "kept axis " << best.id << " is not a considered axis";
  const double excess = double(axes.overlap[k] - least);
  ASSERT_LE(excess, tol) << "axis " << best.id << " kept, its overlap exceeds the least by " << excess;
  S inv_len;
  const S overlap = pairs::sat_overlap(best, best.id >= first_cross_id, &inv_len);
  const double err = std::fabs(double(LD(overlap) - axes.overlap[k]));
  ASSERT_LE(err, tol) << "axis " << best.id;
  w.choice = std::max(w.choice, excess);
  w.value = std::max(w.value, err);
  ++w.n;
  w.cross_kept += best.id >= first_cross_id;
}

template <class S>
std::vector<double> tiny_angles() {
  if constexpr (sizeof(S) == 8) return {1e-3, 1e-7, 1e-12, 1e-18, 1e-40, 1e-100, 1e-150, 1e-153, 1e-160};
  else return {1e-3, 1e-5, 1e-7, 1e-10, 1e-15, 1e-18, 1e-19, 1e-20};
}

template <class S>
void run_box_box(const char* name) {
  Rng rng(20261215);
  const std::vector<M> perms = axis_rotations();
  const std::vector<double> angles = tiny_angles<S>();
  Worst w;
  for (int n = 0; n < 40000; ++n) {
    const int kind = n % 5;
    M R_AB = rng.rotation();
    if (kind == 1) R_AB = perms[rng.gen() % perms.size()];
    if (kind == 2) R_AB = rotation_axis_angle(rng.unit(), angles[(n / 5) % angles.size()]) * perms[rng.gen() % perms.size()];
    V t = rng.vec(-2.5, 2.5), hA = rng.vec(0.05, 1.2), hB = rng.vec(0.05, 1.2);
    if (kind == 3) {  // ties: congruent or concentric boxes, cubes, zero offsets
      if (n % 3 == 0) hB = hA;
      if (n % 2 == 0) t = {0, 0, 0};
      if (n % 7 == 0) hA = hB = {0.5, 0.5, 0.5};
      R_AB = n % 4 == 0 ? M::identity() : perms[rng.gen() % perms.size()];
    }
    if (kind == 4) t = 0.2 * t;  // deep penetration: cross axes compete with the faces
    const Mat3<S> R = cast<S>(R_AB);
    const Vec3<S> tS = cast<S>(t), hAS = cast<S>(hA), hBS = cast<S>(hB);
    const double scale = double(pairs::max_abs(tS) + hAS.x + hAS.y + hAS.z + hBS.x + hBS.y + hBS.z);
    ASSERT_NO_FATAL_FAILURE(check_choice(box_box_axes(R, tS, hAS, hBS), pairs::box_box_sat(R, tS, hAS, hBS), 6,
                                         scale, w))
        << name << " case " << n;
  }
  std::printf("%s box-box SAT: %d cases (cross axis kept in %d), worst excess over the least overlap %.2e, "
              "worst overlap error %.2e\n",
              name, w.n, w.cross_kept, w.choice, w.value);
  EXPECT_GT(w.cross_kept, 2000) << "cross axes must win often enough to test their comparison";
}

template <class S>
void run_segment_box(const char* name) {
  Rng rng(20261216);
  const std::vector<double> angles = tiny_angles<S>();
  Worst w;
  for (int n = 0; n < 40000; ++n) {
    const int kind = n % 4;
    V d = rng.vec(-2, 2), t = rng.vec(-2, 2), h = rng.vec(0.05, 1.2);
    if (kind == 1) {  // nearly along a box axis: the other cross axes nearly vanish
      const int k = n % 3;
      V e{0, 0, 0};
      e[k] = rng.uniform(0.1, 2) * (n % 2 ? -1 : 1);
      d = rotation_axis_angle(rng.unit(), angles[(n / 4) % angles.size()]) * e;
    }
    if (kind == 2) {  // ties: along an axis exactly (zero components, -0), zero offsets, cubes
      d = {0, -0.0, rng.uniform(-2, 2)};
      if (n % 3 == 0) t = {0, 0, 0};
      if (n % 5 == 0) h = {0.5, 0.5, 0.5};
    }
    if (kind == 3) t = 0.2 * t;
    const Vec3<S> dS = cast<S>(d), tS = cast<S>(t), hS = cast<S>(h);
    const double scale = double(pairs::max_abs(tS) + pairs::max_abs(dS) + hS.x + hS.y + hS.z);
    ASSERT_NO_FATAL_FAILURE(
        check_choice(segment_box_axes(dS, tS, hS), pairs::segment_box_sat(dS, tS, hS), 3, scale, w))
        << name << " case " << n;
  }
  std::printf("%s segment-box SAT: %d cases (cross axis kept in %d), worst excess %.2e, worst overlap error %.2e\n",
              name, w.n, w.cross_kept, w.choice, w.value);
  EXPECT_GT(w.cross_kept, 2000);
}

// split_normal: x = m 2^e exactly, m in [1, 2), over the whole normal range
// (the kept axis' |c|^2 is any normal number).
template <class S>
void check_split_normal() {
  Rng rng(20261217);
  const S lo = pairs::ScalarTraits<S>::kMinNormal;
  std::vector<S> xs = {lo, std::nextafter(lo, S(1)), S(1), std::nextafter(S(1), S(0)), S(2), S(0.75), S(1e30),
                       pairs::ScalarTraits<S>::kMax / S(4)};
  for (int i = 0; i < 10000; ++i) {
    const int e = static_cast<int>(rng.gen() % (sizeof(S) == 8 ? 2040 : 250)) - (sizeof(S) == 8 ? 1020 : 124);
    xs.push_back(std::ldexp(S(rng.uniform(1, 2)), e));
  }
  for (const S x : xs) {
    S m, inv_pow2;
    pairs::split_normal(x, m, inv_pow2);
    int e;
    const S fr = std::frexp(x, &e);  // x = fr 2^e, fr in [0.5, 1)
    ASSERT_EQ(m, S(2) * fr) << x;
    ASSERT_EQ(inv_pow2, std::ldexp(S(1), 1 - e)) << x;
  }
}
TEST(SatAxisChoice, SplitNormalIsExact) {
  check_split_normal<double>();
  check_split_normal<float>();
}

TEST(SatAxisChoice, BoxBoxDouble) { run_box_box<double>("double"); }
TEST(SatAxisChoice, BoxBoxFloat) { run_box_box<float>("float"); }
TEST(SatAxisChoice, SegmentBoxDouble) { run_segment_box<double>("double"); }
TEST(SatAxisChoice, SegmentBoxFloat) { run_segment_box<float>("float"); }

// The pair functions where edges are parallel to within 1e-12 .. 1e-160 rad
// (|c|^2 down to and below the smallest normal double): against the brute
// force, 1e-9 as Properties.NearlyParallelEdges (which stops at 1e-7).
TEST(SatAxisChoice, TinyAnglesAgainstBruteForce) {
  Rng rng(9200);
  double worst_box = 0, worst_capsule = 0, worst_aabb = 0;
  for (const double angle : {1e-12, 1e-18, 1e-100, 1e-150, 1e-153, 1e-160}) {
    for (int i = 0; i < 30; ++i) {
      const Obb<double> a = random_obb(rng);
      const M tilt = rotation_axis_angle(rng.unit(), angle);
      const Obb<double> b{a.center + rng.vec(-1.5, 1.5), tilt * a.R, rng.vec(0.05, 1.2)};
      const V axis = tilt * a.R.col(i % 3);
      const V mid = a.center + rng.vec(-1.5, 1.5);
      const double half = rng.uniform(0.05, 1.2);
      const Capsule<double> c{mid - half * axis, mid + half * axis, rng.uniform(0.05, 0.8)};
      const Aabb<double> box{rng.vec(-1.5, 1.5), rng.vec(0.05, 1.2)};
      const Obb<double> near_aligned{rng.vec(-1.5, 1.5), tilt, rng.vec(0.05, 1.2)};
      worst_box = std::max(worst_box, std::fabs(signed_distance(a, b).distance - brute_signed_distance(a, b)));
      worst_capsule =
          std::max(worst_capsule, std::fabs(signed_distance(c, a).distance - brute_signed_distance(c, a)));
      worst_aabb = std::max(worst_aabb, std::fabs(signed_distance(near_aligned, box).distance -
                                                  brute_signed_distance(near_aligned, box)));
    }
  }
  std::printf("tiny angles vs brute force: box-box %.2e capsule-box %.2e obb-aabb %.2e\n", worst_box, worst_capsule,
              worst_aabb);
  EXPECT_LE(worst_box, 1e-9);
  EXPECT_LE(worst_capsule, 1e-9);
  EXPECT_LE(worst_aabb, 1e-9);
}

}  // namespace
}  // namespace trajlut::collision::test
