#pragma once
// Sphere-OBB signed distance: point-box signed distance minus the radius
// (exact: the sphere is a point inflated by a ball, see detail.h inflate).
#include "trajlut/gpu_collision/pairs/point_box.h"

namespace trajlut::collision::pairs {

// Tie-breaks: centre inside -> the nearest face (lowest axis on ties, the +
// face when the centre is on the mid-plane), see point_box_local.
template <class S>
TRAJLUT_HD DistanceResult<S> sphere_obb(const Sphere<S>& a, const Obb<S>& b) {
  return inflate(point_box_core(a.center, b.center, b.R, b.half), a.radius, S(0));
}

}  // namespace trajlut::collision::pairs
