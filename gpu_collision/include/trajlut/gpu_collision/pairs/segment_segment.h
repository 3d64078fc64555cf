#pragma once
// Closest points between two segments, and the segment-segment core result.
#include "trajlut/gpu_collision/pairs/point_segment.h"

namespace trajlut::collision::pairs {

// A closest pair: a on the first set, b on the second, dist2 = |b - a|^2.
template <class S>
struct ClosestPair {
  Vec3<S> a, b;
  S dist2;
};

template <class S>
TRAJLUT_HD void keep_closer(ClosestPair<S>& best, Vec3<S> a, Vec3<S> b) {
  const S d2 = squared_norm(b - a);
  if (d2 < best.dist2) best = {a, b, d2};
}

// Closest points between [p0, p1] and [q0, q1].  Method: the minimum of
// |p(s) - q(t)|^2 over [0, 1]^2 is either the interior stationary point or
// on the boundary s in {0, 1} / t in {0, 1}, i.e. an endpoint against the
// other segment; all five candidates are evaluated and the closest kept
// (ties: first of interior, p0, p1, q0, q1).  The interior point is solved
// with the cross-product (Lagrange identity) forms
//   s = (dA x dB).(dB x r) / |dA x dB|^2,  t = (dA x dB).(dA x r) / |dA x dB|^2
// (r = p0 - q0), which avoid the cancellation of a e - b^2 for nearly
// parallel segments; it is skipped when |dA x dB|^2 is not a normal number
// (parallel or zero-length segments), where a boundary candidate attains the
// minimum.  Every candidate is a real pair of points, so the result is never
// farther than rounding from the true minimum and never NaN.
template <class S>
TRAJLUT_HD ClosestPair<S> closest_segment_segment(Vec3<S> p0, Vec3<S> p1, Vec3<S> q0, Vec3<S> q1) {
  const Vec3<S> dA = p1 - p0, dB = q1 - q0;
  ClosestPair<S> best{p0, p0, S(0)};
  bool have = false;
  const Vec3<S> c = cross(dA, dB);
  if (normalizable(c)) {
    const S c2 = squared_norm(c);
    const Vec3<S> r = p0 - q0;
    const S s = dot(c, cross(dB, r)) / c2;
    const S t = dot(c, cross(dA, r)) / c2;
    if (s >= S(0) && s <= S(1) && t >= S(0) && t <= S(1)) {
      const Vec3<S> a = p0 + s * dA, b = q0 + t * dB;
      best = {a, b, squared_norm(b - a)};
      have = true;
    }
  }
  const Vec3<S> b0 = q0 + closest_param_on_segment(p0, q0, q1) * dB;
  if (!have) best = {p0, b0, squared_norm(b0 - p0)};
  else keep_closer(best, p0, b0);
  keep_closer(best, p1, q0 + closest_param_on_segment(p1, q0, q1) * dB);
  keep_closer(best, p0 + closest_param_on_segment(q0, p0, p1) * dA, q0);
  keep_closer(best, p0 + closest_param_on_segment(q1, p0, p1) * dA, q1);
  return best;
}

// Core result of segment [p0, p1] (A) against segment [q0, q1] (B).
// Tie-break when the segments touch or cross (distance 0): n_AB =
// normalised dA x dB (the normal of the plane of crossing segments: the
// Minkowski difference of two segments is a flat parallelogram, so inflated
// segments separate fastest along it; swapping A and B negates it, which
// keeps (A, B) / (B, A) consistent); for parallel segments
// perpendicular(dA), or perpendicular(dB) when A has zero length, or +z of W
// when both have zero length (then it is the sphere-sphere convention).
template <class S>
TRAJLUT_HD DistanceResult<S> segment_segment_core(Vec3<S> p0, Vec3<S> p1, Vec3<S> q0, Vec3<S> q1) {
  const ClosestPair<S> cp = closest_segment_segment(p0, p1, q0, q1);
  const Vec3<S> dA = p1 - p0, dB = q1 - q0;
  const Vec3<S> c = cross(dA, dB);
  const Vec3<S> fallback =
      normalizable(c) ? normalized(c) : (normalizable(dA) ? perpendicular(dA) : perpendicular(dB));
  return point_point(cp.a, cp.b, fallback);
}

}  // namespace trajlut::collision::pairs
