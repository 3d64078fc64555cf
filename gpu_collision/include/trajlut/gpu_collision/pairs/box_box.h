#pragma once
// Box against box (oriented boxes; an AABB is a box with R = identity).
//  * Penetration: exact by the separating-axis theorem over the 15 axes
//    (3 + 3 face normals, 9 edge-edge cross products): they are all the face
//    normals of the Minkowski difference, so the least overlap is the
//    penetration depth and its axis the separating direction.
//  * Separation: exact as the minimum over the 8 + 8 vertex-vs-box and the
//    12 x 12 edge-edge distances (the closest pair of two convex polytopes
//    is vertex-face, edge-edge, or a parallel contact that contains one of
//    those at the same distance); of the edge pairs only interior
//    stationary points need computing, and most pairs are skipped by a slab
//    bound, see closest_box_box_local.
// Everything is computed in A's frame, where A is axis-aligned at the
// origin, so A's vertices, edges and axes are exact.
#include "trajlut/gpu_collision/pairs/point_box.h"
#include "trajlut/gpu_collision/pairs/sat.h"
#include "trajlut/gpu_collision/pairs/segment_segment.h"

namespace trajlut::collision::pairs {

// Closest pair (unsigned: 0 when they intersect) of box A (centred at 0, half
// hA, axis-aligned) and box B (x_A = t + R_AB x_B, half hB), in A's frame.
// u: any unit vector pointing from A towards B (used only to skip edge
// pairs that provably cannot improve the result; a poor u costs time, not
// accuracy).
template <class S>
TRAJLUT_HD ClosestPair<S> closest_box_box_local(Vec3<S> hA, Vec3<S> t, const Mat3<S>& R_AB, Vec3<S> hB,
                                                Vec3<S> u) {
  Vec3<S> vA[8], vB[8];  // vertices of A and of B, in A's frame
  for (int i = 0; i < 8; ++i) {
    vA[i] = box_vertex(hA, i);
    vB[i] = t + R_AB * box_vertex(hB, i);
  }
  ClosestPair<S> best{vA[0], vB[0], ScalarTraits<S>::kMax};
  for (int i = 0; i < 8; ++i) {
    keep_closer(best, clamp_to_box(vB[i], hA), vB[i]);
    const Vec3<S> w_B = transpose_mul(R_AB, vA[i] - t);
    keep_closer(best, vA[i], t + R_AB * clamp_to_box(w_B, hB));
  }
  // Edge pairs: only their interior stationary points.  Every boundary
  // candidate of an edge pair is a box vertex against an edge of the other
  // box, never closer than that vertex against the whole other box, which
  // is already a candidate above.  A pair is skipped when it provably cannot
  // beat the best pair so far: for points x on edge a and y on edge b,
  // |y - x| >= u.(y - x) >= min_b u.y - max_a u.x (the slab gap along u),
  // so a gap >= the best distance means no improvement; the result is
  // unchanged, only cheaper.
  S uA[8], uB[8];
  for (int i = 0; i < 8; ++i) {
    uA[i] = dot(u, vA[i]);
    uB[i] = dot(u, vB[i]);
  }
  S best_d = sqrt_s(best.dist2);
  for (int i = 0; i < 12; ++i) {
    int a0, a1;
    box_edge_vertices(i, a0, a1);
    const S top_a = max_s(uA[a0], uA[a1]);
    for (int j = 0; j < 12; ++j) {
      int b0, b1;
      box_edge_vertices(j, b0, b1);
      if (min_s(uB[b0], uB[b1]) - top_a >= best_d) continue;
      SegmentPair<S> cp;
      if (interior_closest_segment_segment(vA[a0], vA[a1], vB[b0], vB[b1], cp) && cp.dist2 < best.dist2) {
        best = {cp.a, cp.b, cp.dist2};
        best_d = sqrt_s(best.dist2);
      }
    }
  }
  return best;
}

// Core result of box A against box B, in W.
// Degenerate cases: at penetration, and when SAT proves separation but the
// closest pair rounds to distance 0, n is the SAT axis of least overlap
// (ties: A's axes x, y, z, then B's, then the cross products a_i x b_j in
// order i-major; along one axis equal centre projections give n = +axis,
// so coincident congruent boxes give n = +x of A).  Cross axes of (nearly)
// parallel edges are skipped as justified in sat.h.
template <class S>
TRAJLUT_HD DistanceResult<S> box_box_core(Vec3<S> cA, const Mat3<S>& RA, Vec3<S> hA, Vec3<S> cB,
                                          const Mat3<S>& RB, Vec3<S> hB) {
  Mat3<S> R_AB;  // columns: B's axes in A's frame
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R_AB.m[i][j] = dot(RA.col(i), RB.col(j));
  const Vec3<S> t = transpose_mul(RA, cB - cA);
  const Vec3<S> b[3] = {R_AB.col(0), R_AB.col(1), R_AB.col(2)};
  const auto radius = [&](Vec3<S> u) {
    return hA.x * abs_s(u.x) + hA.y * abs_s(u.y) + hA.z * abs_s(u.z) + hB.x * abs_s(dot(u, b[0])) +
           hB.y * abs_s(dot(u, b[1])) + hB.z * abs_s(dot(u, b[2]));
  };
  SatBest<S> sat{ScalarTraits<S>::kMax, Vec3<S>{1, 0, 0}};  // replaced by the first axis
  for (int i = 0; i < 3; ++i) sat_consider(sat, unit_axis<S>(i), t, radius);
  for (int j = 0; j < 3; ++j) sat_consider(sat, b[j], t, radius);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) sat_consider(sat, cross(unit_axis<S>(i), b[j]), t, radius);

  if (sat.overlap < S(0)) {
    const ClosestPair<S> cp = closest_box_box_local(hA, t, R_AB, hB, sat.n);
    const DistanceResult<S> r = point_point(cp.a, cp.b, sat.n);
    return {r.distance, cA + RA * r.p_A_W, cA + RA * r.p_B_W, RA * r.n_AB_W};
  }
  const S depth = sat.overlap;
  // B moved by +depth n touches A; its closest pair with A gives the contact.
  const Vec3<S> shift = depth * sat.n;
  const ClosestPair<S> cp = closest_box_box_local(hA, t + shift, R_AB, hB, sat.n);
  const Vec3<S> p_A = cp.a;          // on A
  const Vec3<S> p_B = p_A - shift;   // on B, up to rounding
  return {-depth, cA + RA * p_A, cA + RA * p_B, RA * sat.n};
}

}  // namespace trajlut::collision::pairs
