#pragma once
// Result of one signed-distance query between primitive A and primitive B.
#include "trajlut/gpu_collision/vec.h"

namespace trajlut::collision {

template <class S>
struct DistanceResult {
  // Signed distance: separation when apart, minus the penetration depth
  // (shortest separating translation) when overlapping.
  S distance;
  Vec3<S> p_WCa;   // witness point on A, in W
  Vec3<S> p_WCb;   // witness point on B, in W; p_WCb - p_WCa == distance * n_AB_W
  Vec3<S> n_AB_W;  // unit normal from A to B: moving B by +t n raises distance by t
};

// Gradient of the signed distance with respect to a rigid motion of one body,
// as a world-frame twist [v_o; w] taken at the body's reference point o_W
// (the point whose velocity is v_o).  d(distance)/dt = grad . twist.
//   for B: [ n;  (p_B - o) x n ]      for A: [ -n; -(p_A - o) x n ]
template <class S>
struct TwistGradient {
  Vec3<S> linear;
  Vec3<S> angular;
};

template <class S>
TRAJLUT_HD TwistGradient<S> gradient_wrt_B(const DistanceResult<S>& r, Vec3<S> p_WBo) {
  return {r.n_AB_W, cross(r.p_WCb - p_WBo, r.n_AB_W)};
}
template <class S>
TRAJLUT_HD TwistGradient<S> gradient_wrt_A(const DistanceResult<S>& r, Vec3<S> p_WAo) {
  return {-r.n_AB_W, -cross(r.p_WCa - p_WAo, r.n_AB_W)};
}

// Swap roles: the (B, A) query's result from the (A, B) one.
template <class S>
TRAJLUT_HD DistanceResult<S> swapped(const DistanceResult<S>& r) {
  return {r.distance, r.p_WCb, r.p_WCa, -r.n_AB_W};
}

}  // namespace trajlut::collision
