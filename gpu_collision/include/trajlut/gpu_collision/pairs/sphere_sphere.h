#pragma once
// Sphere-sphere signed distance (closed form).
#include "trajlut/gpu_collision/pairs/detail.h"

namespace trajlut::collision::pairs {

// d = |c_B - c_A| - r_A - r_B, n along the centre line.
// Tie-break for coincident centres: n_AB_W = +z of W (d = -(r_A + r_B),
// which is the exact penetration depth in every direction).
template <class S>
TRAJLUT_HD DistanceResult<S> sphere_sphere(const Sphere<S>& a, const Sphere<S>& b) {
  return inflate(point_point(a.center, b.center, Vec3<S>{0, 0, 1}), a.radius, b.radius);
}

}  // namespace trajlut::collision::pairs
