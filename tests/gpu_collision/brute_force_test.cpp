// Every pair against a brute-force signed distance that shares no code with
// the pair functions (test_support.h: brute_signed_distance): each primitive
// is a core (point, segment, box) plus a radius; overlapping cores get their
// exact penetration depth from facet enumeration of the hull of all core
// vertex differences (O(n^4)), separated cores the distance from the origin
// to that hull by enumerating all its triangles (O(n^3)); both are exact to
// rounding, without iteration; the radii are subtracted.
// Also checked: the reported penetration is realised along the reported
// normal (support functions h_A(n) + h_B(-n) give the same translation).
#include <gtest/gtest.h>

#include <cstdio>

#include "check.h"
#include "pair_list.h"

namespace trajlut::collision::test {
namespace {

TEST(BruteForce, AllPairsAgreeWithBruteForceSignedDistance) {
  for_each_ordered_pair([](auto ta, auto tb) {
    using A = typename decltype(ta)::type;
    using B = typename decltype(tb)::type;
    Rng rng(8000 + shape_name<A>()[0] * 7 + shape_name<B>()[0]);
    int n_sep = 0, n_pen = 0;
    double worst_sep = 0, worst_pen = 0, worst_own = 0;
    for (int i = 0; i < 500; ++i) {
      const A a = random_shape<A>(rng);
      const B b = random_shape<B>(rng);
      const auto r = signed_distance(a, b);
      const double ref = brute_signed_distance(a, b);
      if (r.distance >= 0) {
        ++n_sep;
        worst_sep = std::max(worst_sep, std::fabs(r.distance - ref));
      } else {
        ++n_pen;
        worst_pen = std::max(worst_pen, std::fabs(r.distance - ref));
        worst_own = std::max(worst_own, std::fabs(overlap_along(a, b, r.n_AB_W) + r.distance));
      }
    }
    std::printf("brute %-16s separated %3d worst %.1e  penetrating %3d worst %.1e  own-normal %.1e\n",
                pair_name<A, B>().c_str(), n_sep, worst_sep, n_pen, worst_pen, worst_own);
    // Measured worst: ~5e-15 in both regimes; bound 1e-12 (both references
    // are exact to rounding of plane fits and triangle projections).
    EXPECT_LE(worst_sep, 1e-12) << pair_name<A, B>();
    EXPECT_LE(worst_pen, 1e-12) << pair_name<A, B>();
    EXPECT_LE(worst_own, 1e-12) << pair_name<A, B>();
    // Both regimes must be exercised.
    EXPECT_GT(n_sep, 50) << pair_name<A, B>();
    EXPECT_GT(n_pen, 50) << pair_name<A, B>();
  });
}

}  // namespace
}  // namespace trajlut::collision::test
