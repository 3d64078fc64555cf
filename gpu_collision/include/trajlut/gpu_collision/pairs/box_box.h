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

// Certified fast path (both regimes).  Box B placed at x_A = t + R_AB x_B
// (the caller passes the touching placement when penetrating); n is the SAT
// axis `id` (0-2: A's faces, 3-5: B's, 6-14: a_i x b_j, i-major), unit,
// from A towards B.  A candidate pair is built from the support features
// of the axis (B's support point along -n against A's face, A's along +n
// against B's face, or the closest points of the two support edges), then
// improved by one alternating projection (a = closest point of A to b,
// b = closest point of B to a: never farther, and it settles the choice
// among tied support points).  Coordinates whose support sign is undecided
// (|n.b_j| <= eps) take the value nearest the other box's centre line.
template <class S>
TRAJLUT_HD ClosestPair<S> box_box_support_pair(int id, Vec3<S> n, Vec3<S> hA, Vec3<S> t, const Mat3<S>& R_AB,
                                               Vec3<S> hB) {
  const S eps = ScalarTraits<S>::kEps;
  const Vec3<S> nB = transpose_mul(R_AB, n);  // n in B's frame
  const Vec3<S> tB = transpose_mul(R_AB, -t);  // A's centre in B's frame
  // B's support point along -n, in B's frame.
  const Vec3<S> cB{abs_s(nB.x) > eps ? -sign_pos(nB.x) * hB.x : clamp_s(tB.x, -hB.x, hB.x),
                   abs_s(nB.y) > eps ? -sign_pos(nB.y) * hB.y : clamp_s(tB.y, -hB.y, hB.y),
                   abs_s(nB.z) > eps ? -sign_pos(nB.z) * hB.z : clamp_s(tB.z, -hB.z, hB.z)};
  Vec3<S> b;
  if (id < 3) {
    b = t + R_AB * cB;
  } else {
    // A's support point along +n (free coordinates nearest B's centre).
    const Vec3<S> cA{abs_s(n.x) > eps ? sign_pos(n.x) * hA.x : clamp_s(t.x, -hA.x, hA.x),
                     abs_s(n.y) > eps ? sign_pos(n.y) * hA.y : clamp_s(t.y, -hA.y, hA.y),
                     abs_s(n.z) > eps ? sign_pos(n.z) * hA.z : clamp_s(t.z, -hA.z, hA.z)};
    if (id < 6) {
      b = t + R_AB * clamp_to_box(transpose_mul(R_AB, cA - t), hB);
    } else {
      // Support edges: A's along axis i through cA, B's along axis j through cB.
      const int i = (id - 6) / 3, j = (id - 6) % 3;
      Vec3<S> a0 = cA, a1 = cA, b0 = cB, b1 = cB;
      a0[i] = -hA[i];
      a1[i] = hA[i];
      b0[j] = -hB[j];
      b1[j] = hB[j];
      b = closest_segment_segment(a0, a1, t + R_AB * b0, t + R_AB * b1).b;
    }
  }
  const Vec3<S> a = clamp_to_box(b, hA);
  b = t + R_AB * clamp_to_box(transpose_mul(R_AB, a - t), hB);
  return {a, b, squared_norm(b - a)};
}

// Cross axis c = a_I x b_J of box_box_core_impl's SAT (I, J constants, so
// no run-time indexing and the GPU compiler keeps everything in registers),
// offered to sat_consider_cross (unnormalised: r = rA + rB - |s|).  c's
// component I is +0 (cross_unit_axis), so the products with it are left out
// of |c|^2, s = c.t and rA = sum_k hA_k |c_k|, and so is B's axis J term of
// rB = sum_m hB_m |b_m.c|, whose b_J.c = b_J.(a_I x b_J) is exactly +-0
// without fused multiply-adds (b_J.c = (+-0 + -(p)) + p with p = the rounded
// product of b_J's other two components).  Leaving out a term that is +0
// (|.| clears the sign, see abs_s) does not change an IEEE sum of
// non-negative terms, and a +-0 term changes s or b_m.c at most in the sign
// of a zero, which |.| and sign_pos ignore: the same bits as the full
// 3-vector formulas (tests/gpu_collision SatCrossAxes).
template <int I, int J, class S>
TRAJLUT_HD void box_box_cross_axis(const Mat3<S>& R_AB, Vec3<S> t, Vec3<S> hA, Vec3<S> hB, SatBest<S>& best) {
  constexpr int k1 = I == 0 ? 1 : 0, k2 = I == 2 ? 1 : 2;  // c's other components, in order
  constexpr int m1 = J == 0 ? 1 : 0, m2 = J == 2 ? 1 : 2;  // B's other axes, in order
  const Vec3<S> c = cross_unit_axis(I, R_AB.col(J));
  const S len2 = c[k1] * c[k1] + c[k2] * c[k2];
  if (!sat_cross_axis_ok(len2)) return;
  const S s = c[k1] * t[k1] + c[k2] * t[k2];
  const S uB1 = R_AB.m[k1][m1] * c[k1] + R_AB.m[k2][m1] * c[k2];  // b_m1.c, as transpose_mul
  const S uB2 = R_AB.m[k1][m2] * c[k1] + R_AB.m[k2][m2] * c[k2];
  const S r = hA[k1] * abs_s(c[k1]) + hA[k2] * abs_s(c[k2]) + hB[m1] * abs_s(uB1) + hB[m2] * abs_s(uB2) -
              abs_s(s);  // = overlap * |c|
  sat_consider_cross(best, r, len2, s, 6 + 3 * I + J);
}

// The SAT of box A (centred at 0, half hA, axis-aligned) against box B
// (x_A = t + R_AB x_B, half hB): the axis of least overlap (id 0-2: A's
// faces, 3-5: B's, 6-14: a_i x b_j, i-major; ties to the lower id, up to
// rounding for the cross axes, see sat.h), unrolled with constant indices
// (no run-time indexed arrays); the axis is kept as an id and rebuilt by the
// caller.  Face axes are unit (B's to rounding), so their projections need
// no normalisation; the cross axes are compared unnormalised (sat.h: no
// square root or division per axis), skipped where |c|^2 is not a normal
// number, and B's box is projected explicitly (no orthonormality shortcut
// for cross axes).
template <class S>
TRAJLUT_HD SatBest<S> box_box_sat(const Mat3<S>& R_AB, Vec3<S> t, Vec3<S> hA, Vec3<S> hB) {
  Mat3<S> absR;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) absR.m[i][j] = abs_s(R_AB.m[i][j]);
  S face = ScalarTraits<S>::kMax, face_s = S(1);
  int face_id = -1;
  for (int i = 0; i < 3; ++i) {
    const S s = t[i];
    const S overlap = hA[i] + (hB.x * absR.m[i][0] + hB.y * absR.m[i][1] + hB.z * absR.m[i][2]) - abs_s(s);
    if (overlap < face) face = overlap, face_s = s, face_id = i;
  }
  for (int j = 0; j < 3; ++j) {
    const S s = dot(R_AB.col(j), t);
    const S overlap = (hA.x * absR.m[0][j] + hA.y * absR.m[1][j] + hA.z * absR.m[2][j]) + hB[j] - abs_s(s);
    if (overlap < face) face = overlap, face_s = s, face_id = 3 + j;
  }
  SatBest<S> best = sat_from_face(face, face_s, face_id);
  box_box_cross_axis<0, 0>(R_AB, t, hA, hB, best);
  box_box_cross_axis<0, 1>(R_AB, t, hA, hB, best);
  box_box_cross_axis<0, 2>(R_AB, t, hA, hB, best);
  box_box_cross_axis<1, 0>(R_AB, t, hA, hB, best);
  box_box_cross_axis<1, 1>(R_AB, t, hA, hB, best);
  box_box_cross_axis<1, 2>(R_AB, t, hA, hB, best);
  box_box_cross_axis<2, 0>(R_AB, t, hA, hB, best);
  box_box_cross_axis<2, 1>(R_AB, t, hA, hB, best);
  box_box_cross_axis<2, 2>(R_AB, t, hA, hB, best);
  return best;
}

// R_AB = RA^T RB (columns: B's axes in A's frame), entry by entry as dot
// products of the columns; for B an AABB (RB = identity) that is RA^T,
// whose entries are RA's without the products (same values up to the sign
// of a zero, see IdentityRotation).
template <class S>
TRAJLUT_HD Mat3<S> rotation_AB(const Mat3<S>& RA, const Mat3<S>& RB) {
  Mat3<S> R_AB;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R_AB.m[i][j] = dot(RA.col(i), RB.col(j));
  return R_AB;
}
template <class S>
TRAJLUT_HD Mat3<S> rotation_AB(const Mat3<S>& RA, IdentityRotation) {
  Mat3<S> R_AB;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R_AB.m[i][j] = RA.m[j][i];
  return R_AB;
}

// Core result of box A against box B, in W.
// Fast path: the candidate pair of box_box_support_pair, accepted when it is
// certified exact to certificate_tol:
//  * separated: every unit direction m gives the lower bound
//    gap(m) = m.t - rA(m) - rB(m) <= distance, and any pair is an upper
//    bound; the pair is accepted when its length exceeds the larger of the
//    SAT gap and its own direction's gap by at most the tolerance;
//  * penetrating: B moved by +depth n touches A; a pair of that placement
//    at distance <= tolerance is a contact (p_A on A, p_B = p_A - depth n).
// Otherwise (edge/vertex-edge contacts whose direction is no SAT axis,
// rounding) the full search closest_box_box_local decides, so the result
// is the exact one either way.
// Degenerate cases: at penetration, and when SAT proves separation but the
// closest pair rounds to distance 0, n is the SAT axis of least overlap
// (ties: A's axes x, y, z, then B's, then the cross products a_i x b_j in
// order i-major; along one axis equal centre projections give n = +axis,
// so coincident congruent boxes give n = +x of A).  Cross axes of (nearly)
// parallel edges are skipped as justified in sat.h.
// kSearch = false is the fast path alone (the GPU's first pass,
// gpu_collision/src/trajectory_kernels.cuh): it returns false, leaving out
// unset, where the certificate fails and the full search would run; with
// kSearch = true it always returns true.  Same operations in the same order
// either way, so a pair the fast path certifies gets the same bits from both.
// RotB: Mat3<S>, or IdentityRotation for B an AABB.
template <bool kSearch, class S, class RotB>
TRAJLUT_HD bool box_box_core_impl(Vec3<S> cA, const Mat3<S>& RA, Vec3<S> hA, Vec3<S> cB, const RotB& RB,
                                  Vec3<S> hB, DistanceResult<S>& out) {
  const Mat3<S> R_AB = rotation_AB(RA, RB);  // columns: B's axes in A's frame
  const Vec3<S> t = transpose_mul(RA, cB - cA);
  const auto radius = [&](Vec3<S> u) {
    const Vec3<S> uB = transpose_mul(R_AB, u);
    return hA.x * abs_s(u.x) + hA.y * abs_s(u.y) + hA.z * abs_s(u.z) + hB.x * abs_s(uB.x) +
           hB.y * abs_s(uB.y) + hB.z * abs_s(uB.z);
  };
  const SatBest<S> best = box_box_sat(R_AB, t, hA, hB);
  S inv_len;
  const S overlap = sat_overlap(best, best.id >= 6, &inv_len);
  Vec3<S> n_axis;
  if (best.id < 3) n_axis = unit_axis<S>(best.id);
  else if (best.id < 6) n_axis = R_AB.col(best.id - 3);
  else n_axis = inv_len * cross_unit_axis((best.id - 6) / 3, R_AB.col((best.id - 6) % 3));
  const Vec3<S> n_sat = sign_pos(best.s) * n_axis;
  const S tol = certificate_tol(max_abs(t) + hA.x + hA.y + hA.z + hB.x + hB.y + hB.z);

  if (overlap < S(0)) {
    ClosestPair<S> cp = box_box_support_pair(best.id, n_sat, hA, t, R_AB, hB);
    S lower = -overlap;
    if (normalizable(cp.b - cp.a)) {
      const Vec3<S> m = normalized(cp.b - cp.a);
      lower = max_s(lower, dot(m, t) - radius(m));
    }
    if (!(sqrt_s(cp.dist2) - lower <= tol)) {
      if constexpr (!kSearch) return false;
      else cp = closest_box_box_local(hA, t, R_AB, hB, n_sat);
    }
    const DistanceResult<S> r = point_point(cp.a, cp.b, n_sat);
    out = {r.distance, cA + RA * r.p_WCa, cA + RA * r.p_WCb, RA * r.n_AB_W};
    return true;
  }
  const S depth = overlap;
  // B moved by +depth n touches A; a contact of that placement gives the witnesses.
  const Vec3<S> shift = depth * n_sat;
  ClosestPair<S> cp = box_box_support_pair(best.id, n_sat, hA, t + shift, R_AB, hB);
  if (!(cp.dist2 <= tol * tol)) {
    if constexpr (!kSearch) return false;
    else cp = closest_box_box_local(hA, t + shift, R_AB, hB, n_sat);
  }
  const Vec3<S> p_A = cp.a;          // on A
  const Vec3<S> p_B = p_A - shift;   // on B, up to rounding
  out = {-depth, cA + RA * p_A, cA + RA * p_B, RA * n_sat};
  return true;
}

template <class S, class RotB>
TRAJLUT_HD DistanceResult<S> box_box_core(Vec3<S> cA, const Mat3<S>& RA, Vec3<S> hA, Vec3<S> cB, const RotB& RB,
                                          Vec3<S> hB) {
  DistanceResult<S> r{};
  box_box_core_impl<true>(cA, RA, hA, cB, RB, hB, r);
  return r;
}

// The fast path alone: false (r unset) where box_box_core would run the full search.
template <class S, class RotB>
TRAJLUT_HD bool box_box_core_fast(Vec3<S> cA, const Mat3<S>& RA, Vec3<S> hA, Vec3<S> cB, const RotB& RB,
                                  Vec3<S> hB, DistanceResult<S>& r) {
  return box_box_core_impl<false>(cA, RA, hA, cB, RB, hB, r);
}

}  // namespace trajlut::collision::pairs
