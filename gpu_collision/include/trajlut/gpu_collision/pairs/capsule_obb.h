#pragma once
// Capsule-OBB signed distance: segment-box signed distance (exact, see
// segment_box.h) minus the radius.
#include "trajlut/gpu_collision/pairs/segment_box.h"

namespace trajlut::collision::pairs {

// Tie-breaks: see segment_box_core (zero length -> sphere-OBB).
template <class S>
TRAJLUT_HD DistanceResult<S> capsule_obb(const Capsule<S>& a, const Obb<S>& b) {
  return inflate(segment_box_core(a.p0, a.p1, b.center, b.R, b.half), a.radius, S(0));
}

// The certified fast path alone (the GPU's first pass): false, r unset, where
// the full search would run.
template <class S>
TRAJLUT_HD bool capsule_obb_fast(const Capsule<S>& a, const Obb<S>& b, DistanceResult<S>& r) {
  DistanceResult<S> core;
  if (!segment_box_core_fast(a.p0, a.p1, b.center, b.R, b.half, core)) return false;
  r = inflate(core, a.radius, S(0));
  return true;
}

}  // namespace trajlut::collision::pairs
