// The SAT cross axes of box-box and segment-box (box_box_cross_axis,
// segment_box_cross_axis) leave out the products with the axis' zero
// component and the exactly-zero radius terms.  They must give the same bits
// as the full 3-vector formulas (squared_norm, dot, transpose_mul, every
// radius term) offered to the same comparison (sat_consider_cross): kept
// key, m, r, |c|^2, |s| and sign(s) compared bitwise (s itself may differ in
// the sign of a zero, which only |s| and sign_pos read), on random rotations
// and on degenerate ones (axis permutations with +-0 entries, identity, tiny
// angles), random and zero (+-0) offsets, and zero half extents.  No
// tolerance: the claim is bit equality, in float and double.
#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "test_support.h"
#include "trajlut/gpu_collision/pairs/box_box.h"
#include "trajlut/gpu_collision/pairs/segment_box.h"

namespace trajlut::collision::test {
namespace {

// No axis kept yet: every considered axis is kept.
template <class S>
pairs::SatBest<S> empty_state() {
  const S big = pairs::ScalarTraits<S>::kMax;
  return {big, S(1), big, S(1), S(1), -1};
}

template <class S>
bool same_bits(S a, S b) {
  return std::memcmp(&a, &b, sizeof(S)) == 0;
}

// Kept state equal up to the sign of a zero s.
template <class S>
::testing::AssertionResult same_kept(const pairs::SatBest<S>& x, const pairs::SatBest<S>& y) {
  if (x.id == y.id && same_bits(x.key, y.key) && same_bits(x.m, y.m) && same_bits(x.r, y.r) &&
      same_bits(x.len2, y.len2) &&
      same_bits(pairs::abs_s(x.s), pairs::abs_s(y.s)) && pairs::sign_pos(x.s) == pairs::sign_pos(y.s))
    return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "id " << x.id << " vs " << y.id << ", r " << x.r << " vs " << y.r
                                       << ", |c|^2 " << x.len2 << " vs " << y.len2 << ", s " << x.s << " vs "
                                       << y.s;
}

// The full formulas, with an unnormalised axis.
template <class S>
void full_box_box_axis(int i, int j, const Mat3<S>& R_AB, Vec3<S> t, Vec3<S> hA, Vec3<S> hB,
                       pairs::SatBest<S>& k) {
  const Vec3<S> c = pairs::cross_unit_axis(i, R_AB.col(j));
  const S len2 = squared_norm(c);
  if (!pairs::sat_cross_axis_ok(len2)) return;
  const S s = dot(c, t);
  const Vec3<S> uB = transpose_mul(R_AB, c);
  using pairs::abs_s;
  const S radius = hA.x * abs_s(c.x) + hA.y * abs_s(c.y) + hA.z * abs_s(c.z) + hB.x * abs_s(uB.x) +
                   hB.y * abs_s(uB.y) + hB.z * abs_s(uB.z);
  pairs::sat_consider_cross(k, radius - abs_s(s), len2, s, 6 + 3 * i + j);
}

template <class S>
void full_segment_box_axis(int kk, Vec3<S> d, Vec3<S> t_AB, Vec3<S> half, pairs::SatBest<S>& k) {
  const Vec3<S> c = -pairs::cross_unit_axis(kk, d);
  const S len2 = squared_norm(c);
  if (!pairs::sat_cross_axis_ok(len2)) return;
  const S s = dot(c, t_AB);
  using pairs::abs_s;
  const S radius = S(0.5) * abs_s(dot(c, d)) + half.x * abs_s(c.x) + half.y * abs_s(c.y) + half.z * abs_s(c.z);
  pairs::sat_consider_cross(k, radius - abs_s(s), len2, s, 3 + kk);
}

template <class S>
Mat3<S> R_AB_of(const M& RA, const M& RB) {
  const Mat3<S> A = cast<S>(RA), B = cast<S>(RB);
  Mat3<S> R;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R.m[i][j] = dot(A.col(i), B.col(j));
  return R;
}

// The nine cross axes a_I x b_J in the order box_box uses them (I major).
template <class S>
using BoxCrossAxis = void (*)(const Mat3<S>&, Vec3<S>, Vec3<S>, Vec3<S>, pairs::SatBest<S>&);
template <class S>
constexpr BoxCrossAxis<S> kBoxCrossAxes[9] = {
    pairs::box_box_cross_axis<0, 0, S>, pairs::box_box_cross_axis<0, 1, S>, pairs::box_box_cross_axis<0, 2, S>,
    pairs::box_box_cross_axis<1, 0, S>, pairs::box_box_cross_axis<1, 1, S>, pairs::box_box_cross_axis<1, 2, S>,
    pairs::box_box_cross_axis<2, 0, S>, pairs::box_box_cross_axis<2, 1, S>, pairs::box_box_cross_axis<2, 2, S>};

template <class S>
void check_box_box(const Mat3<S>& R_AB, Vec3<S> t, Vec3<S> hA, Vec3<S> hB) {
  pairs::SatBest<S> full = empty_state<S>(), cut = empty_state<S>();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) full_box_box_axis(i, j, R_AB, t, hA, hB, full);
  for (const auto axis : kBoxCrossAxes<S>) axis(R_AB, t, hA, hB, cut);
  ASSERT_TRUE(same_kept(full, cut));
  // Each axis alone (from an empty state every considered axis is kept).
  for (int a = 0; a < 9; ++a) {
    pairs::SatBest<S> f1 = empty_state<S>(), c1 = empty_state<S>();
    full_box_box_axis(a / 3, a % 3, R_AB, t, hA, hB, f1);
    kBoxCrossAxes<S>[a](R_AB, t, hA, hB, c1);
    ASSERT_TRUE(same_kept(f1, c1)) << "axis " << a;
  }
}

template <class S>
void check_segment_box(Vec3<S> d, Vec3<S> t_AB, Vec3<S> half) {
  pairs::SatBest<S> full = empty_state<S>(), cut = empty_state<S>();
  for (int k = 0; k < 3; ++k) full_segment_box_axis(k, d, t_AB, half, full);
  pairs::segment_box_cross_axis<0>(d, t_AB, half, cut);
  pairs::segment_box_cross_axis<1>(d, t_AB, half, cut);
  pairs::segment_box_cross_axis<2>(d, t_AB, half, cut);
  ASSERT_TRUE(same_kept(full, cut));
}

template <class S>
void run_all() {
  Rng rng(20261214);
  const std::vector<M> axis = axis_rotations();
  const V zeros[] = {{0, 0, 0}, {-0.0, 0, -0.0}, {0, -0.0, 0}};
  for (int n = 0; n < 20000; ++n) {
    const bool degenerate = n % 4 == 0;
    const M RA = degenerate ? axis[rng.gen() % axis.size()] : rng.rotation();
    const M RB = n % 8 == 0   ? axis[rng.gen() % axis.size()]
                 : n % 8 == 4 ? rotation_axis_angle(rng.unit(), 1e-7 * rng.uniform(-1, 1)) * RA
                              : rng.rotation();
    const V t = n % 3 == 0 ? zeros[(n / 3) % 3] : rng.vec(-3, 3);
    V hA = rng.vec(0.05, 1.2), hB = rng.vec(0.05, 1.2);
    if (n % 5 == 0) hA.y = 0;  // flat boxes
    if (n % 7 == 0) hB.x = 0;
    ASSERT_NO_FATAL_FAILURE(check_box_box<S>(R_AB_of<S>(RA, RB), cast<S>(t), cast<S>(hA), cast<S>(hB)));
    // Segment directions: random, along axes (zero components, some -0), in a coordinate plane.
    V d = rng.vec(-2, 2);
    if (n % 4 == 1) d = {0, -0.0, rng.uniform(-2, 2)};
    if (n % 4 == 2) d = {rng.uniform(-2, 2), -rng.uniform(0, 2), -0.0};
    ASSERT_NO_FATAL_FAILURE(check_segment_box<S>(cast<S>(d), cast<S>(t), cast<S>(hA)));
  }
}

TEST(SatCrossAxes, LeftOutZeroTermsGiveTheSameBitsDouble) { run_all<double>(); }
TEST(SatCrossAxes, LeftOutZeroTermsGiveTheSameBitsFloat) { run_all<float>(); }

}  // namespace
}  // namespace trajlut::collision::test
