#pragma once
// Capsule-AABB: the capsule-OBB computation with R = identity, its products
// left out (IdentityRotation, detail.h).
#include "trajlut/gpu_collision/pairs/segment_box.h"

namespace trajlut::collision::pairs {

template <class S>
TRAJLUT_HD DistanceResult<S> capsule_aabb(const Capsule<S>& a, const Aabb<S>& b) {
  return inflate(segment_box_core(a.p0, a.p1, b.center, IdentityRotation{}, b.half), a.radius, S(0));
}

// The certified fast path alone (the GPU's first pass): false, r unset, where
// the full search would run.
template <class S>
TRAJLUT_HD bool capsule_aabb_fast(const Capsule<S>& a, const Aabb<S>& b, DistanceResult<S>& r) {
  DistanceResult<S> core;
  if (!segment_box_core_fast(a.p0, a.p1, b.center, IdentityRotation{}, b.half, core)) return false;
  r = inflate(core, a.radius, S(0));
  return true;
}

}  // namespace trajlut::collision::pairs
