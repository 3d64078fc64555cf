#pragma once
// OBB-AABB: box-box with B's rotation = identity, its products left out
// (IdentityRotation, detail.h: R_AB is A's rotation transposed).
#include "trajlut/gpu_collision/pairs/box_box.h"

namespace trajlut::collision::pairs {

template <class S>
TRAJLUT_HD DistanceResult<S> obb_aabb(const Obb<S>& a, const Aabb<S>& b) {
  return box_box_core(a.center, a.R, a.half, b.center, IdentityRotation{}, b.half);
}

// The certified fast path alone (the GPU's first pass): false, r unset, where
// the full search would run.
template <class S>
TRAJLUT_HD bool obb_aabb_fast(const Obb<S>& a, const Aabb<S>& b, DistanceResult<S>& r) {
  return box_box_core_fast(a.center, a.R, a.half, b.center, IdentityRotation{}, b.half, r);
}

}  // namespace trajlut::collision::pairs
