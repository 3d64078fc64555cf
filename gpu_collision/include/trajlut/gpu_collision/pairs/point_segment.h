#pragma once
// Closest point of a segment to a point, and the point-segment core result.
#include "trajlut/gpu_collision/pairs/detail.h"

namespace trajlut::collision::pairs {

// Parameter t in [0, 1] of the point of segment [a, b] closest to p.
// A zero-length segment (|b - a|^2 not normal) returns t = 0: its only point.
template <class S>
TRAJLUT_HD S closest_param_on_segment(Vec3<S> p, Vec3<S> a, Vec3<S> b) {
  const Vec3<S> ab = b - a;
  if (!normalizable(ab)) return S(0);
  return clamp_s(dot(p - a, ab) / squared_norm(ab), S(0), S(1));
}

// Core result of point p (A) against segment [q0, q1] (B).
// When the closest point is interior (0 < t < 1), p - q is perpendicular to
// the axis in exact arithmetic; its rounding-noise axial component is
// removed so that n is exactly normal to the axis (then p_B lies on the
// capsule surface even when p is very close to the axis).
// Tie-break when p lies on the segment (nearly_coincident): n_AB =
// perpendicular(q1 - q0) (a deterministic unit vector normal to the axis,
// see detail.h; any normal gives the same exact penetration of an inflated
// segment, the axis direction would give a larger one); for a zero-length
// segment that is +z of W, the same as sphere-sphere's tie-break.
template <class S>
TRAJLUT_HD DistanceResult<S> point_segment_core(Vec3<S> p, Vec3<S> q0, Vec3<S> q1) {
  const Vec3<S> d = q1 - q0;
  const S t = closest_param_on_segment(p, q0, q1);
  const Vec3<S> q = q0 + t * d;
  const Vec3<S> pq = (t > S(0) && t < S(1)) ? reject(q - p, d) : q - p;
  if (nearly_coincident(p, q)) return point_point(p, p, perpendicular(d));
  return point_point(p, p + pq, perpendicular(d));
}

}  // namespace trajlut::collision::pairs
