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

// Closest pair of two segments with its parameters: a = p0 + s (p1 - p0),
// b = q0 + t (q1 - q0).
template <class S>
struct SegmentPair {
  Vec3<S> a, b;
  S dist2, s, t;
};

// The interior stationary point of |p(s) - q(t)|^2 (p(s) = p0 + s dA,
// q(t) = q0 + t dB), solved with the cross-product (Lagrange identity) forms
//   s = (dA x dB).(dB x r) / |dA x dB|^2,  t = (dA x dB).(dA x r) / |dA x dB|^2
// (r = p0 - q0), which avoid the cancellation of a e - b^2 for nearly
// parallel segments.  Returns false when it does not exist (|dA x dB|^2 not
// a normal number: parallel or zero-length) or lies outside [0, 1]^2; then
// the minimum is on the boundary, an endpoint against the other segment.
template <class S>
TRAJLUT_HD bool interior_closest_segment_segment(Vec3<S> p0, Vec3<S> p1, Vec3<S> q0, Vec3<S> q1,
                                                 SegmentPair<S>& out) {
  const Vec3<S> dA = p1 - p0, dB = q1 - q0;
  const Vec3<S> c = cross(dA, dB);
  if (!normalizable(c)) return false;
  const S c2 = squared_norm(c);
  const Vec3<S> r = p0 - q0;
  const S s = dot(c, cross(dB, r)) / c2;
  const S t = dot(c, cross(dA, r)) / c2;
  if (!(s >= S(0) && s <= S(1) && t >= S(0) && t <= S(1))) return false;
  const Vec3<S> a = p0 + s * dA, b = q0 + t * dB;
  out = {a, b, squared_norm(b - a), s, t};
  return true;
}

// Closest points between [p0, p1] and [q0, q1].  Method: the minimum of
// |p(s) - q(t)|^2 over [0, 1]^2 is either the interior stationary point or
// on the boundary s in {0, 1} / t in {0, 1}, i.e. an endpoint against the
// other segment; all five candidates are evaluated and the closest kept
// (ties: first of interior, p0, p1, q0, q1).  Every candidate is a real
// pair of points, so the result is never farther than rounding from the
// true minimum and never NaN.
template <class S>
TRAJLUT_HD SegmentPair<S> closest_segment_segment(Vec3<S> p0, Vec3<S> p1, Vec3<S> q0, Vec3<S> q1) {
  const Vec3<S> dA = p1 - p0, dB = q1 - q0;
  SegmentPair<S> best{p0, p0, ScalarTraits<S>::kMax, S(0), S(0)};
  interior_closest_segment_segment(p0, p1, q0, q1, best);
  const auto consider = [&](S s, S t) {
    const Vec3<S> a = p0 + s * dA, b = q0 + t * dB;
    const S d2 = squared_norm(b - a);
    if (d2 < best.dist2) best = {a, b, d2, s, t};
  };
  consider(S(0), closest_param_on_segment(p0, q0, q1));
  consider(S(1), closest_param_on_segment(p1, q0, q1));
  consider(closest_param_on_segment(q0, p0, p1), S(0));
  consider(closest_param_on_segment(q1, p0, p1), S(1));
  return best;
}

// Core result of segment [p0, p1] (A) against segment [q0, q1] (B).
// Direction: at a pair interior to both segments b - a is parallel to
// dA x dB in exact arithmetic, at a pair interior to one segment it is
// perpendicular to that segment; the rounding-noise components are removed
// so n is exact to rounding of the directions.
// Tie-break when the segments touch or cross (nearly_coincident closest
// points, distance 0): n_AB = normalised dA x dB (the normal of the plane of
// crossing segments: the Minkowski difference of two segments is a flat
// parallelogram, so inflated segments separate fastest along it; swapping A
// and B negates it, which keeps (A, B) / (B, A) consistent); for parallel
// segments perpendicular(dA), or perpendicular(dB) when A has zero length,
// or +z of W when both have zero length (then it is the sphere-sphere
// convention).
template <class S>
TRAJLUT_HD DistanceResult<S> segment_segment_core(Vec3<S> p0, Vec3<S> p1, Vec3<S> q0, Vec3<S> q1) {
  const SegmentPair<S> cp = closest_segment_segment(p0, p1, q0, q1);
  const Vec3<S> dA = p1 - p0, dB = q1 - q0;
  const Vec3<S> c = cross(dA, dB);
  const Vec3<S> fallback =
      normalizable(c) ? normalized(c) : (normalizable(dA) ? perpendicular(dA) : perpendicular(dB));
  if (nearly_coincident(cp.a, cp.b)) return point_point(cp.a, cp.a, fallback);
  const bool inside_A = cp.s > S(0) && cp.s < S(1), inside_B = cp.t > S(0) && cp.t < S(1);
  Vec3<S> ab = cp.b - cp.a;
  if (inside_A && inside_B && normalizable(c)) {
    ab = (dot(ab, c) / squared_norm(c)) * c;
  } else if (inside_A) {
    ab = reject(ab, dA);
  } else if (inside_B) {
    ab = reject(ab, dB);
  }
  return point_point(cp.a, cp.a + ab, fallback);
}

}  // namespace trajlut::collision::pairs
