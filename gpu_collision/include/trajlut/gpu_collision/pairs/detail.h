#pragma once
// Helpers shared by the pair functions: scalar constants, branch-free-ish
// min/max/clamp, the point-point result with its documented tie-break, and
// the inflation of a "core" result (point, segment, box) by the radii of
// sphere and capsule.  Everything is TRAJLUT_HD, allocation-free and
// non-recursive so the same bodies compile for host and CUDA device.
#include "trajlut/gpu_collision/distance_result.h"
#include "trajlut/gpu_collision/primitives.h"

namespace trajlut::collision::pairs {

// Own constants instead of std::numeric_limits: its members are host
// constexpr functions, which device code may only call with
// --expt-relaxed-constexpr.
template <class S>
struct ScalarTraits;
template <>
struct ScalarTraits<float> {
  static constexpr float kEps = 1.1920929e-7f;          // FLT_EPSILON
  static constexpr float kMinNormal = 1.17549435e-38f;  // FLT_MIN
  static constexpr float kMax = 3.40282347e+38f;        // FLT_MAX
};
template <>
struct ScalarTraits<double> {
  static constexpr double kEps = 2.220446049250313e-16;           // DBL_EPSILON
  static constexpr double kMinNormal = 2.2250738585072014e-308;  // DBL_MIN
  static constexpr double kMax = 1.7976931348623157e+308;        // DBL_MAX
};

template <class S> TRAJLUT_HD S min_s(S a, S b) { return a < b ? a : b; }
template <class S> TRAJLUT_HD S max_s(S a, S b) { return a > b ? a : b; }
// |a| with the sign bit cleared (abs_s(-0) = +0): on the GPU a free operand
// modifier of the next add/multiply/compare, where a < 0 ? -a : a costs a
// compare and two selects (about 100 per box-box pair).  Terms h * |u| are
// then never -0, which is what lets box_box.h and segment_box.h leave out
// the zero products of the cross axes exactly.  The CPU lanes mirror it
// (lanes::abs_v, flat_cpu_lanes.h).
template <class S> TRAJLUT_HD S abs_s(S a) { return std::fabs(a); }
template <class S> TRAJLUT_HD S sqrt_s(S a) { return std::sqrt(a); }
// x clamped to [lo, hi] (lo <= hi; NaN stays NaN), as max(lo, min(hi, x)):
// the same value as x < lo ? lo : (x > hi ? hi : x) whenever lo <= hi,
// written so that the CPU lanes take two MINPD / MAXPD (lanes::clamp_v).
template <class S> TRAJLUT_HD S clamp_s(S x, S lo, S hi) { return max_s(lo, min_s(hi, x)); }
// Sign with sign(0) = +1 (the tie-break used for "which side" questions).
template <class S> TRAJLUT_HD S sign_pos(S a) { return a < S(0) ? S(-1) : S(1); }

template <class S>
TRAJLUT_HD Vec3<S> unit_axis(int k) {
  return {k == 0 ? S(1) : S(0), k == 1 ? S(1) : S(0), k == 2 ? S(1) : S(0)};
}

// R = identity as a type, for the AABB pairs: the OBB bodies (point_box,
// segment_box, box_box) take the rotation as a template parameter, and with
// this one R v and R^T v are v itself.  Mat3::identity() made them compute
// 1 * x + 0 * y + 0 * z for every coordinate (IEEE forbids folding x * 0 and
// x + 0: x * 0 is -0 for negative x and NaN for infinite x, and -0 + 0 is
// +0), about 45 products and sums per rotation use.  The values are the same
// except possibly the sign of a zero (-0 where the products gave +0); every
// comparison, |.| and sign_pos treat -0 as +0, so only a result coordinate
// that is exactly zero can show it.
struct IdentityRotation {};
template <class T> TRAJLUT_HD Vec3<T> operator*(IdentityRotation, Vec3<T> v) { return v; }
template <class T> TRAJLUT_HD Vec3<T> transpose_mul(IdentityRotation, Vec3<T> v) { return v; }

// True when v can be normalised with full relative precision: |v|^2 is a
// normal number (not zero, not denormal), so v / |v| is unit to a few eps.
template <class S>
TRAJLUT_HD bool normalizable(Vec3<S> v) {
  return squared_norm(v) > ScalarTraits<S>::kMinNormal;
}
template <class S>
TRAJLUT_HD Vec3<S> normalized(Vec3<S> v) {
  return (S(1) / norm(v)) * v;
}

// w / |w|, or +z of the frame w is expressed in when w cannot be normalised.
template <class S>
TRAJLUT_HD Vec3<S> unit_or_z(Vec3<S> w) {
  return normalizable(w) ? normalized(w) : Vec3<S>{0, 0, 1};
}

// A deterministic vector perpendicular to v: v x e_k, with e_k the
// coordinate axis where |v_k| is smallest (ties: lowest k).  That choice
// keeps |v x e_k| >= |v| sqrt(2/3), so normalising it is well conditioned.
// Odd in v.
template <class S>
TRAJLUT_HD Vec3<S> perpendicular_direction(Vec3<S> v) {
  const S ax = abs_s(v.x), ay = abs_s(v.y), az = abs_s(v.z);
  const int k = (ax <= ay && ax <= az) ? 0 : (ay <= az ? 1 : 2);
  return cross(v, unit_axis<S>(k));
}
// Its unit vector (perpendicular(-v) = -perpendicular(v)); for v == 0, +z of
// the frame v is expressed in.
template <class S>
TRAJLUT_HD Vec3<S> perpendicular(Vec3<S> v) {
  return unit_or_z(perpendicular_direction(v));
}

template <class S>
TRAJLUT_HD S max_abs(Vec3<S> v) {
  return max_s(abs_s(v.x), max_s(abs_s(v.y), abs_s(v.z)));
}

// Two points closer than this many ulps of their coordinates count as
// coincident: the points come out of transforms and closest-point
// arithmetic, each coordinate carrying a few eps * |coordinate| of rounding,
// so below ~8 ulps the direction of b - a is rounding noise (in float, at
// coordinates of size 3, that is 6e-6).  The distance error of treating them
// as coincident is at most that bound.
constexpr int kCoincidentUlps = 8;

// `extent`: the rounding scale of how a and b were computed, beside their own
// size: points built as p0 + s dA carry errors of about eps |dA| also where a
// and b lie at the world origin, which a tolerance of |a| + |b| alone misses
// there (collinear touching segments through the origin came out 6e-33 apart
// with n along the segments).  extent = 0 adds exactly nothing.
template <class S>
TRAJLUT_HD bool nearly_coincident(Vec3<S> a, Vec3<S> b, S extent = S(0)) {
  const Vec3<S> ab = b - a;
  const S tol = S(kCoincidentUlps) * ScalarTraits<S>::kEps * ((max_abs(a) + max_abs(b)) + extent);
  return !normalizable(ab) || !(squared_norm(ab) > tol * tol);
}

// Result between point a (on A) and point b (on B): distance |b - a| and
// n = (b - a) / |b - a|.  When a and b are nearly_coincident the direction is
// undefined; then distance = 0, both witnesses = a, and n = fallback_n, which
// the caller chooses and documents (it must be unit).
template <class S>
TRAJLUT_HD DistanceResult<S> point_point(Vec3<S> a, Vec3<S> b, Vec3<S> fallback_n) {
  if (nearly_coincident(a, b)) return {S(0), a, a, fallback_n};
  const Vec3<S> ab = b - a;
  const S len = norm(ab);
  return {len, a, b, (S(1) / len) * ab};
}

// v without its component along axis (axis may be zero: v unchanged).
template <class S>
TRAJLUT_HD Vec3<S> reject(Vec3<S> v, Vec3<S> axis) {
  return normalizable(axis) ? v - (dot(v, axis) / squared_norm(axis)) * axis : v;
}

// A core result (between point/segment/box cores) turned into the result of
// the cores inflated by radius rA around A's core and rB around B's core
// (sphere = point + ball, capsule = segment + ball).  For convex cores the
// signed distance of the inflated sets is exactly d_core - rA - rB (the
// Minkowski difference is inflated by rA + rB, and the signed distance to
// an offset convex set is the offset signed distance), the normal is the
// same and the witnesses move along it: p_B - p_A = (d - rA - rB) n holds.
template <class S>
TRAJLUT_HD DistanceResult<S> inflate(const DistanceResult<S>& r, S rA, S rB) {
  return {r.distance - rA - rB, r.p_WCa + rA * r.n_AB_W, r.p_WCb - rB * r.n_AB_W, r.n_AB_W};
}

}  // namespace trajlut::collision::pairs
