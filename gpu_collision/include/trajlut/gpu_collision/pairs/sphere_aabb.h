#pragma once
// Sphere-AABB: the sphere-OBB computation with R = identity, its products
// left out (IdentityRotation, detail.h).
#include "trajlut/gpu_collision/pairs/sphere_obb.h"

namespace trajlut::collision::pairs {

template <class S>
TRAJLUT_HD DistanceResult<S> sphere_aabb(const Sphere<S>& a, const Aabb<S>& b) {
  return inflate(point_box_core(a.center, b.center, IdentityRotation{}, b.half), a.radius, S(0));
}

}  // namespace trajlut::collision::pairs
