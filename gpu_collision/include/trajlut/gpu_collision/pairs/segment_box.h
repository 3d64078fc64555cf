#pragma once
// Segment against box: the core of capsule-box.  Exact in both regimes:
//  * separated: the closest pair of a segment and a convex polytope is an
//    endpoint against the box, or the segment against one of the box's 12
//    edges (a closest point in a face's interior with the segment's interior
//    needs the segment parallel to that face, and then the distance is also
//    attained where the segment passes over an edge or at an endpoint);
//  * intersecting: the Minkowski difference (box swept along the segment) is
//    a convex polytope whose face normals are the 3 box axes and the 3 cross
//    products (segment direction x box axis), so SAT over those 6 axes gives
//    the exact penetration depth (shortest translation).
// Witness points when intersecting: the box is translated by depth * n
// (touching), the closest pair of segment and translated box is found as in
// the separated case, and p_B is that pair's box point moved back.
#include "trajlut/gpu_collision/pairs/point_box.h"
#include "trajlut/gpu_collision/pairs/sat.h"
#include "trajlut/gpu_collision/pairs/segment_segment.h"

namespace trajlut::collision::pairs {

// Closest pair (unsigned: 0 when they intersect) of segment [q0, q1] and the
// solid box centred at 0 with half extents h, all in the box frame.  a is on
// the segment, b on the box.
template <class S>
TRAJLUT_HD ClosestPair<S> closest_segment_box_local(Vec3<S> q0, Vec3<S> q1, Vec3<S> h) {
  ClosestPair<S> best{q0, clamp_to_box(q0, h), S(0)};
  best.dist2 = squared_norm(best.b - best.a);
  keep_closer(best, q1, clamp_to_box(q1, h));
  // Box vertices against the segment, then the 12 edges' interior
  // stationary points: together with the endpoints above these are all the
  // candidates of the segment-vs-edge distances (an edge's endpoints are box
  // vertices; the segment's endpoints against an edge are never closer than
  // against the whole box).
  const Vec3<S> d = q1 - q0;
  for (int i = 0; i < 8; ++i) {
    const Vec3<S> v = box_vertex(h, i);
    keep_closer(best, q0 + closest_param_on_segment(v, q0, q1) * d, v);
  }
  for (int i = 0; i < 12; ++i) {
    Vec3<S> e0, e1;
    box_edge(h, i, e0, e1);
    SegmentPair<S> cp;
    if (interior_closest_segment_segment(q0, q1, e0, e1, cp) && cp.dist2 < best.dist2)
      best = {cp.a, cp.b, cp.dist2};
  }
  return best;
}

// Certified fast path, see box_box_support_pair: candidate pair (a on the
// segment [q0, q1], b on the box centred at 0 with half extents h) for SAT
// axis `id` (0-2: box faces, 3-5: d x e_k) with unit n from the segment
// towards the box: the segment's support point along +n against the box
// (the endpoint, or for |n.d| <= eps * |d| the point nearest the box
// centre), or the closest points of the segment and the box's support edge
// along -n; then one alternating projection.
template <class S>
TRAJLUT_HD ClosestPair<S> segment_box_support_pair(int id, Vec3<S> n, Vec3<S> q0, Vec3<S> q1, Vec3<S> h) {
  const S eps = ScalarTraits<S>::kEps;
  const Vec3<S> d = q1 - q0;
  Vec3<S> b;
  if (id < 3) {
    const S nd = dot(n, d);
    const Vec3<S> a0 = abs_s(nd) > eps * max_abs(d)
                           ? (nd > S(0) ? q1 : q0)
                           : q0 + closest_param_on_segment(Vec3<S>{0, 0, 0}, q0, q1) * d;
    b = clamp_to_box(a0, h);
  } else {
    const int k = id - 3;
    Vec3<S> e0{n.x > S(0) ? -h.x : h.x, n.y > S(0) ? -h.y : h.y, n.z > S(0) ? -h.z : h.z};
    Vec3<S> e1 = e0;
    e0[k] = -h[k];
    e1[k] = h[k];
    b = closest_segment_segment(q0, q1, e0, e1).b;
  }
  const Vec3<S> a = q0 + closest_param_on_segment(b, q0, q1) * d;
  b = clamp_to_box(a, h);
  return {a, b, squared_norm(b - a)};
}

// Cross axis c = d x e_K of segment_box_core_impl's SAT (K constant, see
// box_box_cross_axis), offered to sat_consider_cross (unnormalised).  c's
// component K is -0, so the products with it are left out of |c|^2,
// s = c.t_AB and the box radius sum_k half_k |c_k|, and so is the segment's
// radius |c.d| / 2: c.d = (d x e_K).d is exactly +-0 without fused
// multiply-adds (+-0 and two opposite rounded products).  Same bits as
// radius(c) - |s| with the full 3-vector formulas, by the argument of
// box_box_cross_axis.
template <int K, class S>
TRAJLUT_HD void segment_box_cross_axis(Vec3<S> d, Vec3<S> t_AB, Vec3<S> half, SatBest<S>& best) {
  constexpr int k1 = K == 0 ? 1 : 0, k2 = K == 2 ? 1 : 2;  // c's other components, in order
  const Vec3<S> c = -cross_unit_axis(K, d);                // = d x e_K
  const S len2 = c[k1] * c[k1] + c[k2] * c[k2];
  if (!sat_cross_axis_ok(len2)) return;
  const S s = c[k1] * t_AB[k1] + c[k2] * t_AB[k2];
  const S r = half[k1] * abs_s(c[k1]) + half[k2] * abs_s(c[k2]) - abs_s(s);  // = overlap * |c|
  sat_consider_cross(best, r, len2, s, 3 + K);
}

// The SAT of a segment (vector d) against the box centred at the origin
// with half extents `half`, t_AB = box centre - segment midpoint: the axis
// of least overlap (id 0-2: the box's faces, 3-5: d x e_k; ties to the lower
// id, up to rounding for the cross axes, see sat.h), with constant indices.
// The box axes are unit, so no normalisation; the cross axes are compared
// unnormalised (sat.h: no square root or division per axis).
template <class S>
TRAJLUT_HD SatBest<S> segment_box_sat(Vec3<S> d, Vec3<S> t_AB, Vec3<S> half) {
  S face = ScalarTraits<S>::kMax, face_s = S(1);
  int face_id = -1;
  for (int k = 0; k < 3; ++k) {
    const S s = t_AB[k];
    const S overlap = S(0.5) * abs_s(d[k]) + half[k] - abs_s(s);
    if (overlap < face) face = overlap, face_s = s, face_id = k;
  }
  SatBest<S> best = sat_from_face(face, face_s, face_id);
  segment_box_cross_axis<0>(d, t_AB, half, best);
  segment_box_cross_axis<1>(d, t_AB, half, best);
  segment_box_cross_axis<2>(d, t_AB, half, best);
  return best;
}

// Core result of segment [p0, p1] (A) against box (center, R, half) (B).
// Fast path as in box_box_core: the candidate of segment_box_support_pair
// is accepted when certified (separated: its length exceeds the larger of
// the SAT gap and its own direction's gap by at most certificate_tol;
// penetrating: it touches within certificate_tol after the shift), else the
// full search closest_segment_box_local decides.
// Degenerate cases: a zero-length segment is the point p0 (point_box_core,
// whose tie-breaks apply); when SAT proves separation but the closest pair
// rounds to distance 0, or at penetration, n is the SAT axis (ties between
// axes: box axes x, y, z first, then the cross axes; along one axis, equal
// centre projections give n = +axis).
// kSearch: as box_box_core_impl (false = fast path alone, returning false
// where the full search would run).  Rot: Mat3<S>, or IdentityRotation for
// an AABB.
template <bool kSearch, class S, class Rot>
TRAJLUT_HD bool segment_box_core_impl(Vec3<S> p0, Vec3<S> p1, Vec3<S> center, const Rot& R, Vec3<S> half,
                                      DistanceResult<S>& out) {
  const Vec3<S> q0 = transpose_mul(R, p0 - center), q1 = transpose_mul(R, p1 - center);
  const Vec3<S> d = q1 - q0;
  if (!normalizable(d)) {
    out = point_box_core(p0, center, R, half);
    return true;
  }
  const Vec3<S> mid = S(0.5) * (q0 + q1);
  // A is the segment (centre mid, radius |u.d|/2), B the box (centre 0).
  const auto radius = [&](Vec3<S> u) {
    return S(0.5) * abs_s(dot(u, d)) + half.x * abs_s(u.x) + half.y * abs_s(u.y) + half.z * abs_s(u.z);
  };
  const Vec3<S> t_AB = -mid;
  const SatBest<S> best = segment_box_sat(d, t_AB, half);
  S inv_len;
  const S overlap = sat_overlap(best, best.id >= 3, &inv_len);
  const Vec3<S> n_axis = best.id < 3 ? unit_axis<S>(best.id) : inv_len * -cross_unit_axis(best.id - 3, d);
  const Vec3<S> n_sat = sign_pos(best.s) * n_axis;
  const S tol = certificate_tol(max_abs(q0) + max_abs(q1) + half.x + half.y + half.z);

  if (overlap < S(0)) {
    ClosestPair<S> cp = segment_box_support_pair(best.id, n_sat, q0, q1, half);
    S lower = -overlap;
    if (normalizable(cp.b - cp.a)) {
      const Vec3<S> m = normalized(cp.b - cp.a);
      lower = max_s(lower, dot(m, t_AB) - radius(m));
    }
    if (!(sqrt_s(cp.dist2) - lower <= tol)) {
      if constexpr (!kSearch) return false;
      else cp = closest_segment_box_local(q0, q1, half);
    }
    const DistanceResult<S> r = point_point(cp.a, cp.b, n_sat);
    out = {r.distance, center + R * r.p_WCa, center + R * r.p_WCb, R * r.n_AB_W};
    return true;
  }
  const S depth = overlap;
  // Moving the box by +depth n touches: in the box frame the segment moves by -depth n.
  const Vec3<S> shift = depth * n_sat;
  ClosestPair<S> cp = segment_box_support_pair(best.id, n_sat, q0 - shift, q1 - shift, half);
  if (!(cp.dist2 <= tol * tol)) {
    if constexpr (!kSearch) return false;
    else cp = closest_segment_box_local(q0 - shift, q1 - shift, half);
  }
  const Vec3<S> p_B = cp.b;           // on the box
  const Vec3<S> p_A = p_B + shift;    // on the segment, up to rounding
  out = {-depth, center + R * p_A, center + R * p_B, R * n_sat};
  return true;
}

template <class S, class Rot>
TRAJLUT_HD DistanceResult<S> segment_box_core(Vec3<S> p0, Vec3<S> p1, Vec3<S> center, const Rot& R, Vec3<S> half) {
  DistanceResult<S> r{};
  segment_box_core_impl<true>(p0, p1, center, R, half, r);
  return r;
}

// The fast path alone: false (r unset) where segment_box_core would run the full search.
template <class S, class Rot>
TRAJLUT_HD bool segment_box_core_fast(Vec3<S> p0, Vec3<S> p1, Vec3<S> center, const Rot& R, Vec3<S> half,
                                      DistanceResult<S>& r) {
  return segment_box_core_impl<false>(p0, p1, center, R, half, r);
}

}  // namespace trajlut::collision::pairs
