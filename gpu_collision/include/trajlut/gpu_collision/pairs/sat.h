#pragma once
// Separating-axis bookkeeping shared by segment-box and box-box.
#include "trajlut/gpu_collision/pairs/detail.h"

namespace trajlut::collision::pairs {

// The axis of least overlap found so far.  overlap = rA + rB - |s| along a
// unit axis u, where s is the projection of (centre of B - centre of A) and
// rA, rB the projection radii: positive = how far B must move along n to
// separate, negative = a proven separation of that size.  n = sign(s) u
// (sign(0) = +1) points from A to B.
template <class S>
struct SatBest {
  S overlap;
  Vec3<S> n;
};

// Considers axis `axis` (any length).  Axes whose |axis|^2 is not a normal
// number are skipped: they come from (nearly) parallel edge pairs.
// Why that tolerance is enough: including ANY unit direction is safe, since
// every direction's overlap bounds the penetration depth from above (the
// depth is the minimum over all directions) and a negative overlap along any
// direction proves separation; so a cross product that is mostly rounding
// noise still yields a valid (if useless) axis.  Skipping the cross axis of
// two edges at angle theta drops a "sliver" face of the Minkowski difference
// whose width is |edge| sin(theta) = |axis| for unit-length edge directions
// (|axis| times the segment length for a segment direction), and the depth
// through a sliver face is never smaller than through its neighbours minus
// that width; so skipping only below |axis| ~ 1e-19 (float) costs nothing.
// proj_radius(u) must return rA(u) + rB(u).
template <class S, class ProjRadius>
TRAJLUT_HD void sat_consider(SatBest<S>& best, Vec3<S> axis, Vec3<S> t_AB, const ProjRadius& proj_radius) {
  if (!normalizable(axis)) return;
  const Vec3<S> u = normalized(axis);
  const S s = dot(u, t_AB);
  const S overlap = proj_radius(u) - abs_s(s);
  if (overlap < best.overlap) best = {overlap, sign_pos(s) * u};
}

}  // namespace trajlut::collision::pairs
