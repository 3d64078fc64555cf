#pragma once
// Branch-free twins of the sphere, capsule and box pair bodies (pairs/*.h),
// evaluated on W pairs at once in GCC vector-extension lanes, for the
// vectorized CPU kernels (flat_cpu_kernels.h, trajectory_cpu_kernels.h).
//
// Compiled once per instruction set (cpu_kernels_isa.cpp): TRAJLUT_CPU_ISA
// names it (the inline namespace below, so that the copies compiled with
// different -m flags never merge at link time) and TRAJLUT_LANE_BYTES is its
// vector register width.  The lanes are one register wide: GCC 12 splits a
// wider vector type's comparisons into one scalar compare per lane, and it
// lowers the vector code of a function for that function's own ISA, before
// inlining, so helpers inlined into a target_clones clone are not vectorized
// for the clone's ISA either (hence whole translation units per ISA).
//
// CONTRACT: every function here performs the same IEEE operations in the
// same order as its scalar twin in pairs/ (named in its comment), so each
// lane's result is bit-identical to the scalar body; branches become
// selects (both sides computed, the scalar body's side kept), which cannot
// change a kept value.  Compile with -ffp-contract=off (no fused
// multiply-adds) and without -ffast-math.  tests/collision_batch
// FlatKernels* and TrajectoryKernels* check the equality bit for bit on
// random and degenerate pairs, for every ISA the test machine has.
// A change to a pair body in pairs/ must be mirrored here (the test fails
// otherwise).
#include <immintrin.h>

#include <cstddef>
#include <cstring>
#include <type_traits>

#include "trajlut/gpu_collision/pairs/detail.h"

#if !defined(TRAJLUT_CPU_ISA) || !defined(TRAJLUT_LANE_BYTES)
#error "flat_cpu_lanes.h: compile through cpu_kernels_isa.cpp (TRAJLUT_CPU_ISA, TRAJLUT_LANE_BYTES)"
#endif

namespace trajlut::collision::lanes {
inline namespace TRAJLUT_CPU_ISA {

// One register of lanes: 8 doubles / 16 floats (AVX-512), 4 / 8 (AVX2), 2 / 4 (SSE2).
template <class S>
struct LaneTraits;
template <>
struct LaneTraits<double> {
  typedef double V __attribute__((vector_size(TRAJLUT_LANE_BYTES)));
  typedef long long M __attribute__((vector_size(TRAJLUT_LANE_BYTES)));  // comparison result: all ones / zero per lane
};
template <>
struct LaneTraits<float> {
  typedef float V __attribute__((vector_size(TRAJLUT_LANE_BYTES)));
  typedef int M __attribute__((vector_size(TRAJLUT_LANE_BYTES)));
};
template <class S>
using V = typename LaneTraits<S>::V;
template <class S>
using M = typename LaneTraits<S>::M;
template <class S>
inline constexpr int kWidth = TRAJLUT_LANE_BYTES / sizeof(S);
template <class S>
using V3 = Vec3<V<S>>;

// Lane-wise x for a scalar constant (x - 0 keeps the sign of -0, x + 0 would not).
template <class S>
inline V<S> splat(S x) {
  return x - V<S>{};
}
// m ? a : b per lane (m all ones or all zeros per lane, so exactly a's or
// b's bits), as bit operations.  sel below is the same select as GCC's
// vector conditional where that is better; sel_bits stays for the few places
// where GCC 12 would fold the conditional into related outer ones and then
// scalarize the resulting mask select (one compare-and-move per lane).
template <class S>
inline V<S> sel_bits(M<S> m, V<S> a, V<S> b) {
  M<S> ia, ib;
  std::memcpy(&ia, &a, sizeof(a));
  std::memcpy(&ib, &b, sizeof(b));
  const M<S> r = (ia & m) | (ib & ~m);
  V<S> out;
  std::memcpy(&out, &r, sizeof(out));
  return out;
}
template <class S>
inline V3<S> sel_bits(M<S> m, const V3<S>& a, const V3<S>& b) {
  return {sel_bits<S>(m, a.x, b.x), sel_bits<S>(m, a.y, b.y), sel_bits<S>(m, a.z, b.z)};
}
// The vector conditional: GCC lowers it to one masked operation or blend
// (AVX-512, AVX2; and/andnot/or on SSE2) and folds it into the operation
// producing its operand.
template <class S>
inline V<S> sel(M<S> m, V<S> a, V<S> b) {
  return m ? a : b;
}
// A select of masks, as bit operations (GCC 12 scalarizes the conditional on mask values).
template <class S>
inline M<S> sel_m(M<S> m, M<S> a, M<S> b) {
  return (m & a) | (~m & b);
}
template <class S>
inline V3<S> sel(M<S> m, const V3<S>& a, const V3<S>& b) {
  return {sel<S>(m, a.x, b.x), sel<S>(m, a.y, b.y), sel<S>(m, a.z, b.z)};
}
// True when some lane of m is set (m: all ones / zero per lane).  Lets a
// lane body skip work whose every lane would be discarded by a select; the
// kept values are the same either way.
template <class S>
inline bool any_lane(M<S> m) {
  if constexpr (std::is_same_v<S, double>) {
#if TRAJLUT_LANE_BYTES == 64
    return _mm512_test_epi64_mask(reinterpret_cast<__m512i>(m), reinterpret_cast<__m512i>(m)) != 0;
#elif TRAJLUT_LANE_BYTES == 32
    return _mm256_movemask_pd(reinterpret_cast<__m256d>(m)) != 0;
#else
    return _mm_movemask_pd(reinterpret_cast<__m128d>(m)) != 0;
#endif
  } else {
#if TRAJLUT_LANE_BYTES == 64
    return _mm512_test_epi32_mask(reinterpret_cast<__m512i>(m), reinterpret_cast<__m512i>(m)) != 0;
#elif TRAJLUT_LANE_BYTES == 32
    return _mm256_movemask_ps(reinterpret_cast<__m256>(m)) != 0;
#else
    return _mm_movemask_ps(reinterpret_cast<__m128>(m)) != 0;
#endif
  }
}
// sqrt lane by lane: GCC turns the loop into one vsqrtpd/vsqrtps (-fno-math-errno).
template <class S>
inline V<S> sqrt_v(V<S> x) {
  V<S> r;
  for (int l = 0; l < kWidth<S>; ++l) r[l] = std::sqrt(x[l]);
  return r;
}

// detail.h helpers, same comparisons and selects.
// pairs::max_s (a > b ? a : b) and min_s (a < b ? a : b) are exactly the
// MAXPD / MINPD rule per element (the second operand when the comparison is
// false: equal values, -0 against +0, NaN), one instruction instead of a
// compare and a select.  (AVX-512: the all-lanes masked form, because GCC 12
// warns about the undefined pass-through of the plain one.)
template <class S> inline V<S> max_v(V<S> a, V<S> b) {
  if constexpr (std::is_same_v<S, double>) {
#if TRAJLUT_LANE_BYTES == 64
    return _mm512_mask_max_pd(a, 0xFF, a, b);
#elif TRAJLUT_LANE_BYTES == 32
    return _mm256_max_pd(a, b);
#else
    return _mm_max_pd(a, b);
#endif
  } else {
#if TRAJLUT_LANE_BYTES == 64
    return _mm512_mask_max_ps(a, 0xFFFF, a, b);
#elif TRAJLUT_LANE_BYTES == 32
    return _mm256_max_ps(a, b);
#else
    return _mm_max_ps(a, b);
#endif
  }
}
template <class S> inline V<S> min_v(V<S> a, V<S> b) {
  if constexpr (std::is_same_v<S, double>) {
#if TRAJLUT_LANE_BYTES == 64
    return _mm512_mask_min_pd(a, 0xFF, a, b);
#elif TRAJLUT_LANE_BYTES == 32
    return _mm256_min_pd(a, b);
#else
    return _mm_min_pd(a, b);
#endif
  } else {
#if TRAJLUT_LANE_BYTES == 64
    return _mm512_mask_min_ps(a, 0xFFFF, a, b);
#elif TRAJLUT_LANE_BYTES == 32
    return _mm256_min_ps(a, b);
#else
    return _mm_min_ps(a, b);
#endif
  }
}
// pairs::abs_s is std::fabs: the sign bit cleared (abs(-0) = +0).
template <class S> inline V<S> abs_v(V<S> a) {
  const V<S> sign = splat<S>(S(-0.0));
  M<S> ia, is;
  std::memcpy(&ia, &a, sizeof(a));
  std::memcpy(&is, &sign, sizeof(sign));
  const M<S> r = ia & ~is;
  V<S> out;
  std::memcpy(&out, &r, sizeof(out));
  return out;
}
template <class S> inline V<S> clamp_v(V<S> x, V<S> lo, V<S> hi) { return max_v<S>(lo, min_v<S>(hi, x)); }
template <class S> inline V<S> sign_pos_v(V<S> a) { return sel<S>(a < S(0), splat<S>(-1), splat<S>(1)); }
template <class S> inline V<S> dot_v(const V3<S>& a, const V3<S>& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
template <class S> inline V<S> squared_norm_v(const V3<S>& a) { return dot_v<S>(a, a); }
template <class S> inline V<S> norm_v(const V3<S>& a) { return sqrt_v<S>(dot_v<S>(a, a)); }
template <class S> inline V3<S> scale_v(V<S> s, const V3<S>& a) { return {s * a.x, s * a.y, s * a.z}; }
template <class S> inline V<S> max_abs_v(const V3<S>& v) { return max_v<S>(abs_v<S>(v.x), max_v<S>(abs_v<S>(v.y), abs_v<S>(v.z))); }

template <class S>
inline M<S> normalizable_v(const V3<S>& v) {
  return squared_norm_v<S>(v) > pairs::ScalarTraits<S>::kMinNormal;
}
template <class S>
inline V3<S> normalized_v(const V3<S>& v) {
  return scale_v<S>(S(1) / norm_v<S>(v), v);
}
// pairs::unit_or_z.
template <class S>
inline V3<S> unit_or_z_v(const V3<S>& w) {
  const V<S> zero = splat<S>(0);
  return sel<S>(normalizable_v<S>(w), normalized_v<S>(w), V3<S>{zero, zero, splat<S>(1)});
}
// pairs::perpendicular_direction: v x e_k for the axis of smallest |v_k| (ties: lowest k).
template <class S>
inline V3<S> perpendicular_direction_v(const V3<S>& v) {
  const V<S> ax = abs_v<S>(v.x), ay = abs_v<S>(v.y), az = abs_v<S>(v.z);
  const M<S> k0 = (ax <= ay) & (ax <= az);
  const M<S> k1 = ~k0 & (ay <= az);
  const M<S> k2 = ~k0 & ~k1;
  const V<S> one = splat<S>(1), zero = splat<S>(0);
  const V3<S> e{sel<S>(k0, one, zero), sel<S>(k1, one, zero), sel<S>(k2, one, zero)};
  return cross(v, e);
}
// pairs::perpendicular.
template <class S>
inline V3<S> perpendicular_v(const V3<S>& v) {
  return unit_or_z_v<S>(perpendicular_direction_v<S>(v));
}
// pairs::nearly_coincident (extent 0 when not given).
template <class S>
inline M<S> nearly_coincident_v(const V3<S>& a, const V3<S>& b, const V<S>& extent) {
  const V3<S> ab = b - a;
  const V<S> tol =
      S(pairs::kCoincidentUlps) * pairs::ScalarTraits<S>::kEps * ((max_abs_v<S>(a) + max_abs_v<S>(b)) + extent);
  return ~normalizable_v<S>(ab) | ~(squared_norm_v<S>(ab) > tol * tol);
}
template <class S>
inline M<S> nearly_coincident_v(const V3<S>& a, const V3<S>& b) {
  return nearly_coincident_v<S>(a, b, splat<S>(0));
}

template <class S>
struct Result {
  V<S> distance;
  V3<S> p_A, p_B, n;
};

// pairs::point_point.
template <class S>
inline Result<S> point_point_v(const V3<S>& a, const V3<S>& b, const V3<S>& fallback_n) {
  const M<S> coincident = nearly_coincident_v<S>(a, b);
  const V3<S> ab = b - a;
  const V<S> len = norm_v<S>(ab);
  return {sel<S>(coincident, splat<S>(0), len), a, sel<S>(coincident, a, b),
          sel<S>(coincident, fallback_n, scale_v<S>(S(1) / len, ab))};
}
// pairs::reject.
template <class S>
inline V3<S> reject_v(const V3<S>& v, const V3<S>& axis) {
  return sel<S>(normalizable_v<S>(axis), v - scale_v<S>(dot_v<S>(v, axis) / squared_norm_v<S>(axis), axis), v);
}
// pairs::inflate.
template <class S>
inline Result<S> inflate_v(const Result<S>& r, V<S> rA, V<S> rB) {
  return {r.distance - rA - rB, r.p_A + scale_v<S>(rA, r.n), r.p_B - scale_v<S>(rB, r.n), r.n};
}

// pairs::closest_param_on_segment.
template <class S>
inline V<S> closest_param_on_segment_v(const V3<S>& p, const V3<S>& a, const V3<S>& b) {
  const V3<S> ab = b - a;
  const V<S> t = clamp_v<S>(dot_v<S>(p - a, ab) / squared_norm_v<S>(ab), splat<S>(0), splat<S>(1));
  return sel<S>(normalizable_v<S>(ab), t, splat<S>(0));
}

// pairs::point_segment_core.
template <class S>
inline Result<S> point_segment_core_v(const V3<S>& p, const V3<S>& q0, const V3<S>& q1) {
  const V3<S> d = q1 - q0;
  const V<S> t = closest_param_on_segment_v<S>(p, q0, q1);
  const V3<S> q = q0 + scale_v<S>(t, d);
  const M<S> interior = (t > S(0)) & (t < S(1));
  const V3<S> pq = sel<S>(interior, reject_v<S>(q - p, d), q - p);
  // point_point(p, p, ...) when p is on the segment: p itself as the second point.
  const V3<S> b = sel<S>(nearly_coincident_v<S>(p, q), p, p + pq);
  const V<S> zero = splat<S>(0);
  Result<S> r = point_point_v<S>(p, b, V3<S>{zero, zero, zero});
  // The tie-break normal, only for blocks where p lies on a segment (rare).
  const M<S> on_axis = nearly_coincident_v<S>(p, b);
  if (any_lane<S>(on_axis)) r.n = sel<S>(on_axis, perpendicular_v<S>(d), r.n);
  return r;
}

// pairs::SegmentAxes, pairs::segment_axes.
template <class S>
struct SegmentAxesV {
  V3<S> dA, dB, c;
  V<S> a, e, c2, inv_a, inv_e, inv_c2;
};
// The terms of one segment [p0, p1]: d = p1 - p0, sq = |d|^2, inv = 1 / sq
// (the trajectory kernels compute them once per placed capsule).
template <class S>
struct SegmentV {
  V3<S> d;
  V<S> sq, inv;
};
template <class S>
inline SegmentV<S> segment_v(const V3<S>& p0, const V3<S>& p1) {
  const V3<S> d = p1 - p0;
  const V<S> sq = squared_norm_v<S>(d);
  return {d, sq, S(1) / sq};
}
template <class S>
inline SegmentAxesV<S> segment_axes_v(const SegmentV<S>& A, const SegmentV<S>& B) {
  const V3<S> c = cross(A.d, B.d);
  const V<S> c2 = squared_norm_v<S>(c);
  return {A.d, B.d, c, A.sq, B.sq, c2, A.inv, B.inv, S(1) / c2};
}
template <class S>
inline SegmentAxesV<S> segment_axes_v(const V3<S>& p0, const V3<S>& p1, const V3<S>& q0, const V3<S>& q1) {
  return segment_axes_v<S>(segment_v<S>(p0, p1), segment_v<S>(q0, q1));
}
// pairs::SegmentPair, pairs::closest_on_segments, pairs::closest_segment_segment.
template <class S>
struct SegmentPairV {
  V3<S> a, b;
  V<S> dist2, s, t, s_lines;
};
template <class S>
inline SegmentPairV<S> closest_on_segments_v(const SegmentAxesV<S>& ax, const V3<S>& p0, const V3<S>& q0) {
  const S min_normal = pairs::ScalarTraits<S>::kMinNormal;
  const V<S> zero = splat<S>(0), one = splat<S>(1);
  const V3<S> r = p0 - q0;
  const V<S> b = dot_v<S>(ax.dA, ax.dB), rA = dot_v<S>(ax.dA, r), rB = dot_v<S>(ax.dB, r);
  const V<S> s_line = sel<S>(ax.c2 > min_normal, dot_v<S>(ax.c, cross(ax.dB, r)) * ax.inv_c2, zero);
  const V<S> s0 = clamp_v<S>(s_line, zero, one);
  const V<S> t = sel<S>(ax.e > min_normal, clamp_v<S>((b * s0 + rB) * ax.inv_e, zero, one), zero);
  const V<S> s = sel<S>(ax.a > min_normal, clamp_v<S>((b * t - rA) * ax.inv_a, zero, one), zero);
  const V3<S> pa = p0 + scale_v<S>(s, ax.dA), pb = q0 + scale_v<S>(t, ax.dB);
  return {pa, pb, squared_norm_v<S>(pb - pa), s, t, s0};
}
template <class S>
inline SegmentPairV<S> closest_segment_segment_v(const V3<S>& p0, const V3<S>& p1, const V3<S>& q0,
                                                 const V3<S>& q1) {
  return closest_on_segments_v<S>(segment_axes_v<S>(p0, p1, q0, q1), p0, q0);
}

// pairs::segment_segment_core in two steps: segment_segment_untied_v is
// the whole result except the tie-break normal (n = d / |d| on every lane;
// `touching` marks the lanes whose normal is the tie-break's instead),
// segment_segment_tie_break_v puts that normal in.  Two steps so that two
// lane blocks' main parts can be scheduled together, in one basic block
// (trajectory_cpu_kernels.h); the distance and witnesses are final after
// the first.
template <class S>
inline M<S> crossing_axis_ok_v(const SegmentAxesV<S>& ax) {
  return (ax.c2 > pairs::ScalarTraits<S>::kMinNormal) & (ax.c2 > pairs::ScalarTraits<S>::kEps * (ax.a * ax.e));
}
template <class S>
inline Result<S> segment_segment_untied_v(const SegmentAxesV<S>& ax, const V3<S>& p0, const V3<S>& q0,
                                          M<S>& touching) {
  const SegmentPairV<S> cp = closest_on_segments_v<S>(ax, p0, q0);
  const M<S> inside_A = (cp.s > S(0)) & (cp.s < S(1)), inside_B = (cp.t > S(0)) & (cp.t < S(1));
  const M<S> c_ok = crossing_axis_ok_v<S>(ax);
  const V3<S> ab = cp.b - cp.a;
  // The noise component removed (both inside: ab kept along c; one inside:
  // rejected from its direction).  Nested as in the scalar body, and u by
  // bit operations: GCC 12 scalarizes conditionals on masks it can relate to
  // the ones around them (here inside_A | inside_B around a select on
  // inside_A, or u's selects beside inv's).
  const M<S> along_c = inside_B & c_ok & (cp.s_lines > S(0)) & (cp.s_lines < S(1));
  const V3<S> u = sel_bits<S>(inside_A, sel_bits<S>(along_c, ax.c, ax.dA), ax.dB);
  const V<S> inv = sel<S>(inside_A, sel<S>(along_c, ax.inv_c2, ax.inv_a), sel<S>(inside_B, ax.inv_e, splat<S>(0)));
  const V<S> k = dot_v<S>(ab, u) * inv;
  const V3<S> rejected = ab - scale_v<S>(k, u);
  const V3<S> ab_kept = sel<S>(inside_A, sel<S>(along_c, scale_v<S>(k, u), rejected), rejected);
  const V3<S> b = cp.a + ab_kept;
  // Touching: distance 0, both witnesses cp.a, n = unit_or_z(w); else d / |d|.
  touching = nearly_coincident_v<S>(cp.a, b, max_abs_v<S>(ax.dA) + max_abs_v<S>(ax.dB));
  const V3<S> d = b - cp.a;
  const V<S> len = norm_v<S>(d);
  return {sel<S>(touching, splat<S>(0), len), cp.a, sel<S>(touching, cp.a, b), scale_v<S>(S(1) / len, d)};
}
template <class S>
inline Result<S> segment_segment_untied_v(const V3<S>& p0, const V3<S>& p1, const V3<S>& q0, const V3<S>& q1,
                                          M<S>& touching) {
  return segment_segment_untied_v<S>(segment_axes_v<S>(p0, p1, q0, q1), p0, q0, touching);
}
// The segments' terms A, B: as given to segment_segment_untied_v.
template <class S>
inline void segment_segment_tie_break_v(const SegmentV<S>& A, const SegmentV<S>& B, M<S> touching, Result<S>& r) {
  if (!any_lane<S>(touching)) return;  // rare: only blocks with a touching pair
  const S min_normal = pairs::ScalarTraits<S>::kMinNormal;
  const SegmentAxesV<S> ax = segment_axes_v<S>(A, B);  // the same values as in segment_segment_untied_v
  const V3<S> w = sel<S>(crossing_axis_ok_v<S>(ax), ax.c,
                         perpendicular_direction_v<S>(sel<S>(ax.a > min_normal, ax.dA, ax.dB)));
  r.n = sel<S>(touching, unit_or_z_v<S>(w), r.n);
}
template <class S>
inline void segment_segment_tie_break_v(const V3<S>& p0, const V3<S>& p1, const V3<S>& q0, const V3<S>& q1,
                                        M<S> touching, Result<S>& r) {
  if (!any_lane<S>(touching)) return;
  segment_segment_tie_break_v<S>(segment_v<S>(p0, p1), segment_v<S>(q0, q1), touching, r);
}
// pairs::segment_segment_core.
template <class S>
inline Result<S> segment_segment_core_v(const V3<S>& p0, const V3<S>& p1, const V3<S>& q0, const V3<S>& q1) {
  M<S> touching;
  Result<S> r = segment_segment_untied_v<S>(p0, p1, q0, q1, touching);
  segment_segment_tie_break_v<S>(p0, p1, q0, q1, touching, r);
  return r;
}

// pairs::point_box_local + point_box_core: point p against the box (center,
// R, half); Rot: Mat3<V<S>>, or pairs::IdentityRotation (an AABB).
template <class S, class Rot>
inline Result<S> point_box_core_v(const V3<S>& p, const V3<S>& center, const Rot& R, const V3<S>& h) {
  const V3<S> q = transpose_mul(R, p - center);
  const V3<S> c{clamp_v<S>(q.x, -h.x, h.x), clamp_v<S>(q.y, -h.y, h.y), clamp_v<S>(q.z, -h.z, h.z)};
  const M<S> inside = nearly_coincident_v<S>(c, q);
  // Outside: the clamped point.
  const V3<S> diff = q - c;
  const V<S> len = norm_v<S>(diff);
  const V3<S> m_out = scale_v<S>(S(1) / len, diff);
  // Inside: the nearest face (strictly smaller depth wins: ties to the lowest axis).
  const V<S> dx = h.x - abs_v<S>(q.x), dy = h.y - abs_v<S>(q.y), dz = h.z - abs_v<S>(q.z);
  const M<S> k1 = dy < dx;
  const V<S> d01 = sel<S>(k1, dy, dx);
  const M<S> k2 = dz < d01;
  const V<S> depth = sel<S>(k2, dz, d01);
  const M<S> is_z = k2, is_y = k1 & ~k2, is_x = ~k1 & ~k2;
  const V<S> qk = sel<S>(is_z, q.z, sel<S>(is_y, q.y, q.x));
  const V<S> side = sign_pos_v<S>(qk);
  const V3<S> boundary_in{sel<S>(is_x, side * h.x, q.x), sel<S>(is_y, side * h.y, q.y), sel<S>(is_z, side * h.z, q.z)};
  const V<S> one = splat<S>(1), zero = splat<S>(0);
  const V3<S> m_in = scale_v<S>(side, V3<S>{sel<S>(is_x, one, zero), sel<S>(is_y, one, zero), sel<S>(is_z, one, zero)});
  const V<S> phi = sel<S>(inside, -depth, len);
  const V3<S> boundary = sel<S>(inside, boundary_in, c);
  const V3<S> m = sel<S>(inside, m_in, m_out);
  return {phi, p, center + R * boundary, -(R * m)};
}


// pairs::cross_unit_axis: e_i x v, zero component written as +0.
template <class S>
inline V3<S> cross_unit_axis_v(int i, const V3<S>& v) {
  const V<S> zero = splat<S>(0);
  if (i == 0) return {zero, -v.z, v.y};
  if (i == 1) return {v.z, zero, -v.x};
  return {-v.y, v.x, zero};
}
// pairs::split_normal: x = m 2^e (x positive normal), m and 2^-e from x's bits.
template <class S>
inline void split_normal_v(V<S> x, V<S>& m, V<S>& inv_pow2) {
  constexpr int kMant = std::is_same_v<S, double> ? 52 : 23;
  constexpr long long kBias = std::is_same_v<S, double> ? 1023 : 127;
  using E = decltype(M<S>{}[0] + 0);
  M<S> b;
  std::memcpy(&b, &x, sizeof b);
  const M<S> mant = (b & ((E(1) << kMant) - 1)) | (E(kBias) << kMant);
  // b >> kMant is the exponent field (x positive); logical and arithmetic shifts agree.
  const M<S> pow2 = (E(2 * kBias) - (b >> kMant)) << kMant;
  std::memcpy(&m, &mant, sizeof m);
  std::memcpy(&inv_pow2, &pow2, sizeof inv_pow2);
}
template <class S>
inline V3<S> col_v(const Mat3<V<S>>& R, int j) {
  return {R.m[0][j], R.m[1][j], R.m[2][j]};
}
template <class S>
inline V3<S> clamp_to_box_v(const V3<S>& q, const V3<S>& h) {
  return {clamp_v<S>(q.x, -h.x, h.x), clamp_v<S>(q.y, -h.y, h.y), clamp_v<S>(q.z, -h.z, h.z)};
}

// pairs::unit_axis for the lane's axis id (all zeros for ids other than 0-2).
template <class S>
inline V3<S> unit_axis_v(V<S> id) {
  const V<S> one = splat<S>(1), zero = splat<S>(0);
  return {sel<S>(id == S(0), one, zero), sel<S>(id == S(1), one, zero), sel<S>(id == S(2), one, zero)};
}
// pairs::SatBest on lanes, the axis id as a lane value (exact small integers).
template <class S>
struct SatBestV {
  V<S> key, m, r, len2, s, id;
};
// pairs::sat_from_face.
template <class S>
inline SatBestV<S> sat_from_face_v(V<S> overlap, V<S> s, V<S> id) {
  const V<S> rs = pairs::kSatKeyScale<S> * overlap;
  return {rs * abs_v<S>(rs), splat<S>(1), overlap, splat<S>(1), s, id};
}
// pairs::sat_cross_axis_ok + sat_consider_cross: the cross axis `id` kept on the lanes where it is.
// No skip for blocks where no lane keeps the axis: that branch is data-dependent (mispredicted about
// once an axis in box-box, which cost more than the few bit operations and selects it saved).
template <class S>
inline void sat_consider_cross_v(SatBestV<S>& best, V<S> r, V<S> len2, V<S> s, int id) {
  const V<S> rs = pairs::kSatKeyScale<S> * r;
  const V<S> q = rs * abs_v<S>(rs);
  const M<S> take = (len2 > pairs::ScalarTraits<S>::kMinNormal) & (q * best.m < best.key * len2);
  V<S> m, inv_pow2;
  split_normal_v<S>(len2, m, inv_pow2);
  best.key = sel<S>(take, q * inv_pow2, best.key);
  best.m = sel<S>(take, m, best.m);
  best.r = sel<S>(take, r, best.r);
  best.len2 = sel<S>(take, len2, best.len2);
  best.s = sel<S>(take, s, best.s);
  best.id = sel<S>(take, splat<S>(S(id)), best.id);
}
// pairs::sat_overlap on every lane: for a face axis |axis|^2 = 1, and
// r / sqrt(1) = r, 1 / sqrt(1) = 1 exactly, the scalar body's values.
template <class S>
inline V<S> sat_overlap_v(const SatBestV<S>& best, V<S>& inv_len) {
  const V<S> len = sqrt_v<S>(best.len2);
  inv_len = S(1) / len;
  return best.r / len;
}

// pairs::rotation_AB: RA^T RB by dot products of the columns, or RA^T for
// B an AABB.
template <class S>
inline Mat3<V<S>> rotation_AB_v(const Mat3<V<S>>& RA, const Mat3<V<S>>& RB) {
  Mat3<V<S>> R_AB;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R_AB.m[i][j] = dot_v<S>(col_v<S>(RA, i), col_v<S>(RB, j));
  return R_AB;
}
template <class S>
inline Mat3<V<S>> rotation_AB_v(const Mat3<V<S>>& RA, pairs::IdentityRotation) {
  Mat3<V<S>> R_AB;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R_AB.m[i][j] = RA.m[j][i];
  return R_AB;
}

// The certified fast path of pairs::box_box_core (box A (cA, RA, hA) against
// box B (cB, RB, hB); RotB: Mat3<V<S>>, or pairs::IdentityRotation for an
// AABB) on lanes: the 15-axis SAT, the support pair of the kept axis
// (pairs::box_box_support_pair, all three axis classes computed and the
// lane's one selected) and its certificate.  `certified` marks the lanes
// whose result equals box_box_core's; the others would need its full search
// (closest_box_box_local), which the caller runs with the scalar body.
template <class S, class RotB>
inline Result<S> box_box_fast_v(const V3<S>& cA, const Mat3<V<S>>& RA, const V3<S>& hA, const V3<S>& cB,
                                const RotB& RB, const V3<S>& hB, M<S>& certified) {
  using Traits = pairs::ScalarTraits<S>;
  const Mat3<V<S>> R_AB = rotation_AB_v<S>(RA, RB);
  const V3<S> t = transpose_mul(RA, cB - cA);
  const auto radius = [&](const V3<S>& u) {
    const V3<S> uB = transpose_mul(R_AB, u);
    return hA.x * abs_v<S>(u.x) + hA.y * abs_v<S>(u.y) + hA.z * abs_v<S>(u.z) + hB.x * abs_v<S>(uB.x) +
           hB.y * abs_v<S>(uB.y) + hB.z * abs_v<S>(uB.z);
  };
  Mat3<V<S>> absR;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) absR.m[i][j] = abs_v<S>(R_AB.m[i][j]);
  // The face axes, compared by their overlaps.
  V<S> face = splat<S>(Traits::kMax), face_s = splat<S>(1);
  V<S> face_id = splat<S>(-1);  // the axis id as a lane value (exact small integers)
  const auto keep_face = [&](M<S> take, V<S> overlap, V<S> s, int id) {
    face = sel<S>(take, overlap, face);
    face_s = sel<S>(take, s, face_s);
    face_id = sel<S>(take, splat<S>(S(id)), face_id);
  };
  const V<S> hA_[3] = {hA.x, hA.y, hA.z}, hB_[3] = {hB.x, hB.y, hB.z}, t_[3] = {t.x, t.y, t.z};
  for (int i = 0; i < 3; ++i) {
    const V<S> s = t_[i];
    const V<S> overlap = hA_[i] + (hB.x * absR.m[i][0] + hB.y * absR.m[i][1] + hB.z * absR.m[i][2]) - abs_v<S>(s);
    keep_face(overlap < face, overlap, s, i);
  }
  for (int j = 0; j < 3; ++j) {
    const V<S> s = dot_v<S>(col_v<S>(R_AB, j), t);
    const V<S> overlap = (hA.x * absR.m[0][j] + hA.y * absR.m[1][j] + hA.z * absR.m[2][j]) + hB_[j] - abs_v<S>(s);
    keep_face(overlap < face, overlap, s, 3 + j);
  }
  // The cross axes unnormalised: pairs::sat_from_face, pairs::sat_consider_cross.
  SatBestV<S> sat = sat_from_face_v<S>(face, face_s, face_id);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const V3<S> c = cross_unit_axis_v<S>(i, col_v<S>(R_AB, j));
      const V<S> s = dot_v<S>(c, t);
      sat_consider_cross_v<S>(sat, radius(c) - abs_v<S>(s), squared_norm_v<S>(c), s, 6 + 3 * i + j);
    }
  V<S> inv_len;
  const V<S> best = sat_overlap_v<S>(sat, inv_len);
  const V<S> best_s = sat.s, best_id = sat.id;
  // The kept axis, rebuilt (unit_axis, a column of R_AB, or the normalised cross axis).
  V3<S> n_axis = unit_axis_v<S>(best_id);
  for (int j = 0; j < 3; ++j) n_axis = sel<S>(best_id == S(3 + j), col_v<S>(R_AB, j), n_axis);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      n_axis = sel<S>(best_id == S(6 + 3 * i + j), scale_v<S>(inv_len, cross_unit_axis_v<S>(i, col_v<S>(R_AB, j))),
                      n_axis);
  const V3<S> n = scale_v<S>(sign_pos_v<S>(best_s), n_axis);
  const V<S> tol = S(16) * Traits::kEps * (max_abs_v<S>(t) + hA.x + hA.y + hA.z + hB.x + hB.y + hB.z);
  const M<S> separated = best < S(0);
  const V<S> depth = best;
  const V3<S> shift = scale_v<S>(depth, n);
  // box_box_support_pair(id, n, hA, tp, R_AB, hB), tp = t (separated) or t + shift.
  const V3<S> tp = sel<S>(separated, t, t + shift);
  const S eps = Traits::kEps;
  const V3<S> nB = transpose_mul(R_AB, n);
  const V3<S> tB = transpose_mul(R_AB, -tp);
  const V3<S> cBs{sel<S>(abs_v<S>(nB.x) > eps, -sign_pos_v<S>(nB.x) * hB.x, clamp_v<S>(tB.x, -hB.x, hB.x)),
                  sel<S>(abs_v<S>(nB.y) > eps, -sign_pos_v<S>(nB.y) * hB.y, clamp_v<S>(tB.y, -hB.y, hB.y)),
                  sel<S>(abs_v<S>(nB.z) > eps, -sign_pos_v<S>(nB.z) * hB.z, clamp_v<S>(tB.z, -hB.z, hB.z))};
  const V3<S> cAs{sel<S>(abs_v<S>(n.x) > eps, sign_pos_v<S>(n.x) * hA.x, clamp_v<S>(tp.x, -hA.x, hA.x)),
                  sel<S>(abs_v<S>(n.y) > eps, sign_pos_v<S>(n.y) * hA.y, clamp_v<S>(tp.y, -hA.y, hA.y)),
                  sel<S>(abs_v<S>(n.z) > eps, sign_pos_v<S>(n.z) * hA.z, clamp_v<S>(tp.z, -hA.z, hA.z))};
  const V3<S> b_faceA = tp + R_AB * cBs;
  const V3<S> b_faceB = tp + R_AB * clamp_to_box_v<S>(transpose_mul(R_AB, cAs - tp), hB);
  // Support edges: A's along axis i = (id - 6) / 3 through cAs, B's along j = (id - 6) % 3 through cBs.
  V3<S> a0 = cAs, a1 = cAs, b0 = cBs, b1 = cBs;
  {
    const M<S> i0 = (best_id == S(6)) | (best_id == S(7)) | (best_id == S(8));
    const M<S> i1 = (best_id == S(9)) | (best_id == S(10)) | (best_id == S(11));
    const M<S> i2 = ~i0 & ~i1;
    const M<S> j0 = (best_id == S(6)) | (best_id == S(9)) | (best_id == S(12));
    const M<S> j1 = (best_id == S(7)) | (best_id == S(10)) | (best_id == S(13));
    const M<S> j2 = ~j0 & ~j1;
    a0 = {sel<S>(i0, -hA.x, a0.x), sel<S>(i1, -hA.y, a0.y), sel<S>(i2, -hA.z, a0.z)};
    a1 = {sel<S>(i0, hA.x, a1.x), sel<S>(i1, hA.y, a1.y), sel<S>(i2, hA.z, a1.z)};
    b0 = {sel<S>(j0, -hB.x, b0.x), sel<S>(j1, -hB.y, b0.y), sel<S>(j2, -hB.z, b0.z)};
    b1 = {sel<S>(j0, hB.x, b1.x), sel<S>(j1, hB.y, b1.y), sel<S>(j2, hB.z, b1.z)};
  }
  const V3<S> b_edge = closest_segment_segment_v<S>(a0, a1, tp + R_AB * b0, tp + R_AB * b1).b;
  const V3<S> b_support = sel<S>(best_id < S(3), b_faceA, sel<S>(best_id < S(6), b_faceB, b_edge));
  const V3<S> pa = clamp_to_box_v<S>(b_support, hA);
  const V3<S> pb = tp + R_AB * clamp_to_box_v<S>(transpose_mul(R_AB, pa - tp), hB);
  const V<S> dist2 = squared_norm_v<S>(pb - pa);
  // Certificates (box_box_core).
  const V3<S> ab = pb - pa;
  const V3<S> m = normalized_v<S>(ab);
  const V<S> lower = sel<S>(normalizable_v<S>(ab), max_v<S>(-best, dot_v<S>(m, t) - radius(m)), -best);
  certified = sel_m<S>(separated, sqrt_v<S>(dist2) - lower <= tol, dist2 <= tol * tol);
  const Result<S> r_sep = point_point_v<S>(pa, pb, n);
  const V3<S> pA_pen = pa, pB_pen = pa - shift;
  return {sel<S>(separated, r_sep.distance, -depth), cA + RA * sel<S>(separated, r_sep.p_A, pA_pen),
          cA + RA * sel<S>(separated, r_sep.p_B, pB_pen), RA * sel<S>(separated, r_sep.n, n)};
}

// pairs::aabb_aabb (closed form; every lane exact).
template <class S>
inline Result<S> aabb_aabb_v(const V3<S>& cA, const V3<S>& hA, const V3<S>& cB, const V3<S>& hB) {
  const V3<S> t = cB - cA;
  const V<S> ca[3] = {cA.x, cA.y, cA.z}, ha[3] = {hA.x, hA.y, hA.z}, cb[3] = {cB.x, cB.y, cB.z},
             hb[3] = {hB.x, hB.y, hB.z}, t_[3] = {t.x, t.y, t.z};
  V<S> depth = splat<S>(pairs::ScalarTraits<S>::kMax), k_min = splat<S>(0);
  V<S> pa[3], pb[3];
  for (int k = 0; k < 3; ++k) {
    const V<S> overlap = ha[k] + hb[k] - abs_v<S>(t_[k]);
    const M<S> take = overlap < depth;
    depth = sel<S>(take, overlap, depth);
    k_min = sel<S>(take, splat<S>(S(k)), k_min);
    const V<S> s = sign_pos_v<S>(t_[k]);
    const M<S> apart = overlap < S(0);
    const V<S> lo = max_v<S>(ca[k] - ha[k], cb[k] - hb[k]);
    const V<S> hi = min_v<S>(ca[k] + ha[k], cb[k] + hb[k]);
    const V<S> common = S(0.5) * (lo + hi);
    pa[k] = sel<S>(apart, ca[k] + s * ha[k], common);
    pb[k] = sel<S>(apart, cb[k] - s * hb[k], common);
  }
  // n = sign(t_k) e_k for k = k_min, its zero components s * 0 (-0 for s = -1), as unit_axis scaled.
  const M<S> m0 = k_min == S(0), m1 = k_min == S(1), m2 = k_min == S(2);
  const V<S> s_min = sign_pos_v<S>(sel<S>(m0, t.x, sel<S>(m1, t.y, t.z)));
  const V3<S> n = scale_v<S>(s_min, unit_axis_v<S>(k_min));
  const V3<S> p_A{pa[0], pa[1], pa[2]}, p_B{pb[0], pb[1], pb[2]};
  const Result<S> r_sep = point_point_v<S>(p_A, p_B, n);
  // Penetrating: p_A on A's face facing B along n, p_B = p_A - depth n.
  const V3<S> face{cA.x + n.x * hA.x, cA.y + n.y * hA.y, cA.z + n.z * hA.z};
  const V3<S> pA_in{sel<S>(m0, face.x, p_A.x), sel<S>(m1, face.y, p_A.y), sel<S>(m2, face.z, p_A.z)};
  const M<S> separated = depth < S(0);
  return {sel<S>(separated, r_sep.distance, -depth), sel<S>(separated, r_sep.p_A, pA_in),
          sel<S>(separated, r_sep.p_B, pA_in - scale_v<S>(depth, n)), sel<S>(separated, r_sep.n, n)};
}

// pairs::segment_box_support_pair on lanes, for the lane's axis id (0-2:
// box faces, 3-5: d x e_k): both kinds of candidate computed and the lane's
// one selected.  Returns the pair (a on the segment, b on the box) and
// dist2 = |b - a|^2.
template <class S>
inline void segment_box_support_pair_v(const V<S>& id, const V3<S>& n, const V3<S>& q0, const V3<S>& q1,
                                       const V3<S>& h, V3<S>& a, V3<S>& b, V<S>& dist2) {
  const S eps = pairs::ScalarTraits<S>::kEps;
  const V<S> zero = splat<S>(0);
  const V3<S> d = q1 - q0;
  // Face axes: the segment's support point along +n (its endpoint, or for a
  // segment nearly parallel to the face the point nearest the box centre).
  const V<S> nd = dot_v<S>(n, d);
  const V3<S> a_mid = q0 + scale_v<S>(closest_param_on_segment_v<S>(V3<S>{zero, zero, zero}, q0, q1), d);
  const V3<S> a_face = sel<S>(abs_v<S>(nd) > eps * max_abs_v<S>(d), sel<S>(nd > S(0), q1, q0), a_mid);
  const V3<S> b_face = clamp_to_box_v<S>(a_face, h);
  // Cross axes: the box's support edge along -n, parallel to axis k = id - 3.
  V3<S> e0{sel<S>(n.x > S(0), -h.x, h.x), sel<S>(n.y > S(0), -h.y, h.y), sel<S>(n.z > S(0), -h.z, h.z)};
  V3<S> e1 = e0;
  const M<S> k0 = id == S(3), k1 = id == S(4), k2 = id == S(5);
  e0 = {sel<S>(k0, -h.x, e0.x), sel<S>(k1, -h.y, e0.y), sel<S>(k2, -h.z, e0.z)};
  e1 = {sel<S>(k0, h.x, e1.x), sel<S>(k1, h.y, e1.y), sel<S>(k2, h.z, e1.z)};
  const V3<S> b_edge = closest_segment_segment_v<S>(q0, q1, e0, e1).b;
  const V3<S> b0 = sel<S>(id < S(3), b_face, b_edge);
  // One alternating projection.
  a = q0 + scale_v<S>(closest_param_on_segment_v<S>(b0, q0, q1), d);
  b = clamp_to_box_v<S>(a, h);
  dist2 = squared_norm_v<S>(b - a);
}

// The certified fast path of pairs::segment_box_core (segment [p0, p1]
// against the box (center, R, half); Rot: Mat3<V<S>>, or
// pairs::IdentityRotation for an AABB) on lanes: the 6-axis SAT, the support
// pair of the kept axis and its certificate, as segment_box_core_impl<false>.
// `certified` marks the lanes whose result equals segment_box_core's; the
// others (the full search, and zero-length segments, which segment_box_core
// hands to point_box_core) are left to the scalar body.
template <class S, class Rot>
inline Result<S> segment_box_fast_v(const V3<S>& p0, const V3<S>& p1, const V3<S>& center, const Rot& R,
                                    const V3<S>& half, M<S>& certified) {
  using Traits = pairs::ScalarTraits<S>;
  const V3<S> q0 = transpose_mul(R, p0 - center), q1 = transpose_mul(R, p1 - center);
  const V3<S> d = q1 - q0;
  const V3<S> mid = scale_v<S>(splat<S>(0.5), q0 + q1);
  const auto radius = [&](const V3<S>& u) {
    return S(0.5) * abs_v<S>(dot_v<S>(u, d)) + half.x * abs_v<S>(u.x) + half.y * abs_v<S>(u.y) +
           half.z * abs_v<S>(u.z);
  };
  const V3<S> t_AB = -mid;
  // pairs::segment_box_sat: the box faces by their overlaps ...
  const V<S> d_[3] = {d.x, d.y, d.z}, h_[3] = {half.x, half.y, half.z}, t_[3] = {t_AB.x, t_AB.y, t_AB.z};
  V<S> face = splat<S>(Traits::kMax), face_s = splat<S>(1), face_id = splat<S>(-1);
  for (int k = 0; k < 3; ++k) {
    const V<S> s = t_[k];
    const V<S> overlap = S(0.5) * abs_v<S>(d_[k]) + h_[k] - abs_v<S>(s);
    const M<S> take = overlap < face;
    face = sel<S>(take, overlap, face);
    face_s = sel<S>(take, s, face_s);
    face_id = sel<S>(take, splat<S>(S(k)), face_id);
  }
  // ... then the cross axes c = d x e_K unnormalised (segment_box_cross_axis:
  // component K left out; pairs::sat_from_face, sat_consider_cross).
  SatBestV<S> sat = sat_from_face_v<S>(face, face_s, face_id);
  for (int K = 0; K < 3; ++K) {
    const int k1 = K == 0 ? 1 : 0, k2 = K == 2 ? 1 : 2;
    const V3<S> c3 = -cross_unit_axis_v<S>(K, d);
    const V<S> c_[3] = {c3.x, c3.y, c3.z};
    const V<S> len2 = c_[k1] * c_[k1] + c_[k2] * c_[k2];
    const V<S> s = c_[k1] * t_[k1] + c_[k2] * t_[k2];
    const V<S> r = h_[k1] * abs_v<S>(c_[k1]) + h_[k2] * abs_v<S>(c_[k2]) - abs_v<S>(s);  // = overlap * |c|
    sat_consider_cross_v<S>(sat, r, len2, s, 3 + K);
  }
  V<S> inv_len;
  const V<S> overlap = sat_overlap_v<S>(sat, inv_len);
  const V<S> best_s = sat.s, best_id = sat.id;
  V3<S> n_axis = unit_axis_v<S>(best_id);
  for (int K = 0; K < 3; ++K)
    n_axis = sel<S>(best_id == S(3 + K), scale_v<S>(inv_len, -cross_unit_axis_v<S>(K, d)), n_axis);
  const V3<S> n_sat = scale_v<S>(sign_pos_v<S>(best_s), n_axis);
  const V<S> tol =
      S(16) * Traits::kEps * (max_abs_v<S>(q0) + max_abs_v<S>(q1) + half.x + half.y + half.z);

  // Separated: the support pair of the segment itself; penetrating: of the
  // segment moved by -depth n (the box moved by +depth n touches it).
  const M<S> separated = overlap < S(0);
  const V3<S> shift = scale_v<S>(overlap, n_sat);
  V3<S> ca, cb;
  V<S> dist2;
  segment_box_support_pair_v<S>(best_id, n_sat, sel<S>(separated, q0, q0 - shift), sel<S>(separated, q1, q1 - shift),
                                half, ca, cb, dist2);
  const V3<S> ab = cb - ca;
  const V3<S> m = normalized_v<S>(ab);
  const V<S> lower = sel<S>(normalizable_v<S>(ab), max_v<S>(-overlap, dot_v<S>(m, t_AB) - radius(m)), -overlap);
  certified = normalizable_v<S>(d) & sel_m<S>(separated, sqrt_v<S>(dist2) - lower <= tol, dist2 <= tol * tol);
  const Result<S> r_sep = point_point_v<S>(ca, cb, n_sat);
  return {sel<S>(separated, r_sep.distance, -overlap), center + R * sel<S>(separated, r_sep.p_A, cb + shift),
          center + R * sel<S>(separated, r_sep.p_B, cb), R * sel<S>(separated, r_sep.n, n_sat)};
}

}  // namespace TRAJLUT_CPU_ISA
}  // namespace trajlut::collision::lanes
