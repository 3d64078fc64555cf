#pragma once
// AABB-AABB: box-box with both rotations = identity (the 9 cross axes are
// then parallel pairs or coordinate axes again; they change nothing).
#include "trajlut/gpu_collision/pairs/box_box.h"

namespace trajlut::collision::pairs {

template <class S>
TRAJLUT_HD DistanceResult<S> aabb_aabb(const Aabb<S>& a, const Aabb<S>& b) {
  return box_box_core(a.center, Mat3<S>::identity(), a.half, b.center, Mat3<S>::identity(), b.half);
}

}  // namespace trajlut::collision::pairs
