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

}  // namespace trajlut::collision::pairs
