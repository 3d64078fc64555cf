// signed_distance against FCL 0.7 on 100,000 random configurations per
// pair type (an AABB is an FCL box with identity rotation):
//  * separated (our d > 1e-4): fcl::distance, GJK solver GST_LIBCCD on all
//    configurations and GST_INDEP on the first 20,000;
//  * overlapping (our d < -1e-4): fcl::collide with contacts, deepest
//    contact's penetration_depth, GST_LIBCCD on all configurations and
//    GST_INDEP on the first 20,000.
// FCL is exact (analytic) for sphere-sphere, sphere-capsule, sphere-box and
// capsule-capsule distance and for sphere-sphere, sphere-capsule, sphere-box
// penetration: there every configuration must agree to the stated
// tolerance.  Elsewhere FCL is known to be approximate, and a disagreement
// beyond tolerance is classified, never just ignored:
//  * GJK distance (capsule-box, box-box): FCL above ours is "GJK stopped
//    early" (ours is realised by witness points on both surfaces, checked
//    here); FCL below ours must come with FCL nearest points that are NOT a
//    closer pair on the two surfaces, otherwise the test fails;
//  * box-box penetration (FCL's boxBox2, ODE's algorithm): it prefers face
//    axes over edge axes unless the edge is 5% shallower ("fudge_factor =
//    1.05" in FCL's box_box-inl.h), so FCL depth in [ours, 1.05 ours] is
//    classified "face-axis bias";
//  * capsule-capsule and capsule-box penetration go through FCL's generic
//    convex path: with GST_LIBCCD that is libccd's MPR (ccdMPRPenetration
//    in FCL's gjk_libccd-inl.h GJKCollide), which returns the depth along a
//    portal direction, not the minimum; with GST_INDEP it is FCL's own EPA.
//    FCL deeper than ours is "above the minimum" when
//    ours is realised (translating B by our depth along our normal
//    separates, checked with support functions); FCL shallower than ours is
//    "EPA below realisable" when translating B along FCL's own normal
//    (either orientation) needs at least our depth, i.e. FCL's depth cannot
//    be realised along its own normal.
// Any other disagreement, or a collision verdict that contradicts our sign,
// fails.  Worst errors and class counts are printed (and recorded as test
// properties) for the report.
#include <gtest/gtest.h>

#include <cstdio>
#include <memory>

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include "check.h"
#include "pair_list.h"

namespace trajlut::collision::test {
namespace {

struct FclShape {
  std::shared_ptr<fcl::CollisionGeometryd> geometry;
  fcl::Transform3d X;
};
fcl::Transform3d fcl_pose(const M& R, V p) {
  fcl::Transform3d X = fcl::Transform3d::Identity();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) X.linear()(i, j) = R.m[i][j];
  X.translation() = fcl::Vector3d(p.x, p.y, p.z);
  return X;
}
FclShape to_fcl(const Sphere<double>& s) { return {std::make_shared<fcl::Sphered>(s.radius), fcl_pose(M::identity(), s.center)}; }
FclShape to_fcl(const Capsule<double>& c) {
  // FCL's capsule is centred at its origin with its axis along local z.
  const V axis = c.p1 - c.p0;
  const V z = (1 / norm(axis)) * axis;
  const V x0 = std::fabs(z.x) < 0.6 ? V{1, 0, 0} : V{0, 1, 0};
  const V x = (1 / norm(cross(x0, z))) * cross(cross(z, x0), z);
  const V y = cross(z, x);
  const M R{{{x.x, y.x, z.x}, {x.y, y.y, z.y}, {x.z, y.z, z.z}}};
  return {std::make_shared<fcl::Capsuled>(c.radius, norm(axis)), fcl_pose(R, 0.5 * (c.p0 + c.p1))};
}
FclShape to_fcl(const Obb<double>& b) {
  return {std::make_shared<fcl::Boxd>(2 * b.half.x, 2 * b.half.y, 2 * b.half.z), fcl_pose(b.R, b.center)};
}
FclShape to_fcl(const Aabb<double>& b) { return to_fcl(as_obb(b)); }
V from_fcl(const fcl::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

enum class FclKind { kExact, kGjk, kBoxBox, kEpa };

struct Stats {
  int n_sep = 0, n_pen = 0, n_sep_indep = 0, n_pen_indep = 0;
  double worst_sep = 0, worst_sep_indep = 0, worst_pen = 0, worst_pen_indep = 0;  // over agreeing configurations
  int gjk_above = 0, gjk_below_unrealised = 0, face_bias = 0, epa_above = 0, epa_below_unrealisable = 0;
  int unexplained = 0;
  double worst_misfit = 0;  // largest disagreement among classified ones
};

// Tolerances: exact FCL pairs 1e-9 (FCL's closed forms vs ours differ by
// rounding only; 1e-9 leaves margin for its double-precision transforms);
// approximate pairs 1e-6 = FCL's default distance_tolerance, beyond which a
// disagreement must be classified.
double tolerance(FclKind kind) { return kind == FclKind::kExact ? 1e-9 : 1e-6; }

template <class A, class B>
void classify_separated(const A& a, const B& b, const DistanceResult<double>& ours, double fcl_d,
                        const fcl::DistanceResultd& res, FclKind kind, Stats& st) {
  const double err = std::fabs(fcl_d - ours.distance);
  st.worst_misfit = std::max(st.worst_misfit, err);
  if (kind != FclKind::kGjk) {
    ++st.unexplained;
    return;
  }
  if (fcl_d > ours.distance) {
    // Ours is realised: witnesses on both surfaces at distance d.
    const bool realised = std::fabs(point_sd(a, ours.p_WCa)) < 1e-9 && std::fabs(point_sd(b, ours.p_WCb)) < 1e-9 &&
                          std::fabs(norm(ours.p_WCb - ours.p_WCa) - ours.distance) < 1e-9;
    realised ? ++st.gjk_above : ++st.unexplained;
    return;
  }
  const V q1 = from_fcl(res.nearest_points[0]), q2 = from_fcl(res.nearest_points[1]);
  const bool closer_pair_on_surfaces =
      std::fabs(point_sd(a, q1)) < 1e-9 && std::fabs(point_sd(b, q2)) < 1e-9 && norm(q2 - q1) < ours.distance - 1e-9;
  closer_pair_on_surfaces ? ++st.unexplained : ++st.gjk_below_unrealised;
}

template <class A, class B>
void classify_penetrating(const A& a, const B& b, const DistanceResult<double>& ours, double fcl_depth,
                          const fcl::Contactd& c, FclKind kind, Stats& st) {
  const double depth = -ours.distance;
  st.worst_misfit = std::max(st.worst_misfit, std::fabs(fcl_depth - depth));
  if (kind == FclKind::kExact) {
    ++st.unexplained;
    return;
  }
  if (fcl_depth > depth) {
    // FCL deeper than ours: ours must be realised (B translated along our
    // normal by our depth separates, by support functions).
    const bool realised = std::fabs(overlap_along(a, b, ours.n_AB_W) - depth) < 1e-9;
    if (!realised) {
      ++st.unexplained;
    } else if (kind == FclKind::kBoxBox) {
      fcl_depth <= 1.05 * depth + 1e-9 ? ++st.face_bias : ++st.unexplained;
    } else {
      ++st.epa_above;
    }
    return;
  }
  // FCL shallower than ours: translating B along FCL's own normal (either
  // orientation) must need at least our depth, otherwise ours is too deep.
  const V n = from_fcl(c.normal);
  const double along = std::min(overlap_along(a, b, n), overlap_along(a, b, -1.0 * n));
  along >= depth - 1e-9 ? ++st.epa_below_unrealisable : ++st.unexplained;
}

template <class A, class B>
void run_fcl(FclKind dist_kind, FclKind pen_kind, unsigned seed) {
  Rng rng(seed);
  Stats st;
  const fcl::DistanceRequestd req_ccd(true, false, 0, 0, 1e-6, fcl::GST_LIBCCD);
  const fcl::DistanceRequestd req_indep(true, false, 0, 0, 1e-6, fcl::GST_INDEP);
  fcl::CollisionRequestd creq(8, true), creq_indep(8, true);
  creq.gjk_solver_type = fcl::GST_LIBCCD;
  creq_indep.gjk_solver_type = fcl::GST_INDEP;
  constexpr int kConfigs = 100000, kIndep = 20000;
  for (int i = 0; i < kConfigs; ++i) {
    const A a = random_shape<A>(rng);
    const B b = random_shape<B>(rng);
    const auto ours = signed_distance(a, b);
    const FclShape fa = to_fcl(a), fb = to_fcl(b);
    if (ours.distance > 1e-4) {
      ++st.n_sep;
      fcl::DistanceResultd res;
      const double d = fcl::distance(fa.geometry.get(), fa.X, fb.geometry.get(), fb.X, req_ccd, res);
      const double err = std::fabs(d - ours.distance);
      if (err <= tolerance(dist_kind)) st.worst_sep = std::max(st.worst_sep, err);
      else classify_separated(a, b, ours, d, res, dist_kind, st);
      if (i < kIndep) {
        ++st.n_sep_indep;
        fcl::DistanceResultd res2;
        const double d2 = fcl::distance(fa.geometry.get(), fa.X, fb.geometry.get(), fb.X, req_indep, res2);
        const double err2 = std::fabs(d2 - ours.distance);
        if (err2 <= tolerance(dist_kind)) st.worst_sep_indep = std::max(st.worst_sep_indep, err2);
        else classify_separated(a, b, ours, d2, res2, dist_kind, st);
      }
    } else if (ours.distance < -1e-4) {
      const auto check = [&](const fcl::CollisionRequestd& request, double& worst) {
        fcl::CollisionResultd cres;
        fcl::collide(fa.geometry.get(), fa.X, fb.geometry.get(), fb.X, request, cres);
        if (cres.numContacts() == 0) {
          ++st.unexplained;  // FCL says no collision where we overlap by > 1e-4
          return;
        }
        int deepest = 0;
        for (size_t k = 1; k < cres.numContacts(); ++k)
          if (cres.getContact(k).penetration_depth > cres.getContact(deepest).penetration_depth) deepest = int(k);
        const fcl::Contactd& c = cres.getContact(deepest);
        const double err = std::fabs(c.penetration_depth + ours.distance);
        if (err <= tolerance(pen_kind)) worst = std::max(worst, err);
        else classify_penetrating(a, b, ours, c.penetration_depth, c, pen_kind, st);
      };
      ++st.n_pen;
      check(creq, st.worst_pen);
      if (i < kIndep) {
        ++st.n_pen_indep;
        check(creq_indep, st.worst_pen_indep);
      }
    }
  }
  const std::string name = pair_name<A, B>();
  std::printf(
      "FCL %-16s separated %6d worst %.1e (indep %d worst %.1e) | penetrating %6d worst %.1e (indep %d worst "
      "%.1e) | classified: "
      "gjk-above %d gjk-below-unrealised %d face-bias %d epa-above %d epa-below-unrealisable %d (largest %.1e) | "
      "unexplained %d\n",
      name.c_str(), st.n_sep, st.worst_sep, st.n_sep_indep, st.worst_sep_indep, st.n_pen, st.worst_pen,
      st.n_pen_indep, st.worst_pen_indep, st.gjk_above,
      st.gjk_below_unrealised, st.face_bias, st.epa_above, st.epa_below_unrealisable, st.worst_misfit,
      st.unexplained);
  ::testing::Test::RecordProperty("fcl_" + name + "_worst_sep", std::to_string(st.worst_sep));
  ::testing::Test::RecordProperty("fcl_" + name + "_worst_pen", std::to_string(st.worst_pen));
  EXPECT_EQ(st.unexplained, 0) << name;
  EXPECT_GT(st.n_sep, 20000) << name;
  EXPECT_GT(st.n_pen, 10000) << name;
}

TEST(FclReference, SphereSphere) { run_fcl<Sphere<double>, Sphere<double>>(FclKind::kExact, FclKind::kExact, 11); }
TEST(FclReference, SphereCapsule) { run_fcl<Sphere<double>, Capsule<double>>(FclKind::kExact, FclKind::kExact, 12); }
TEST(FclReference, SphereObb) { run_fcl<Sphere<double>, Obb<double>>(FclKind::kExact, FclKind::kExact, 13); }
TEST(FclReference, SphereAabb) { run_fcl<Sphere<double>, Aabb<double>>(FclKind::kExact, FclKind::kExact, 14); }
TEST(FclReference, CapsuleCapsule) { run_fcl<Capsule<double>, Capsule<double>>(FclKind::kExact, FclKind::kEpa, 15); }
TEST(FclReference, CapsuleObb) { run_fcl<Capsule<double>, Obb<double>>(FclKind::kGjk, FclKind::kEpa, 16); }
TEST(FclReference, CapsuleAabb) { run_fcl<Capsule<double>, Aabb<double>>(FclKind::kGjk, FclKind::kEpa, 17); }
TEST(FclReference, ObbObb) { run_fcl<Obb<double>, Obb<double>>(FclKind::kGjk, FclKind::kBoxBox, 18); }
TEST(FclReference, ObbAabb) { run_fcl<Obb<double>, Aabb<double>>(FclKind::kGjk, FclKind::kBoxBox, 19); }
TEST(FclReference, AabbAabb) { run_fcl<Aabb<double>, Aabb<double>>(FclKind::kGjk, FclKind::kBoxBox, 20); }

}  // namespace
}  // namespace trajlut::collision::test
