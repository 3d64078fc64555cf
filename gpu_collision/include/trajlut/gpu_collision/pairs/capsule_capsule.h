#pragma once
// Capsule-capsule signed distance: segment-segment distance minus both
// radii.  Exact also when overlapping: the Minkowski difference of two
// segments is a flat parallelogram (zero volume in 3-D), so crossing
// segments have zero penetration depth and the inflated sets penetrate by
// exactly r_A + r_B - segdist.
#include "trajlut/gpu_collision/pairs/segment_segment.h"

namespace trajlut::collision::pairs {

// Tie-breaks (segments touching/crossing, parallel, zero length): see
// segment_segment_core.
template <class S>
TRAJLUT_HD DistanceResult<S> capsule_capsule(const Capsule<S>& a, const Capsule<S>& b) {
  return inflate(segment_segment_core(a.p0, a.p1, b.p0, b.p1), a.radius, b.radius);
}

}  // namespace trajlut::collision::pairs
