// Named configurations per pair with values known by construction, each
// moved by an arbitrary rigid transform and queried as (A, B) and (B, A) in
// double and float (see check.h for the tolerances).
#include <cmath>

#include "check.h"

namespace trajlut::collision::test {
namespace {

const double kS2 = std::sqrt(2.0), kS3 = std::sqrt(3.0);
const V X_{1, 0, 0}, Y_{0, 1, 0}, Z_{0, 0, 1};
V neg(V v) { return -1.0 * v; }

// ------------------------------------------------------------ sphere-sphere
TEST(SphereSphere, NamedConfigurations) {
  const Sphere<double> a{{0, 0, 0}, 1};
  check_named(a, Sphere<double>{{3, 0, 0}, 0.5}, {1.5, X_, false, V{1, 0, 0}, V{2.5, 0, 0}}, "separated");
  check_named(a, Sphere<double>{{1, 0, 0}, 0.5}, {-0.5, X_, false, V{1, 0, 0}, V{0.5, 0, 0}}, "overlapping");
  check_named(a, Sphere<double>{{0, 0.2, 0}, 0.3}, {-1.1, Y_}, "centre inside");
  check_named(a, Sphere<double>{{0, 0, 1.5}, 0.5}, {0.0, Z_, false, V{0, 0, 1}, V{0, 0, 1}}, "touching");
  // Coincident centres: documented tie-break n = +z of W.
  check_named(a, Sphere<double>{{0, 0, 0}, 0.5}, Expected{-1.5, Z_, true}.symmetric_tie(), "coincident");
}

// ----------------------------------------------------------- sphere-capsule
TEST(SphereCapsule, NamedConfigurations) {
  const Capsule<double> c{{-1, 0, 0}, {1, 0, 0}, 0.5};
  check_named(Sphere<double>{{0.3, 2, 0}, 0.5}, c, {1.0, neg(Y_), false, V{0.3, 1.5, 0}, V{0.3, 0.5, 0}}, "near side");
  check_named(Sphere<double>{{3, 0, 0}, 0.5}, c, {1.0, neg(X_), false, V{2.5, 0, 0}, V{1.5, 0, 0}}, "near end cap");
  check_named(Sphere<double>{{2, 1, 0}, 0.25}, c, {kS2 - 0.75, V{-1 / kS2, -1 / kS2, 0}}, "cap diagonal");
  check_named(Sphere<double>{{0, 0.6, 0}, 0.5}, c, {-0.4, neg(Y_)}, "overlapping");
  check_named(Sphere<double>{{0, 0, 1}, 0.5}, c, {0.0, neg(Z_), false, V{0, 0, 0.5}, V{0, 0, 0.5}}, "touching");
  // Centre on the axis: n is perpendicular to the axis (documented), depth r_A + r_B.
  check_named(Sphere<double>{{0.5, 0, 0}, 0.2}, c, {-0.7, std::nullopt, false, std::nullopt, std::nullopt, X_},
              "centre on axis");
  // Zero-length capsule at the sphere centre: the sphere-sphere tie-break +z of W.
  check_named(Sphere<double>{{0.4, 0.1, 0}, 0.2}, Capsule<double>{{0.4, 0.1, 0}, {0.4, 0.1, 0}, 0.3},
              {-0.5, Z_, true}, "coincident zero-length");
}

// ---------------------------------------------------------- sphere-box
template <class Box>
void sphere_box_configs(const Box& b, bool aa) {
  // b: centre 0, half (1, 2, 3), canonical axes.
  check_named(Sphere<double>{{0.5, 0.5, 4}, 0.5}, b, {0.5, neg(Z_), false, V{0.5, 0.5, 3.5}, V{0.5, 0.5, 3}},
              "near face", aa);
  check_named(Sphere<double>{{2, 3, 0}, 0.5}, b, {kS2 - 0.5, V{-1 / kS2, -1 / kS2, 0}, false, std::nullopt, V{1, 2, 0}},
              "near edge", aa);
  check_named(Sphere<double>{{2, 3, 4}, 0.5}, b, {kS3 - 0.5, V{-1 / kS3, -1 / kS3, -1 / kS3}, false, std::nullopt,
                                                  V{1, 2, 3}},
              "near vertex", aa);
  check_named(Sphere<double>{{0, 0, 3.2}, 0.5}, b, {-0.3, neg(Z_), false, V{0, 0, 2.7}, V{0, 0, 3}}, "overlapping",
              aa);
  check_named(Sphere<double>{{0.8, 0, 0}, 0.1}, b, {-0.3, neg(X_), false, V{0.7, 0, 0}, V{1, 0, 0}}, "centre inside",
              aa);
  check_named(Sphere<double>{{0, 0, 3.5}, 0.5}, b, {0.0, neg(Z_)}, "touching", aa);
  // Centre at the box centre: nearest face x (smallest half extent), + face
  // on the mid-plane tie, so the box moves along -x of the box.
  check_named(Sphere<double>{{0, 0, 0}, 0.5}, b, {-1.5, neg(X_)}, "coincident centres", aa);
}
TEST(SphereObb, NamedConfigurations) {
  sphere_box_configs(Obb<double>{{0, 0, 0}, M::identity(), {1, 2, 3}}, false);
}
TEST(SphereAabb, NamedConfigurations) { sphere_box_configs(Aabb<double>{{0, 0, 0}, {1, 2, 3}}, true); }

// ---------------------------------------------------------- capsule-capsule
TEST(CapsuleCapsule, NamedConfigurations) {
  const Capsule<double> a{{-1, 0, 0}, {1, 0, 0}, 0.2};
  check_named(a, Capsule<double>{{0, -1, 1}, {0, 1, 1}, 0.3}, {0.5, Z_, false, V{0, 0, 0.2}, V{0, 0, 0.7}},
              "skew separated");
  check_named(a, Capsule<double>{{-0.5, 1, 0}, {2.5, 1, 0}, 0.3}, {0.5, Y_}, "parallel separated");
  check_named(a, Capsule<double>{{2, 0, 0}, {3, 0, 0}, 0.3}, {0.5, X_, false, V{1.2, 0, 0}, V{1.7, 0, 0}},
              "end to end");
  check_named(a, Capsule<double>{{0.5, -1, 0.3}, {0.5, 1, 0.3}, 0.3}, {-0.2, Z_, false, V{0.5, 0, 0.2}, V{0.5, 0, 0}},
              "overlapping skew");
  check_named(a, Capsule<double>{{0, -1, 0.5}, {0, 1, 0.5}, 0.3}, {0.0, Z_}, "touching");
  // Crossing axes: n = normalised dA x dB = x cross y = +z (documented).
  check_named(a, Capsule<double>{{0, -1, 0}, {0, 1, 0}, 0.3}, {-0.5, Z_, false, V{0, 0, 0.2}, V{0, 0, -0.3}},
              "crossing");
  // Identical axes (parallel, distance 0): n perpendicular to the axis.
  check_named(a, a, {-0.4, std::nullopt, false, std::nullopt, std::nullopt, X_}, "coincident");
}

// ---------------------------------------------------------- capsule-box
template <class Box>
void capsule_box_configs(const Box& b, bool aa) {
  // b: centre 0, half (1, 2, 3).
  check_named(Capsule<double>{{-0.5, 0, 4}, {0.5, 0, 4}, 0.5}, b, {0.5, neg(Z_)}, "parallel near face", aa);
  check_named(Capsule<double>{{2, -1, 4}, {2, 1, 4}, 0.25}, b, {kS2 - 0.25, V{-1 / kS2, 0, -1 / kS2}},
              "parallel near edge", aa);
  check_named(Capsule<double>{{2, 1, 4}, {4, 1, 6}, 0.25}, b,
              {kS2 - 0.25, V{-1 / kS2, 0, -1 / kS2}, false, V{2 - 0.25 / kS2, 1, 4 - 0.25 / kS2}, V{1, 1, 3}},
              "endpoint near edge", aa);
  check_named(Capsule<double>{{2, 3, 4}, {5, 6, 7}, 0.5}, b,
              {kS3 - 0.5, V{-1 / kS3, -1 / kS3, -1 / kS3}, false, std::nullopt, V{1, 2, 3}}, "near vertex", aa);
  // Skew segment passing over the edge x = 1, z = 3 (along y) at height 1.
  check_named(Capsule<double>{{2, 0, 3}, {1, 0, 5}, 0.1}, b,
              {std::sqrt(0.8) - 0.1, V{-2 / std::sqrt(5.0), 0, -1 / std::sqrt(5.0)}, false, std::nullopt, V{1, 0, 3}},
              "skew over edge", aa);
  check_named(Capsule<double>{{-0.5, 0, 3.5}, {0.5, 0, 3.5}, 0.5}, b, {0.0, neg(Z_)}, "touching", aa);
  // Only the cap penetrates: segment ends 0.1 above the top face.
  check_named(Capsule<double>{{0.2, 0.3, 3.1}, {0.2, 0.3, 6}, 0.4}, b,
              {-0.3, neg(Z_), false, V{0.2, 0.3, 2.7}, V{0.2, 0.3, 3}}, "cap penetrating", aa);
  // Segment through the box along x at z = 2.5: nearest face z (depth 0.5).
  check_named(Capsule<double>{{-5, 0.5, 2.5}, {5, 0.5, 2.5}, 0.25}, b, {-0.75, neg(Z_)}, "segment through box",
              aa);
  // Segment cutting the vertical edge x = 1, y = 2 diagonally (x + y = 2.8):
  // the least overlap is along the cross axis (d x z), depth (3 - 2.8)/sqrt2,
  // smaller than any face depth (a point-vs-box method would be wrong here).
  check_named(Capsule<double>{{0.3, 2.5, 0}, {2.5, 0.3, 0}, 0.05}, b,
              {-(3 - 2.8) / kS2 - 0.05, V{-1 / kS2, -1 / kS2, 0}}, "segment across an edge", aa);
  // Zero-length capsule inside: the sphere-box convention.
  check_named(Capsule<double>{{0.8, 0, 0}, {0.8, 0, 0}, 0.1}, b, {-0.3, neg(X_)}, "zero length inside", aa);
}
TEST(CapsuleObb, NamedConfigurations) {
  capsule_box_configs(Obb<double>{{0, 0, 0}, M::identity(), {1, 2, 3}}, false);
}
TEST(CapsuleAabb, NamedConfigurations) { capsule_box_configs(Aabb<double>{{0, 0, 0}, {1, 2, 3}}, true); }

// --------------------------------------------------------------- box-box
// Rotation taking unit a to unit b.
M rotation_between(V a, V b) {
  const V c = cross(a, b);
  return rotation_axis_angle(c, std::acos(std::clamp(dot(a, b), -1.0, 1.0)));
}

TEST(ObbObb, NamedConfigurations) {
  const Obb<double> a{{0, 0, 0}, M::identity(), {1, 1, 1}};
  const auto box = [](V c, M R, V h) { return Obb<double>{c, R, h}; };
  check_named(a, box({3, 0.2, 0.1}, M::identity(), {0.5, 0.5, 0.5}), {1.5, X_}, "face-face separated");
  check_named(a, box({3, 3, 3}, M::identity(), {1, 1, 1}), {kS3, V{1 / kS3, 1 / kS3, 1 / kS3}, false, V{1, 1, 1},
                                                            V{2, 2, 2}},
              "vertex-vertex separated");
  // Edge-edge: A turned 45 deg about x (top edge along x at z = sqrt2), B
  // turned 45 deg about y (bottom edge along y), gap g.
  const M Rx = rotation_axis_angle(X_, M_PI / 4), Ry = rotation_axis_angle(Y_, M_PI / 4);
  const Obb<double> a45{{0, 0, 0}, Rx, {1, 1, 1}};
  check_named(a45, box({0, 0, 2 * kS2 + 0.3}, Ry, {1, 1, 1}), {0.3, Z_, false, V{0, 0, kS2}, V{0, 0, kS2 + 0.3}},
              "edge-edge separated");
  check_named(a45, box({0, 0, 2 * kS2 - 0.1}, Ry, {1, 1, 1}), {-0.1, Z_, false, V{0, 0, kS2}, V{0, 0, kS2 - 0.1}},
              "edge-edge penetrating");
  // Vertex of B pointing down at A's top face.
  const M Rv = rotation_between((1 / kS3) * V{-1, -1, -1}, neg(Z_));
  check_named(a, box({0.2, -0.3, 1 + kS3 + 0.25}, Rv, {1, 1, 1}),
              {0.25, Z_, false, V{0.2, -0.3, 1}, V{0.2, -0.3, 1.25}}, "vertex-face separated");
  check_named(a, box({0.2, -0.3, 1 + kS3 - 0.25}, Rv, {1, 1, 1}),
              {-0.25, Z_, false, V{0.2, -0.3, 1}, V{0.2, -0.3, 0.75}}, "vertex-face penetrating");
  check_named(a, box({1.2, 0, 0}, rotation_axis_angle(X_, 0.3), {0.5, 0.5, 0.5}),
              {-(1.5 - 1.2), X_}, "face overlap (B's face parallel)");
  check_named(a, box({0.5, 0.1, 0}, M::identity(), {0.2, 0.2, 0.2}), {-0.7, X_}, "centre inside");
  check_named(a, box({1.5, 0.3, -0.2}, rotation_axis_angle(X_, 0.4), {0.5, 0.5, 0.5}), {0.0, X_}, "touching");
  // Coincident congruent boxes: least overlap on A's x axis (smallest half
  // extent), equal centre projections give n = +x of A (documented).
  const Obb<double> c{{0, 0, 0}, M::identity(), {1, 2, 3}};
  check_named(c, c, Expected{-2.0, X_}.symmetric_tie(), "coincident");
}

TEST(ObbAabb, NamedConfigurations) {
  const Aabb<double> b{{0, 0, 0}, {1, 1, 1}};
  const M Rv = rotation_between((1 / kS3) * V{1, 1, 1}, Z_);  // A's vertex (-1,-1,-1) points down
  check_named(Obb<double>{{0.2, -0.3, 1 + kS3 + 0.25}, Rv, {1, 1, 1}}, b,
              {0.25, neg(Z_), false, V{0.2, -0.3, 1.25}, V{0.2, -0.3, 1}}, "vertex-face separated", true);
  check_named(Obb<double>{{0.2, -0.3, 1 + kS3 - 0.25}, Rv, {1, 1, 1}}, b,
              {-0.25, neg(Z_), false, V{0.2, -0.3, 0.75}, V{0.2, -0.3, 1}}, "vertex-face penetrating", true);
  check_named(Obb<double>{{-3, 0.2, 0.1}, rotation_axis_angle(X_, 0.5), {0.5, 0.5, 0.5}}, b, {1.5, X_},
              "face-face separated", true);
  // Small OBB inside near B's +x face: B must move along -x by the overlap.
  check_named(Obb<double>{{0.4, 0, 0.1}, rotation_axis_angle(Z_, 0.2), {0.1, 0.1, 0.1}}, b,
              {-(1 + 0.1 * (std::cos(0.2) + std::sin(0.2)) - 0.4), neg(X_)}, "centre inside", true);
}

TEST(AabbAabb, NamedConfigurations) {
  const Aabb<double> a{{0, 0, 0}, {1, 2, 3}};
  check_named(a, Aabb<double>{{3, 0.5, 0}, {1, 1, 1}}, {1.0, X_}, "face separated", true);
  check_named(a, Aabb<double>{{3, 4, 5}, {1, 1, 1}}, {kS3, V{1 / kS3, 1 / kS3, 1 / kS3}, false, V{1, 2, 3},
                                                       V{2, 3, 4}},
              "vertex separated", true);
  check_named(a, Aabb<double>{{3, 3.5, 0}, {1, 1, 1}}, {std::sqrt(1 + 0.25), V{1, 0.5, 0} * (1 / std::sqrt(1.25))},
              "edge separated", true);
  check_named(a, Aabb<double>{{0, 0, 3.6}, {0.5, 0.5, 1}}, {-0.4, Z_}, "overlapping", true);
  check_named(a, Aabb<double>{{0.1, 0.2, -0.3}, {0.2, 0.2, 0.2}}, {-1.1, X_}, "centre inside", true);
  check_named(a, Aabb<double>{{0, -3, 0}, {0.5, 1, 0.5}}, {0.0, neg(Y_)}, "touching", true);
  check_named(a, a, Expected{-2.0, X_}.symmetric_tie(), "coincident", true);
}

}  // namespace
}  // namespace trajlut::collision::test
