#pragma once
// Shared helpers of the gpu_collision math tests: random primitives and poses
// (fixed seeds), rigid transforms of primitives, scalar casts, and
// brute-force references written independently of the pair code (textbook
// point-to-primitive distances, support functions, hull facet and triangle
// enumeration) so that the checks do not reuse the code under test.
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "trajlut/gpu_collision/signed_distance.h"

namespace trajlut::collision::test {

using V = Vec3<double>;
using M = Mat3<double>;

inline M rotation_from_quaternion(double w, double x, double y, double z) {
  const double n = std::sqrt(w * w + x * x + y * y + z * z);
  w /= n, x /= n, y /= n, z /= n;
  return {{{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
           {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
           {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}}};
}
// Rotation by angle about a unit axis (Rodrigues).
inline M rotation_axis_angle(V axis, double angle) {
  const double n = norm(axis);
  const double s = std::sin(angle / 2) / n;
  return rotation_from_quaternion(std::cos(angle / 2), axis.x * s, axis.y * s, axis.z * s);
}

// A fixed, arbitrary (non-identity) rigid transform for the named configurations.
inline Pose<double> arbitrary_pose() {
  return {rotation_axis_angle({0.3, -0.5, 0.81}, 1.234), {0.7, -1.9, 2.3}};
}
// A rigid transform that keeps axis-aligned boxes axis-aligned: 90 deg about
// z then 90 deg about x (a signed permutation, exact in floating point).
inline Pose<double> axis_preserving_pose() {
  return {{{{0, -1, 0}, {0, 0, -1}, {1, 0, 0}}}, {0.7, -1.9, 2.3}};
}

// Rigid transform X applied to primitives (their geometry moves, sizes stay).
inline Sphere<double> transformed(const Pose<double>& X, const Sphere<double>& s) { return {X * s.center, s.radius}; }
inline Capsule<double> transformed(const Pose<double>& X, const Capsule<double>& c) {
  return {X * c.p0, X * c.p1, c.radius};
}
inline Obb<double> transformed(const Pose<double>& X, const Obb<double>& b) { return {X * b.center, X.R * b.R, b.half}; }
// Only valid for X.R a signed permutation: the half extents permute.
inline Aabb<double> transformed(const Pose<double>& X, const Aabb<double>& b) {
  V h{0, 0, 0};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (X.R.m[i][j] != 0) h[i] = b.half[j];
  return {X * b.center, h};
}

inline Obb<double> as_obb(const Aabb<double>& b) { return {b.center, M::identity(), b.half}; }

// Rotations with exact zeros: the 48 signed axis permutations (6 permutations
// x 8 sign patterns; -0 where a negated zero falls), for the SAT tests' exactly
// parallel and exactly perpendicular edges.
inline std::vector<M> axis_rotations() {
  std::vector<M> out;
  const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (const auto& p : perms)
    for (int signs = 0; signs < 8; ++signs) {
      M R;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) R.m[i][j] = ((signs >> i) & 1 ? -1.0 : 1.0) * (p[i] == j ? 1.0 : 0.0);
      out.push_back(R);
    }
  return out;
}

// Scalar casts of the primitives (double -> float for the float-vs-double tests).
template <class T> Vec3<T> cast(V v) { return {T(v.x), T(v.y), T(v.z)}; }
template <class T> Mat3<T> cast(const M& R) {
  Mat3<T> o;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) o.m[i][j] = T(R.m[i][j]);
  return o;
}
template <class T> Sphere<T> cast(const Sphere<double>& s) { return {cast<T>(s.center), T(s.radius)}; }
template <class T> Capsule<T> cast(const Capsule<double>& c) { return {cast<T>(c.p0), cast<T>(c.p1), T(c.radius)}; }
template <class T> Obb<T> cast(const Obb<double>& b) { return {cast<T>(b.center), cast<T>(b.R), cast<T>(b.half)}; }
template <class T> Aabb<T> cast(const Aabb<double>& b) { return {cast<T>(b.center), cast<T>(b.half)}; }
inline V to_double(Vec3<float> v) { return {v.x, v.y, v.z}; }
inline V to_double(V v) { return v; }
// Double copy of a float primitive (so the double reference sees exactly the float input).
inline Sphere<double> widen(const Sphere<float>& s) { return {to_double(s.center), s.radius}; }
inline Capsule<double> widen(const Capsule<float>& c) { return {to_double(c.p0), to_double(c.p1), c.radius}; }
inline Obb<double> widen(const Obb<float>& b) {
  M R;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R.m[i][j] = b.R.m[i][j];
  return {to_double(b.center), R, to_double(b.half)};
}
inline Aabb<double> widen(const Aabb<float>& b) { return {to_double(b.center), to_double(b.half)}; }
template <class T> T widen(const T& double_shape) { return double_shape; }

// ---------------------------------------------------------------- random
struct Rng {
  std::mt19937_64 gen;
  explicit Rng(unsigned long long seed) : gen(seed) {}
  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(gen); }
  V vec(double lo, double hi) { return {uniform(lo, hi), uniform(lo, hi), uniform(lo, hi)}; }
  V unit() {
    std::normal_distribution<double> n(0, 1);
    for (;;) {
      const V v{n(gen), n(gen), n(gen)};
      if (norm(v) > 1e-3) return (1 / norm(v)) * v;
    }
  }
  M rotation() {
    std::normal_distribution<double> n(0, 1);
    return rotation_from_quaternion(n(gen), n(gen), n(gen), n(gen));
  }
  Pose<double> pose() { return {rotation(), vec(-3, 3)}; }
};

// Primitives with centres in a cube of side 3 and sizes 0.05..1.2, so that
// about half of the random pairs overlap.
inline Sphere<double> random_sphere(Rng& r) { return {r.vec(-1.5, 1.5), r.uniform(0.05, 1.0)}; }
inline Capsule<double> random_capsule(Rng& r) {
  const V c = r.vec(-1.5, 1.5), axis = r.unit();
  const double half = r.uniform(0.05, 1.2);
  return {c - half * axis, c + half * axis, r.uniform(0.05, 0.8)};
}
inline Obb<double> random_obb(Rng& r) { return {r.vec(-1.5, 1.5), r.rotation(), r.vec(0.05, 1.2)}; }
inline Aabb<double> random_aabb(Rng& r) { return {r.vec(-1.5, 1.5), r.vec(0.05, 1.2)}; }
template <class T> T random_shape(Rng& r);
template <> inline Sphere<double> random_shape<Sphere<double>>(Rng& r) { return random_sphere(r); }
template <> inline Capsule<double> random_shape<Capsule<double>>(Rng& r) { return random_capsule(r); }
template <> inline Obb<double> random_shape<Obb<double>>(Rng& r) { return random_obb(r); }
template <> inline Aabb<double> random_shape<Aabb<double>>(Rng& r) { return random_aabb(r); }

// ------------------------------------------- independent point queries
// Exact signed distance of a point to each primitive (negative inside),
// written from the textbook formulas: used to check that witness points lie
// on the surfaces.
inline double point_sd(const Sphere<double>& s, V p) { return norm(p - s.center) - s.radius; }
inline V closest_on_segment(V a, V b, V p) {
  const V ab = b - a;
  const double l2 = dot(ab, ab);
  const double t = l2 > 0 ? std::clamp(dot(p - a, ab) / l2, 0.0, 1.0) : 0.0;
  return a + t * ab;
}
inline double point_sd(const Capsule<double>& c, V p) { return norm(p - closest_on_segment(c.p0, c.p1, p)) - c.radius; }
inline double box_sdf_local(V q, V h) {  // the standard box SDF: |max(q,0)| + min(max_i q_i, 0)
  const V d{std::fabs(q.x) - h.x, std::fabs(q.y) - h.y, std::fabs(q.z) - h.z};
  const V o{std::max(d.x, 0.0), std::max(d.y, 0.0), std::max(d.z, 0.0)};
  return norm(o) + std::min(std::max(d.x, std::max(d.y, d.z)), 0.0);
}
inline double point_sd(const Obb<double>& b, V p) { return box_sdf_local(transpose_mul(b.R, p - b.center), b.half); }
inline double point_sd(const Aabb<double>& b, V p) { return box_sdf_local(p - b.center, b.half); }

// Support functions h(u) = max over the shape of u.x.
inline double support(const Sphere<double>& s, V u) { return dot(u, s.center) + s.radius; }
inline double support(const Capsule<double>& c, V u) { return std::max(dot(u, c.p0), dot(u, c.p1)) + c.radius; }
inline double support(const Obb<double>& b, V u) {
  return dot(u, b.center) + b.half.x * std::fabs(dot(u, b.R.col(0))) + b.half.y * std::fabs(dot(u, b.R.col(1))) +
         b.half.z * std::fabs(dot(u, b.R.col(2)));
}
inline double support(const Aabb<double>& b, V u) { return support(as_obb(b), u); }

// Translation of B along unit u needed to separate it from A:
// h_A(u) + h_B(-u).  The penetration depth is its minimum over all u.
template <class A, class B>
double overlap_along(const A& a, const B& b, V u) {
  return support(a, u) + support(b, -1.0 * u);
}

inline double max_abs(V v) { return std::max({std::fabs(v.x), std::fabs(v.y), std::fabs(v.z)}); }

// ------------------------------------------------ brute-force signed distance
// Each primitive is a core (point, segment or box) inflated by a radius.
// The cores' signed distance is computed by brute force and the radii are
// subtracted (the textbook offset property of convex sets).
inline int core_vertices(const Sphere<double>& s, V* out) { return out[0] = s.center, 1; }
inline int core_vertices(const Capsule<double>& c, V* out) { return out[0] = c.p0, out[1] = c.p1, 2; }
inline int core_vertices(const Obb<double>& b, V* out) {
  for (int i = 0; i < 8; ++i)
    out[i] = b.center + b.R * V{(i & 1) ? b.half.x : -b.half.x, (i & 2) ? b.half.y : -b.half.y,
                                (i & 4) ? b.half.z : -b.half.z};
  return 8;
}
inline int core_vertices(const Aabb<double>& b, V* out) { return core_vertices(as_obb(b), out); }
inline double radius_of(const Sphere<double>& s) { return s.radius; }
inline double radius_of(const Capsule<double>& c) { return c.radius; }
inline double radius_of(const Obb<double>&) { return 0; }
inline double radius_of(const Aabb<double>&) { return 0; }

// Penetration depth of the origin in the convex hull of pts (n <= 64) by
// brute-force facet enumeration: every triple spans a candidate plane, kept
// when all points lie on one side of it; the depth is the least distance
// from the origin to a facet plane.  Returns <= 0 when the origin is not
// strictly inside (or the hull is flat).  Exact up to rounding, O(n^4).
inline double hull_depth_of_origin(const V* pts, int n) {
  double scale = 1e-300;
  for (int i = 0; i < n; ++i) scale = std::max(scale, max_abs(pts[i]));
  const double tol = 1e-12 * scale;
  double depth = 1e300;
  bool any = false;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      for (int k = j + 1; k < n; ++k) {
        V nrm = cross(pts[j] - pts[i], pts[k] - pts[i]);
        const double len = norm(nrm);
        if (len < 1e-9 * scale * scale) continue;
        nrm = (1 / len) * nrm;
        const double off = dot(nrm, pts[i]);
        bool pos = false, neg = false;
        for (int m = 0; m < n && !(pos && neg); ++m) {
          const double s = dot(nrm, pts[m]) - off;
          pos |= s > tol;
          neg |= s < -tol;
        }
        if (pos && neg) continue;       // not a supporting plane
        if (!pos) depth = std::min(depth, off);   // outward normal nrm: origin at distance off inside
        if (!neg) depth = std::min(depth, -off);  // outward normal -nrm
        any = true;
      }
  return any ? depth : 0.0;
}

// Distance from point p to triangle abc (Ericson, Real-Time Collision
// Detection 5.1.5, Voronoi regions); abc must not be degenerate.
inline double point_triangle_distance(V p, V a, V b, V c) {
  const V ab = b - a, ac = c - a, ap = p - a;
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return norm(p - a);
  const V bp = p - b;
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return norm(p - b);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return norm(p - (a + (d1 / (d1 - d3)) * ab));
  const V cp = p - c;
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return norm(p - c);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return norm(p - (a + (d2 / (d2 - d6)) * ac));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return norm(p - (b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b)));
  const double denom = 1 / (va + vb + vc);
  return norm(p - (a + (vb * denom) * ab + (vc * denom) * ac));
}

// Distance from the origin to the convex hull of pts when the origin is
// outside: the nearest hull point lies in a triangle (or segment, or point)
// spanned by input points, and every such simplex lies in the hull, so the
// minimum over all points, pairs and non-degenerate triples is exact.
// O(n^3), no iteration, so nearly parallel contacts cost no accuracy.
inline double hull_distance_of_origin(const V* pts, int n) {
  const V o{0, 0, 0};
  double best = 1e300;
  for (int i = 0; i < n; ++i) {
    best = std::min(best, norm(pts[i]));
    for (int j = i + 1; j < n; ++j) {
      best = std::min(best, norm(closest_on_segment(pts[i], pts[j], o)));
      for (int k = j + 1; k < n; ++k) {
        if (norm(cross(pts[j] - pts[i], pts[k] - pts[i])) < 1e-12) continue;  // covered by its edges
        best = std::min(best, point_triangle_distance(o, pts[i], pts[j], pts[k]));
      }
    }
  }
  return best;
}

// Brute-force signed distance of two primitives: the cores' Minkowski
// difference is the hull of all core vertex differences b_j - a_i; origin
// strictly inside -> minus the facet depth, otherwise the distance from the
// origin to the hull; then the radii are subtracted.
template <class A, class B>
double brute_signed_distance(const A& a, const B& b) {
  V va[8], vb[8], diff[64];
  const int na = core_vertices(a, va), nb = core_vertices(b, vb);
  int n = 0;
  for (int i = 0; i < na; ++i)
    for (int j = 0; j < nb; ++j) diff[n++] = vb[j] - va[i];
  const double depth = hull_depth_of_origin(diff, n);
  const double core_sd = depth > 0 ? -depth : hull_distance_of_origin(diff, n);
  return core_sd - radius_of(a) - radius_of(b);
}

}  // namespace trajlut::collision::test
