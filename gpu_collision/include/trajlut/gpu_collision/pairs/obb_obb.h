#pragma once
// OBB-OBB signed distance: exact SAT penetration / exact feature-pair
// separation, see box_box.h.
#include "trajlut/gpu_collision/pairs/box_box.h"

namespace trajlut::collision::pairs {

template <class S>
TRAJLUT_HD DistanceResult<S> obb_obb(const Obb<S>& a, const Obb<S>& b) {
  return box_box_core(a.center, a.R, a.half, b.center, b.R, b.half);
}

// The certified fast path alone (the GPU's first pass): false, r unset, where
// the full search would run.
template <class S>
TRAJLUT_HD bool obb_obb_fast(const Obb<S>& a, const Obb<S>& b, DistanceResult<S>& r) {
  return box_box_core_fast(a.center, a.R, a.half, b.center, b.R, b.half, r);
}

}  // namespace trajlut::collision::pairs
