#pragma once
// Point against box, in the box's own frame (box centred at the origin,
// axis-aligned, half extents h >= 0), and the point-box core result in W.
#include "trajlut/gpu_collision/pairs/detail.h"

namespace trajlut::collision::pairs {

template <class S>
TRAJLUT_HD Vec3<S> clamp_to_box(Vec3<S> q, Vec3<S> h) {
  return {clamp_s(q.x, -h.x, h.x), clamp_s(q.y, -h.y, h.y), clamp_s(q.z, -h.z, h.z)};
}

// Vertex i (0..7) of the box: bit k of i set -> +h_k, else -h_k.
template <class S>
TRAJLUT_HD Vec3<S> box_vertex(Vec3<S> h, int i) {
  return {(i & 1) ? h.x : -h.x, (i & 2) ? h.y : -h.y, (i & 4) ? h.z : -h.z};
}

// Edge i (0..11) of the box as two vertex indices: parallel to axis
// k = i / 4, at the signs of the two other axes given by bits 0 and 1 of i.
TRAJLUT_HD void box_edge_vertices(int i, int& v0, int& v1) {
  const int k = i / 4, a = (k + 1) % 3, b = (k + 2) % 3;
  v0 = ((i & 1) << a) | (((i >> 1) & 1) << b);
  v1 = v0 | (1 << k);
}
template <class S>
TRAJLUT_HD void box_edge(Vec3<S> h, int i, Vec3<S>& e0, Vec3<S>& e1) {
  int v0, v1;
  box_edge_vertices(i, v0, v1);
  e0 = box_vertex(h, v0);
  e1 = box_vertex(h, v1);
}

// Signed distance of point q to the box (negative inside), the boundary
// point nearest to q, and the outward unit normal m from the box towards q
// (q = boundary + phi m).  Outside: the clamped point.  Inside or on the
// boundary (within nearly_coincident of it): the nearest face plane k (the exact depth of a point in a
// convex polytope is the distance to the nearest face plane); ties go to the
// lowest axis index and, for q_k == 0, to the + face (so the box centre
// exits through +x of the box).
template <class S>
struct PointBox {
  S phi;
  Vec3<S> boundary;
  Vec3<S> m;
};

template <class S>
TRAJLUT_HD PointBox<S> point_box_local(Vec3<S> q, Vec3<S> h) {
  const Vec3<S> c = clamp_to_box(q, h);
  if (!nearly_coincident(c, q)) {
    const Vec3<S> diff = q - c;
    const S len = norm(diff);
    return {len, c, (S(1) / len) * diff};
  }
  int k = 0;
  S depth = h.x - abs_s(q.x);
  for (int i = 1; i < 3; ++i) {
    const S di = h[i] - abs_s(q[i]);
    if (di < depth) {
      depth = di;
      k = i;
    }
  }
  const S side = sign_pos(q[k]);
  Vec3<S> boundary = q;
  boundary[k] = side * h[k];
  return {-depth, boundary, side * unit_axis<S>(k)};
}

// Core result of point p (A) against box (center, R, half) (B), in W.
// Rot: Mat3<S>, or IdentityRotation for an AABB (detail.h).
template <class S, class Rot>
TRAJLUT_HD DistanceResult<S> point_box_core(Vec3<S> p, Vec3<S> center, const Rot& R, Vec3<S> half) {
  const PointBox<S> pb = point_box_local(transpose_mul(R, p - center), half);
  return {pb.phi, p, center + R * pb.boundary, -(R * pb.m)};
}

}  // namespace trajlut::collision::pairs
