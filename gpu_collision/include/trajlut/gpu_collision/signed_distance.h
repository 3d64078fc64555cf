#pragma once
// signed_distance(a, b) for every ordered pair of {Sphere, Capsule, Obb, Aabb}
// (scalar S = float or double), host and device.  One exact function per
// unordered pair lives in pairs/<a>_<b>.h; the reversed order is that
// function with the roles swapped (swapped(): witnesses exchanged, normal
// negated), so (A, B) and (B, A) agree by construction.  Same-type pairs
// run the pair function with the arguments exchanged: they agree to
// rounding, except in the documented tie-breaks, which give the same rule's
// normal for both orders (e.g. coincident sphere centres: +z of W both ways).
//
// Methods (exact in both regimes, no GJK/EPA): sphere and capsule pairs via
// point-segment and segment-segment closest points minus the radii; boxes
// via point-box, segment-box and box-box cores: separation from closest
// feature pairs (vertices, edges), penetration by the separating-axis
// theorem over the complete set of face normals of the Minkowski
// difference (6 for segment-box, 15 for box-box).  See pairs/*.h.
//
// Result (distance_result.h): distance = separation when apart, minus the
// penetration depth (length of the shortest separating translation) when
// overlapping; p_WCb - p_WCa = distance * n_AB_W; n_AB_W unit, from A to B.
// Never NaN for finite input with radii and half extents >= 0; the
// tie-breaks of degenerate configurations are documented in each pair file.
#include "trajlut/gpu_collision/pairs/sphere_sphere.h"
#include "trajlut/gpu_collision/pairs/sphere_capsule.h"
#include "trajlut/gpu_collision/pairs/sphere_obb.h"
#include "trajlut/gpu_collision/pairs/sphere_aabb.h"
#include "trajlut/gpu_collision/pairs/capsule_capsule.h"
#include "trajlut/gpu_collision/pairs/capsule_obb.h"
#include "trajlut/gpu_collision/pairs/capsule_aabb.h"
#include "trajlut/gpu_collision/pairs/obb_obb.h"
#include "trajlut/gpu_collision/pairs/obb_aabb.h"
#include "trajlut/gpu_collision/pairs/aabb_aabb.h"

namespace trajlut::collision {

template <class S>
TRAJLUT_HD DistanceResult<S> signed_distance(const Sphere<S>& a, const Sphere<S>& b) {
  return pairs::sphere_sphere(a, b);
}
template <class S>
TRAJLUT_HD DistanceResult<S> signed_distance(const Sphere<S>& a, const Capsule<S>& b) {
  return pairs::sphere_capsule(a, b);
}
template <class S>
TRAJLUT_HD DistanceResult<S> signed_distance(const Sphere<S>& a, const Obb<S>& b) {
  return pairs::sphere_obb(a, b);
}
template <class S>
TRAJLUT_HD DistanceResult<S> signed_distance(const Sphere<S>& a, const Aabb<S>& b) {
  return pairs::sphere_aabb(a, b);
}
template <class S>
TRAJLUT_HD DistanceResult<S> signed_distance(const Capsule<S>& a, const Sphere<S>& b) {
  return swapped(pairs::sphere_capsule(b, a));
}
template <class S>
TRAJLUT_HD DistanceResult<S> signed_distance(const Capsule<S>& a, const Capsule<S>& b) {
  return pairs::capsule_capsule(a, b);
}
template <class S>
TRAJLUT_HD DistanceResult<S> signed_distance(const Capsule<S>& a, const Obb<S>& b) {
  return pairs::capsule_obb(a, b);
}
template <class S>
TRAJLUT_HD DistanceResult<S> signed_distance(const Capsule<S>& a, const Aabb<S>& b) {
  return pairs::capsule_aabb(a, b);
}
template <class S>
TRAJLUT_HD DistanceResult<S> signed_distance(const Obb<S>& a, const Sphere<S>& b) {
  return swapped(pairs::sphere_obb(b, a));
}
template <class S>
TRAJLUT_HD DistanceResult<S> signed_distance(const Obb<S>& a, const Capsule<S>& b) {
  return swapped(pairs::capsule_obb(b, a));
}
template <class S>
TRAJLUT_HD DistanceResult<S> signed_distance(const Obb<S>& a, const Obb<S>& b) {
  return pairs::obb_obb(a, b);
}
template <class S>
TRAJLUT_HD DistanceResult<S> signed_distance(const Obb<S>& a, const Aabb<S>& b) {
  return pairs::obb_aabb(a, b);
}
template <class S>
TRAJLUT_HD DistanceResult<S> signed_distance(const Aabb<S>& a, const Sphere<S>& b) {
  return swapped(pairs::sphere_aabb(b, a));
}
template <class S>
TRAJLUT_HD DistanceResult<S> signed_distance(const Aabb<S>& a, const Capsule<S>& b) {
  return swapped(pairs::capsule_aabb(b, a));
}
template <class S>
TRAJLUT_HD DistanceResult<S> signed_distance(const Aabb<S>& a, const Obb<S>& b) {
  return swapped(pairs::obb_aabb(b, a));
}
template <class S>
TRAJLUT_HD DistanceResult<S> signed_distance(const Aabb<S>& a, const Aabb<S>& b) {
  return pairs::aabb_aabb(a, b);
}

}  // namespace trajlut::collision
