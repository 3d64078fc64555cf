#pragma once
// AABB-AABB in closed form (both boxes share the world axes).  Per axis k
// the boxes' intervals either overlap (overlap_k = hA_k + hB_k - |t_k| >= 0,
// t = centre of B - centre of A) or leave a gap of -overlap_k.
//  * Separated (some overlap_k < 0): the closest pair takes the facing faces
//    on the separated axes and, on the overlapping axes, any common value;
//    the midpoint of the common interval is used, so that (A, B) and (B, A)
//    give the same witnesses (face-face contacts are not unique).
//  * Penetrating: the depth is min_k overlap_k (SAT: the 9 cross axes are
//    coordinate axes again or vanish), n = sign(t_k) e_k (sign(0) = +1; ties:
//    lowest k), the same axis and tie-breaks as box_box_core with R = I.
//    p_A is on A's face facing B at the midpoints of the common intervals of
//    the other axes, p_B = p_A - depth n is then on B's facing face.
#include "trajlut/gpu_collision/pairs/detail.h"

namespace trajlut::collision::pairs {

template <class S>
TRAJLUT_HD DistanceResult<S> aabb_aabb(const Aabb<S>& a, const Aabb<S>& b) {
  const Vec3<S> t = b.center - a.center;
  S depth = ScalarTraits<S>::kMax;
  int k_min = 0;
  Vec3<S> p_A, p_B;
  for (int k = 0; k < 3; ++k) {
    const S overlap = a.half[k] + b.half[k] - abs_s(t[k]);
    if (overlap < depth) {
      depth = overlap;
      k_min = k;
    }
    const S s = sign_pos(t[k]);
    if (overlap < S(0)) {
      p_A[k] = a.center[k] + s * a.half[k];
      p_B[k] = b.center[k] - s * b.half[k];
    } else {
      const S lo = max_s(a.center[k] - a.half[k], b.center[k] - b.half[k]);
      const S hi = min_s(a.center[k] + a.half[k], b.center[k] + b.half[k]);
      p_A[k] = p_B[k] = S(0.5) * (lo + hi);
    }
  }
  const Vec3<S> n = sign_pos(t[k_min]) * unit_axis<S>(k_min);
  if (depth < S(0)) return point_point(p_A, p_B, n);
  p_A[k_min] = a.center[k_min] + n[k_min] * a.half[k_min];
  return {-depth, p_A, p_A - depth * n, n};
}

}  // namespace trajlut::collision::pairs
