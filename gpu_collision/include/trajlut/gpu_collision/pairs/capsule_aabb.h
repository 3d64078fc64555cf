#pragma once
// Capsule-AABB: the capsule-OBB computation with R = identity.
#include "trajlut/gpu_collision/pairs/segment_box.h"

namespace trajlut::collision::pairs {

template <class S>
TRAJLUT_HD DistanceResult<S> capsule_aabb(const Capsule<S>& a, const Aabb<S>& b) {
  return inflate(segment_box_core(a.p0, a.p1, b.center, Mat3<S>::identity(), b.half), a.radius, S(0));
}

}  // namespace trajlut::collision::pairs
