// Properties of signed_distance over random configurations (fixed seeds), for
// all 16 ordered pairs: result invariants, (A, B) vs (B, A), invariance under
// a rigid transform of both, zero-length capsule = sphere, AABB = OBB with
// R = identity, gradients vs finite differences, float vs double.
#include <gtest/gtest.h>

#include <cstdio>
#include <type_traits>

#include "check.h"
#include "pair_list.h"

namespace trajlut::collision::test {
namespace {

// Witness and consistency tolerance of random double configurations
// (coordinates <= ~4): 1e-10.  The SAT penetration witnesses come from a
// touching configuration rebuilt by translation, which costs a few hundred
// ulps more than the closed forms; 1e-10 still sits orders of magnitude
// below any geometric mistake.
constexpr double kInvariantTolDouble = 1e-10;
// Same in float: 2e-5 (about 40 ulps of a coordinate of size 4).
constexpr double kInvariantTolFloat = 2e-5;

TEST(Properties, ResultInvariantsOnRandomConfigurations) {
  for_each_ordered_pair([](auto ta, auto tb) {
    using A = typename decltype(ta)::type;
    using B = typename decltype(tb)::type;
    Rng rng(1000 + pair_name<A, B>().size() * 31 + shape_name<A>()[0]);
    for (int i = 0; i < 3000; ++i) {
      const A a = random_shape<A>(rng);
      const B b = random_shape<B>(rng);
      expect_invariants(signed_distance(a, b), a, b, kInvariantTolDouble, pair_name<A, B>() + " double");
      const auto af = cast<float>(a);
      const auto bf = cast<float>(b);
      expect_invariants(signed_distance(af, bf), widen(af), widen(bf), kInvariantTolFloat,
                        pair_name<A, B>() + " float");
      if (::testing::Test::HasFailure()) return;
    }
  });
}

// (B, A) against (A, B): equal distance, negated normal, exchanged witnesses.
// For same-type pairs this runs the pair code again with the roles
// exchanged, in the other primitive's frame: 1e-12 (distance) and 1e-9
// (normal; a normal is the difference of two points divided by a distance
// that can be small, so it is less well conditioned than the distance).
TEST(Properties, SwappedArgumentsGiveSwappedResult) {
  for_each_ordered_pair([](auto ta, auto tb) {
    using A = typename decltype(ta)::type;
    using B = typename decltype(tb)::type;
    Rng rng(2000 + shape_name<A>()[0] * 7 + shape_name<B>()[0]);
    double worst_d = 0, worst_n = 0;
    for (int i = 0; i < 5000; ++i) {
      const A a = random_shape<A>(rng);
      const B b = random_shape<B>(rng);
      const auto ab = signed_distance(a, b);
      const auto ba = signed_distance(b, a);
      worst_d = std::max(worst_d, std::fabs(ab.distance - ba.distance));
      if (std::fabs(ab.distance) > 1e-6) worst_n = std::max(worst_n, max_abs(ab.n_AB_W + ba.n_AB_W));
    }
    EXPECT_LE(worst_d, 1e-12) << pair_name<A, B>();
    EXPECT_LE(worst_n, 1e-9) << pair_name<A, B>();
  });
}

// One rigid transform X applied to both: d unchanged, n rotated by X.
// Tolerances as for the swap test (the transform itself costs a few ulps).
TEST(Properties, InvariantUnderRigidTransformOfBoth) {
  for_each_ordered_pair([](auto ta, auto tb) {
    using A = typename decltype(ta)::type;
    using B = typename decltype(tb)::type;
    Rng rng(3000 + shape_name<A>()[0] * 7 + shape_name<B>()[0]);
    double worst_d = 0, worst_n = 0;
    for (int i = 0; i < 5000; ++i) {
      const A a = random_shape<A>(rng);
      const B b = random_shape<B>(rng);
      const Pose<double> X = random_rigid(rng, is_aabb<A> || is_aabb<B>);
      const auto r0 = signed_distance(a, b);
      const auto r1 = signed_distance(transformed(X, a), transformed(X, b));
      worst_d = std::max(worst_d, std::fabs(r0.distance - r1.distance));
      if (std::fabs(r0.distance) > 1e-6) worst_n = std::max(worst_n, max_abs(X.R * r0.n_AB_W - r1.n_AB_W));
    }
    EXPECT_LE(worst_d, 1e-12) << pair_name<A, B>();
    EXPECT_LE(worst_n, 1e-9) << pair_name<A, B>();
  });
}

// A zero-length capsule is the sphere at its point, against every primitive
// and in both orders, over many random poses: identical to 1e-12.
TEST(Properties, ZeroLengthCapsuleEqualsSphere) {
  for_each_ordered_pair([](auto, auto tb) {
    using B = typename decltype(tb)::type;
    Rng rng(4000 + shape_name<B>()[0]);
    for (int i = 0; i < 5000; ++i) {
      const V p = rng.vec(-1.5, 1.5);
      const double r = rng.uniform(0.05, 1.0);
      const Capsule<double> c{p, p, r};
      const Sphere<double> s{p, r};
      const B b = random_shape<B>(rng);
      const auto rc = signed_distance(c, b), rs = signed_distance(s, b);
      ASSERT_NEAR(rc.distance, rs.distance, 1e-12) << shape_name<B>();
      ASSERT_LE(max_abs(rc.n_AB_W - rs.n_AB_W), 1e-12) << shape_name<B>();
      ASSERT_LE(max_abs(rc.p_WCb - rs.p_WCb), 1e-12) << shape_name<B>();
      const auto rc2 = signed_distance(b, c), rs2 = signed_distance(b, s);
      ASSERT_NEAR(rc2.distance, rs2.distance, 1e-12) << shape_name<B>();
    }
  });
}

// An AABB gives the same results as the OBB with R = identity.  Same
// formulas, but a mixed pair may run with the roles exchanged (obb-aabb is
// computed in the OBB's frame), so rounding differs: 1e-12.
TEST(Properties, AabbEqualsObbWithIdentityRotation) {
  for_each_ordered_pair([](auto ta, auto) {
    using A = typename decltype(ta)::type;
    Rng rng(5000 + shape_name<A>()[0]);
    for (int i = 0; i < 5000; ++i) {
      const A a = random_shape<A>(rng);
      const Aabb<double> b = random_aabb(rng);
      const auto r_aabb = signed_distance(a, b), r_obb = signed_distance(a, as_obb(b));
      ASSERT_NEAR(r_aabb.distance, r_obb.distance, 1e-12) << shape_name<A>();
      ASSERT_LE(max_abs(r_aabb.n_AB_W - r_obb.n_AB_W), 1e-12) << shape_name<A>();
      const auto r2_aabb = signed_distance(b, a), r2_obb = signed_distance(as_obb(b), a);
      ASSERT_NEAR(r2_aabb.distance, r2_obb.distance, 1e-12) << shape_name<A>();
    }
  });
}

// ------------------------------------------------------------- gradients
// Small rigid motion of a primitive: rotation by angle |w| t about w through
// o, then translation by v t (an AABB only translates).
M small_rotation(V w, double t) {
  const double a = norm(w) * t;
  return a == 0 ? M::identity() : rotation_axis_angle(w, a);
}
template <class T> T moved(const T& s, V o, V v, V w, double t);
template <> Sphere<double> moved(const Sphere<double>& s, V o, V v, V w, double t) {
  return {o + small_rotation(w, t) * (s.center - o) + t * v, s.radius};
}
template <> Capsule<double> moved(const Capsule<double>& c, V o, V v, V w, double t) {
  const M R = small_rotation(w, t);
  return {o + R * (c.p0 - o) + t * v, o + R * (c.p1 - o) + t * v, c.radius};
}
template <> Obb<double> moved(const Obb<double>& b, V o, V v, V w, double t) {
  const M R = small_rotation(w, t);
  return {o + R * (b.center - o) + t * v, R * b.R, b.half};
}
template <> Aabb<double> moved(const Aabb<double>& b, V, V v, V, double t) { return {b.center + t * v, b.half}; }
template <class T> V center_of(const T& s) { return s.center; }
template <> V center_of(const Capsule<double>& c) { return 0.5 * (c.p0 + c.p1); }

// The twist gradients (distance_result.h) against central differences of
// the signed distance under a small rigid motion of B (and of A), at h =
// 1e-6: truncation O(h^2 * curvature) plus rounding 1e-16 / h give ~1e-9;
// the tolerance is 1e-6.  Configurations where the distance is not
// differentiable (the closest feature pair or the SAT axis switches within
// h, or a face-face contact whose depth has a kink under rotation) are
// recognised by forward and backward differences disagreeing by > 1e-4 and
// skipped; at most 10% may be skipped, so the test still covers most.
TEST(Properties, GradientMatchesFiniteDifferences) {
  for_each_ordered_pair([](auto ta, auto tb) {
    using A = typename decltype(ta)::type;
    using B = typename decltype(tb)::type;
    Rng rng(6000 + shape_name<A>()[0] * 7 + shape_name<B>()[0]);
    const double h = 1e-6;
    int checked = 0, skipped = 0;
    double worst = 0;
    for (int i = 0; i < 2000; ++i) {
      const A a = random_shape<A>(rng);
      const B b = random_shape<B>(rng);
      const auto r = signed_distance(a, b);
      if (std::fabs(r.distance) < 1e-3) continue;  // touching: capsule crossings flip n
      const V v = rng.unit(), w = rng.unit();
      for (int body = 0; body < 2; ++body) {
        double fd_p, fd_m, analytic;
        if (body == 1) {
          const V o = center_of(b), wb = is_aabb<B> ? V{0, 0, 0} : w;
          const auto g = gradient_wrt_B(r, o);
          analytic = dot(g.linear, v) + dot(g.angular, wb);
          fd_p = signed_distance(a, moved(b, o, v, wb, h)).distance;
          fd_m = signed_distance(a, moved(b, o, v, wb, -h)).distance;
        } else {
          const V o = center_of(a), wa = is_aabb<A> ? V{0, 0, 0} : w;
          const auto g = gradient_wrt_A(r, o);
          analytic = dot(g.linear, v) + dot(g.angular, wa);
          fd_p = signed_distance(moved(a, o, v, wa, h), b).distance;
          fd_m = signed_distance(moved(a, o, v, wa, -h), b).distance;
        }
        const double fwd = (fd_p - r.distance) / h, bwd = (r.distance - fd_m) / h;
        if (std::fabs(fwd - bwd) > 1e-4) {
          ++skipped;
          continue;
        }
        ++checked;
        worst = std::max(worst, std::fabs((fd_p - fd_m) / (2 * h) - analytic));
      }
    }
    EXPECT_LE(worst, 1e-6) << pair_name<A, B>();
    EXPECT_LE(skipped, checked / 9) << pair_name<A, B>() << " too many non-differentiable samples";
    std::printf("gradient %-16s checked %5d skipped %4d worst |fd - analytic| %.2e\n", pair_name<A, B>().c_str(),
                checked, skipped, worst);
  });
}

// ------------------------------------------------------- float vs double
// The float result against the double result on the same (float-rounded)
// input, 20000 random configurations per pair.  Characterisation in both
// directions (Drake style): the worst error must stay below the stated
// bound and above 1/64 of it, so that a regression and an unnoticed
// improvement both fail and the documented float precision stays honest.
// Bound 2e-6 for every pair: coordinates are <= ~4 (float ulp there
// 2.4e-7..4.8e-7) and the measured worst is 4e-7..7e-7, i.e. one to three
// ulps: the box code works in a box frame where the box is exact, and the
// closest-point forms avoid cancellation (see segment_segment.h).
// Two boxes: the box-box fast path (box_box.h) accepts a candidate closest
// pair once its length is within certificate_tol = 16 eps x scale of a proven
// lower bound (sat.h), so in float the distance may be off by up to that:
// 16 x 1.19e-7 x ~6 (coordinates plus half extents) = 1.1e-5.  Measured
// 6e-6..9e-6 for obb-obb and aabb-obb; aabb-aabb is a closed form.
template <class A, class B>
double box_pair_float_bound() {
  constexpr bool a_box = std::is_same_v<A, Obb<double>> || std::is_same_v<A, Aabb<double>>;
  constexpr bool b_box = std::is_same_v<B, Obb<double>> || std::is_same_v<B, Aabb<double>>;
  constexpr bool both_aabb = std::is_same_v<A, Aabb<double>> && std::is_same_v<B, Aabb<double>>;
  return a_box && b_box && !both_aabb ? 1.2e-5 : 2e-6;
}

TEST(Properties, FloatAgreesWithDouble) {
  for_each_ordered_pair([](auto ta, auto tb) {
    using A = typename decltype(ta)::type;
    using B = typename decltype(tb)::type;
    Rng rng(7000 + shape_name<A>()[0] * 7 + shape_name<B>()[0]);
    double worst = 0;
    for (int i = 0; i < 20000; ++i) {
      const auto af = cast<float>(random_shape<A>(rng));
      const auto bf = cast<float>(random_shape<B>(rng));
      const auto rf = signed_distance(af, bf);
      const auto rd = signed_distance(widen(af), widen(bf));
      worst = std::max(worst, std::fabs(double(rf.distance) - rd.distance));
    }
    const double bound = box_pair_float_bound<A, B>();
    std::printf("float vs double %-16s worst |d_f - d_d| %.2e (bound %.0e)\n", pair_name<A, B>().c_str(), worst,
                bound);
    EXPECT_LE(worst, bound) << pair_name<A, B>();
    EXPECT_GE(worst, bound / 64) << pair_name<A, B>() << ": float got better, tighten the stated bound";
  });
}

// Nearly parallel edges are where SAT cross axes degenerate (sat.h): boxes
// turned against each other, and capsules turned against a box axis, by
// angles from 1e-2 rad down to 1e-7 rad and exactly 0.  Double against the
// brute force (1e-9, as in brute_force_test.cpp; the brute force has no
// iteration that slows down near parallel), float against double on the
// same float-rounded input (as in FloatAgreesWithDouble): skipping or
// keeping near-degenerate axes must cost no accuracy.
TEST(Properties, NearlyParallelEdges) {
  Rng rng(9000);
  const double angles[] = {1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 0.0};
  double worst_box = 0, worst_capsule = 0, worst_box_f = 0, worst_capsule_f = 0;
  for (const double angle : angles) {
    for (int i = 0; i < 60; ++i) {
      const Obb<double> a = random_obb(rng);
      const M tilt = angle == 0 ? M::identity() : rotation_axis_angle(rng.unit(), angle);
      const Obb<double> b{a.center + rng.vec(-1.5, 1.5), tilt * a.R, rng.vec(0.05, 1.2)};
      const V axis = tilt * a.R.col(i % 3);
      const V mid = a.center + rng.vec(-1.5, 1.5);
      const double half = rng.uniform(0.05, 1.2);
      const Capsule<double> c{mid - half * axis, mid + half * axis, rng.uniform(0.05, 0.8)};
      worst_box = std::max(worst_box, std::fabs(signed_distance(a, b).distance - brute_signed_distance(a, b)));
      worst_capsule = std::max(worst_capsule, std::fabs(signed_distance(c, a).distance - brute_signed_distance(c, a)));
      const auto af = cast<float>(a);
      const auto bf = cast<float>(b);
      const auto cf = cast<float>(c);
      worst_box_f = std::max(worst_box_f, std::fabs(double(signed_distance(af, bf).distance) -
                                                    signed_distance(widen(af), widen(bf)).distance));
      worst_capsule_f = std::max(worst_capsule_f, std::fabs(double(signed_distance(cf, af).distance) -
                                                            signed_distance(widen(cf), widen(af)).distance));
    }
  }
  std::printf("nearly parallel: double vs brute box-box %.2e capsule-box %.2e; float vs double %.2e %.2e\n",
              worst_box, worst_capsule, worst_box_f, worst_capsule_f);
  EXPECT_LE(worst_box, 1e-9);
  EXPECT_LE(worst_capsule, 1e-9);
  EXPECT_LE(worst_box_f, (box_pair_float_bound<Obb<double>, Obb<double>>()));
  EXPECT_LE(worst_capsule_f, 2e-6);
}

}  // namespace
}  // namespace trajlut::collision::test
