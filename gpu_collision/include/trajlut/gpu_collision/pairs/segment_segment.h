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
  S s_lines;  // the lines' closest approach on A, clamped to [0, 1] (s before the projections)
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
  out = {a, b, squared_norm(b - a), s, t, s};  // interior: the lines' closest approach is s itself
  return true;
}

// What closest_segment_segment and segment_segment_core share for segments
// p(s) = p0 + s dA and q(t) = q0 + t dB: the directions, c = dA x dB, their
// squared lengths, and the reciprocals of those (finite even for the
// smallest normal number; only used where their argument is normal, so one
// division serves every projection onto that direction).
template <class S>
struct SegmentAxes {
  Vec3<S> dA, dB, c;
  S a, e, c2;              // |dA|^2, |dB|^2, |c|^2
  S inv_a, inv_e, inv_c2;  // 1 / each
};
template <class S>
TRAJLUT_HD SegmentAxes<S> segment_axes(Vec3<S> p0, Vec3<S> p1, Vec3<S> q0, Vec3<S> q1) {
  const Vec3<S> dA = p1 - p0, dB = q1 - q0;
  const Vec3<S> c = cross(dA, dB);
  const S a = squared_norm(dA), e = squared_norm(dB), c2 = squared_norm(c);
  return {dA, dB, c, a, e, c2, S(1) / a, S(1) / e, S(1) / c2};
}

// Closest points between [p0, p1] and [q0, q1] by clamped parameters
// (Ericson, Real-Time Collision Detection 5.1.9): s0 = the lines' closest
// approach clamped to [0, 1], t = the closest point of B to p(s0) clamped,
// s = the closest point of A to q(t) clamped.  |p(s) - q(t)|^2 is a convex
// quadratic over [0, 1]^2, and this sequence lands on its minimum: when
// q(t) is not clamped, (s0, t) is optimal (min over t of the distance is
// convex in s with its minimum at the unclamped s0), and re-projecting A
// returns s0; when t is clamped, the minimum lies on that edge of the
// square, where the last projection finds it.  Robustness:
//  * s0 from the cross-product (Lagrange identity) form
//      s0 = (dA x dB).(dB x r) / |dA x dB|^2   (r = p0 - q0)
//    instead of (b f - c e) / (a e - b^2), which cancels for nearly
//    parallel segments; its error then only moves s along a valley where
//    the distance changes by sin(angle) per unit, see the NearlyParallel
//    tests;
//  * parallel segments (|dA x dB|^2 not a normal number): s0 = 0, then
//    the two projections give a closest pair of the overlap or the nearest
//    endpoints (the minimum is not unique; this one is deterministic);
//  * a zero-length segment (|d|^2 not normal) has parameter 0: its point.
// Three divisions (the reciprocals of segment_axes) and no candidate list:
// every step is a select, so the CPU lane twin (closest_segment_segment_v,
// flat_cpu_lanes.h) is branch-free.  Both points always lie on
// their segments, so the result is never farther than rounding from the
// true minimum and never NaN.
template <class S>
TRAJLUT_HD SegmentPair<S> closest_on_segments(const SegmentAxes<S>& ax, Vec3<S> p0, Vec3<S> q0) {
  const S min_normal = ScalarTraits<S>::kMinNormal;
  const Vec3<S> r = p0 - q0;
  const S b = dot(ax.dA, ax.dB), rA = dot(ax.dA, r), rB = dot(ax.dB, r);
  const S s_line = ax.c2 > min_normal ? dot(ax.c, cross(ax.dB, r)) * ax.inv_c2 : S(0);
  const S s0 = clamp_s(s_line, S(0), S(1));
  const S t = ax.e > min_normal ? clamp_s((b * s0 + rB) * ax.inv_e, S(0), S(1)) : S(0);
  const S s = ax.a > min_normal ? clamp_s((b * t - rA) * ax.inv_a, S(0), S(1)) : S(0);
  const Vec3<S> pa = p0 + s * ax.dA, pb = q0 + t * ax.dB;
  return {pa, pb, squared_norm(pb - pa), s, t, s0};
}
template <class S>
TRAJLUT_HD SegmentPair<S> closest_segment_segment(Vec3<S> p0, Vec3<S> p1, Vec3<S> q0, Vec3<S> q1) {
  return closest_on_segments(segment_axes(p0, p1, q0, q1), p0, q0);
}

// Core result of segment [p0, p1] (A) against segment [q0, q1] (B).
// Direction: at a pair interior to both segments b - a is parallel to
// dA x dB in exact arithmetic, at a pair interior to one segment it is
// perpendicular to that segment; the rounding-noise components are removed
// (projected onto dA x dB, or rejected from dA / dB) so n is exact to
// rounding of the directions.  dA x dB is trusted as a direction only when
// the segments cross at sin^2(angle) > eps (crossing_axis_ok): its rounding
// error is eps / sin(angle) of its length, so for more nearly parallel
// segments it is noise, and the pair is cleaned by rejecting dA (or dB)
// alone, which the exact b - a is perpendicular to.  An interior parameter
// implies a normal |d|^2 (a zero-length segment has parameter 0), so the
// reciprocal used is finite.
// Tie-break when the segments touch or cross (the cleaned closest points
// nearly_coincident, distance 0): n_AB = normalised dA x dB (the normal of
// the plane of crossing segments: the Minkowski difference of two segments
// is a flat parallelogram, so inflated segments separate fastest along it;
// swapping A and B negates it, which keeps (A, B) / (B, A) consistent); for
// (nearly) parallel segments perpendicular(dA), or perpendicular(dB) when A has zero
// length, or +z of W when both have zero length (then it is the
// sphere-sphere convention).
template <class S>
TRAJLUT_HD bool crossing_axis_ok(const SegmentAxes<S>& ax) {
  return ax.c2 > ScalarTraits<S>::kMinNormal && ax.c2 > ScalarTraits<S>::kEps * (ax.a * ax.e);
}
template <class S>
TRAJLUT_HD DistanceResult<S> segment_segment_core(Vec3<S> p0, Vec3<S> p1, Vec3<S> q0, Vec3<S> q1) {
  const SegmentAxes<S> ax = segment_axes(p0, p1, q0, q1);
  const SegmentPair<S> cp = closest_on_segments(ax, p0, q0);
  const bool inside_A = cp.s > S(0) && cp.s < S(1), inside_B = cp.t > S(0) && cp.t < S(1);
  const bool c_ok = crossing_axis_ok(ax);
  // u: the direction of the noise removed (c when both are interior, else
  // the interior one's); with neither interior the factor is 0 and ab stays.
  // Both are interior only when the lines' closest approach is inside A too:
  // when it is clamped to an end of A, the projection back onto A returns
  // that end in exact arithmetic (s_lines sin^2(angle) beyond it), but for
  // nearly parallel segments rounding can leave s a few ulps inside, and
  // keeping ab along c would then give the lines' distance instead of the
  // end's (test SegmentSegment.NearlyParallelLinesMeetJustOutsideA).
  const Vec3<S> ab = cp.b - cp.a;
  const bool along_c = inside_B && c_ok && cp.s_lines > S(0) && cp.s_lines < S(1);
  const Vec3<S> u = inside_A ? (along_c ? ax.c : ax.dA) : ax.dB;
  const S inv = inside_A ? (along_c ? ax.inv_c2 : ax.inv_a) : (inside_B ? ax.inv_e : S(0));
  const S k = dot(ab, u) * inv;
  const Vec3<S> rejected = ab - k * u;
  const Vec3<S> b = cp.a + (inside_A && along_c ? k * u : rejected);
  if (nearly_coincident(cp.a, b, max_abs(ax.dA) + max_abs(ax.dB))) {
    const Vec3<S> w = c_ok ? ax.c : perpendicular_direction(ax.a > ScalarTraits<S>::kMinNormal ? ax.dA : ax.dB);
    return {S(0), cp.a, cp.a, unit_or_z(w)};
  }
  const Vec3<S> d = b - cp.a;
  const S len = norm(d);
  return {len, cp.a, b, (S(1) / len) * d};
}

}  // namespace trajlut::collision::pairs
