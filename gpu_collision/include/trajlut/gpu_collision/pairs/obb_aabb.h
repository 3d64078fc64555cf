#pragma once
// OBB-AABB: box-box with B's rotation = identity.
#include "trajlut/gpu_collision/pairs/box_box.h"

namespace trajlut::collision::pairs {

template <class S>
TRAJLUT_HD DistanceResult<S> obb_aabb(const Obb<S>& a, const Aabb<S>& b) {
  return box_box_core(a.center, a.R, a.half, b.center, Mat3<S>::identity(), b.half);
}

}  // namespace trajlut::collision::pairs
