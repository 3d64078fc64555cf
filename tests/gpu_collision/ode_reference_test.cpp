// signed_distance against ODE 0.16 (dCollide with sphere, box and capsule
// geoms; an AABB is a box with identity rotation) on 100,000 random
// configurations per pair type.  ODE reports contacts only for overlapping
// geoms, so it checks the penetration depth (deepest contact) and the
// overlap verdict: no contact where we are separated by > 1e-4, at least one
// where we overlap by > 1e-4.
// ODE is exact for sphere-sphere, sphere-box, sphere-capsule and
// capsule-capsule penetration: every configuration must agree to 1e-9.
// Known approximations, whose disagreements are classified and checked:
//  * box-box (dBoxBox): prefers face axes unless an edge axis is 5%
//    shallower (fudge_factor 1.05, the algorithm FCL copied), so ODE depth
//    in [ours, 1.05 ours] is "face-axis bias";
//  * capsule-box (dCollideCapsuleBox): collides a sphere placed at one point
//    of the capsule axis with the box, which is exact only while the axis
//    stays outside the box; when the axis crosses the box the result is the
//    depth of one sphere, not of the capsule.  ODE deeper than ours is
//    "above the minimum" when ours is realised (translating B by our depth
//    along our normal separates, by support functions); ODE shallower is
//    "below realisable" when translating B along ODE's own contact normal
//    (either orientation) needs at least our depth.
// Anything else fails.  Worst errors and class counts are printed.
#include <gtest/gtest.h>
#include <ode/ode.h>

#include <cstdio>

#include "check.h"
#include "pair_list.h"

namespace trajlut::collision::test {
namespace {

class OdeGeom {
 public:
  explicit OdeGeom(const Sphere<double>& s) : g_(dCreateSphere(nullptr, s.radius)) { place(M::identity(), s.center); }
  explicit OdeGeom(const Capsule<double>& c) {
    // ODE's capsule: axis along local z, centred, cylinder length given.
    const V axis = c.p1 - c.p0;
    const V z = (1 / norm(axis)) * axis;
    const V x0 = std::fabs(z.x) < 0.6 ? V{1, 0, 0} : V{0, 1, 0};
    const V x = (1 / norm(cross(cross(z, x0), z))) * cross(cross(z, x0), z);
    const V y = cross(z, x);
    g_ = dCreateCapsule(nullptr, c.radius, norm(axis));
    place({{{x.x, y.x, z.x}, {x.y, y.y, z.y}, {x.z, y.z, z.z}}}, 0.5 * (c.p0 + c.p1));
  }
  explicit OdeGeom(const Obb<double>& b) : g_(dCreateBox(nullptr, 2 * b.half.x, 2 * b.half.y, 2 * b.half.z)) {
    place(b.R, b.center);
  }
  explicit OdeGeom(const Aabb<double>& b) : OdeGeom(as_obb(b)) {}
  ~OdeGeom() { dGeomDestroy(g_); }
  OdeGeom(const OdeGeom&) = delete;
  OdeGeom& operator=(const OdeGeom&) = delete;
  dGeomID id() const { return g_; }

 private:
  void place(const M& R, V p) {
    dMatrix3 Rd;  // row-major 3x4
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) Rd[4 * i + j] = R.m[i][j];
      Rd[4 * i + 3] = 0;
    }
    dGeomSetRotation(g_, Rd);
    dGeomSetPosition(g_, p.x, p.y, p.z);
  }
  dGeomID g_;
};

enum class OdeKind { kExact, kBoxBox, kCapsuleBox };

struct OdeEnvironment : ::testing::Environment {
  void SetUp() override { dInitODE2(0); }
  void TearDown() override { dCloseODE(); }
};
const auto* const kOdeEnv = ::testing::AddGlobalTestEnvironment(new OdeEnvironment);

template <class A, class B>
void run_ode(OdeKind kind, unsigned seed) {
  Rng rng(seed);
  int n_sep = 0, n_pen = 0, face_bias = 0, above = 0, below = 0, unexplained = 0;
  double worst = 0, largest_classified = 0;
  for (int i = 0; i < 100000; ++i) {
    const A a = random_shape<A>(rng);
    const B b = random_shape<B>(rng);
    const auto ours = signed_distance(a, b);
    if (std::fabs(ours.distance) <= 1e-4) continue;  // touching: ODE's verdict may go either way
    const OdeGeom ga(a), gb(b);
    dContactGeom contacts[8];
    const int n = dCollide(ga.id(), gb.id(), 8, contacts, sizeof(dContactGeom));
    if (ours.distance > 0) {
      ++n_sep;
      if (n != 0) ++unexplained;  // ODE reports contact where we are separated
      continue;
    }
    ++n_pen;
    if (n == 0) {
      ++unexplained;  // ODE misses an overlap of > 1e-4
      continue;
    }
    int deepest = 0;
    for (int k = 1; k < n; ++k)
      if (contacts[k].depth > contacts[deepest].depth) deepest = k;
    const double ode_depth = contacts[deepest].depth, depth = -ours.distance;
    const double err = std::fabs(ode_depth - depth);
    if (err <= 1e-9) {
      worst = std::max(worst, err);
      continue;
    }
    largest_classified = std::max(largest_classified, err);
    if (kind == OdeKind::kExact) {
      ++unexplained;
    } else if (ode_depth > depth) {
      const bool realised = std::fabs(overlap_along(a, b, ours.n_AB_W) - depth) < 1e-9;
      if (!realised) ++unexplained;
      else if (kind == OdeKind::kBoxBox) ode_depth <= 1.05 * depth + 1e-9 ? ++face_bias : ++unexplained;
      else ++above;
    } else {
      const V nrm{contacts[deepest].normal[0], contacts[deepest].normal[1], contacts[deepest].normal[2]};
      const double along = std::min(overlap_along(a, b, nrm), overlap_along(a, b, -1.0 * nrm));
      along >= depth - 1e-9 ? ++below : ++unexplained;
    }
  }
  const std::string name = pair_name<A, B>();
  std::printf(
      "ODE %-16s separated %6d penetrating %6d worst %.1e | classified: face-bias %d above %d below-realisable %d "
      "(largest %.1e) | unexplained %d\n",
      name.c_str(), n_sep, n_pen, worst, face_bias, above, below, largest_classified, unexplained);
  ::testing::Test::RecordProperty("ode_" + name + "_worst_pen", std::to_string(worst));
  EXPECT_EQ(unexplained, 0) << name;
  EXPECT_GT(n_pen, 10000) << name;
}

TEST(OdeReference, SphereSphere) { run_ode<Sphere<double>, Sphere<double>>(OdeKind::kExact, 31); }
TEST(OdeReference, SphereCapsule) { run_ode<Sphere<double>, Capsule<double>>(OdeKind::kExact, 32); }
TEST(OdeReference, SphereObb) { run_ode<Sphere<double>, Obb<double>>(OdeKind::kExact, 33); }
TEST(OdeReference, SphereAabb) { run_ode<Sphere<double>, Aabb<double>>(OdeKind::kExact, 34); }
TEST(OdeReference, CapsuleCapsule) { run_ode<Capsule<double>, Capsule<double>>(OdeKind::kExact, 35); }
TEST(OdeReference, CapsuleObb) { run_ode<Capsule<double>, Obb<double>>(OdeKind::kCapsuleBox, 36); }
TEST(OdeReference, CapsuleAabb) { run_ode<Capsule<double>, Aabb<double>>(OdeKind::kCapsuleBox, 37); }
TEST(OdeReference, ObbObb) { run_ode<Obb<double>, Obb<double>>(OdeKind::kBoxBox, 38); }
TEST(OdeReference, ObbAabb) { run_ode<Obb<double>, Aabb<double>>(OdeKind::kBoxBox, 39); }
TEST(OdeReference, AabbAabb) { run_ode<Aabb<double>, Aabb<double>>(OdeKind::kBoxBox, 40); }

}  // namespace
}  // namespace trajlut::collision::test
