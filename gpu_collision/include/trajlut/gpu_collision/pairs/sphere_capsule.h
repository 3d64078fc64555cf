#pragma once
// Sphere-capsule signed distance: point-segment distance minus both radii,
// exact because the capsule is a segment inflated by a ball.
#include "trajlut/gpu_collision/pairs/point_segment.h"

namespace trajlut::collision::pairs {

// Tie-break when the sphere centre lies on the capsule axis: see
// point_segment_core (n perpendicular to the axis; +z for zero length).
template <class S>
TRAJLUT_HD DistanceResult<S> sphere_capsule(const Sphere<S>& a, const Capsule<S>& b) {
  return inflate(point_segment_core(a.center, b.p0, b.p1), a.radius, b.radius);
}

}  // namespace trajlut::collision::pairs
