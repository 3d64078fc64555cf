#pragma once
// Separating-axis bookkeeping shared by segment-box and box-box.
#include "trajlut/gpu_collision/pairs/detail.h"

namespace trajlut::collision::pairs {

// The axis of least overlap found so far.  overlap = rA + rB - |s| along a
// unit axis u, where s is the projection of (centre of B - centre of A) and
// rA, rB the projection radii: positive = how far B must move along n to
// separate, negative = a proven separation of that size.  n = sign(s) u
// (sign(0) = +1) points from A to B.  id: the caller's index of that axis
// (which features it belongs to), -1 before the first axis.
template <class S>
struct SatBest {
  S overlap;
  Vec3<S> n;
  int id;
};

// Considers axis `axis` (any length).  Axes whose |axis|^2 is not a normal
// number (|axis| < ~1e-19 in float) are skipped: they are the cross
// products of (nearly) parallel edge directions.
// Why that tolerance is enough:
//  * keeping ANY unit direction is safe: every direction's overlap bounds
//    the penetration depth from above (the depth is the minimum over all
//    directions) and a negative overlap along any direction proves
//    separation, so a cross product that is mostly rounding noise still
//    yields a valid, if useless, axis (and its projections are computed
//    explicitly, not with the orthonormality shortcuts that make noisy
//    axes report false separations);
//  * skipping the cross axis of two edges at angle theta drops a "sliver"
//    face of the Minkowski difference of width (edge length) * sin(theta),
//    and the depth through a sliver face is never smaller than through its
//    neighbours minus that width.  Here |axis| = |d| sin(theta) for a
//    segment vector d (segment-box) and sin(theta) for unit box axes
//    (box-box, width 2 h sin(theta)), so the skip costs < 1e-19 * size.
// tests/gpu_collision NearlyParallelEdges checks angles down to 1e-7 and 0.
// proj_radius(u) must return rA(u) + rB(u).
template <class S, class ProjRadius>
TRAJLUT_HD void sat_consider(SatBest<S>& best, Vec3<S> axis, int id, Vec3<S> t_AB, const ProjRadius& proj_radius) {
  if (!normalizable(axis)) return;
  const Vec3<S> u = normalized(axis);
  const S s = dot(u, t_AB);
  const S overlap = proj_radius(u) - abs_s(s);
  if (overlap < best.overlap) best = {overlap, sign_pos(s) * u, id};
}

// e_i x v for a constant i, written out so that no product with a zero
// component is evaluated.
template <class S>
TRAJLUT_HD Vec3<S> cross_unit_axis(int i, Vec3<S> v) {
  if (i == 0) return {S(0), -v.z, v.y};
  if (i == 1) return {v.z, S(0), -v.x};
  return {-v.y, v.x, S(0)};
}

// Tolerance of the certified fast paths (box_box.h, segment_box.h): a
// candidate pair is accepted as the closest pair when its distance exceeds a
// proven lower bound by at most this.  Both numbers carry a few eps * scale
// of rounding (scale = size of the coordinates involved), so 16 eps * scale
// keeps rounding from rejecting exact pairs while the accepted error stays
// at rounding level (double, scale ~4: 1.4e-14).
template <class S>
TRAJLUT_HD S certificate_tol(S scale) {
  return S(16) * ScalarTraits<S>::kEps * scale;
}

}  // namespace trajlut::collision::pairs
