#pragma once
// Separating-axis bookkeeping shared by segment-box and box-box.
#include <cstdint>
#include <cstring>

#include "trajlut/gpu_collision/pairs/detail.h"

namespace trajlut::collision::pairs {

// The axis of least overlap found so far.  overlap = rA + rB - |s| along a
// unit axis u, where s is the projection of (centre of B - centre of A) and
// rA, rB the projection radii: positive = how far B must move along n to
// separate, negative = a proven separation of that size.  n = sign(s) u
// (sign(0) = +1) points from A to B.
//
// The face axes are unit and compared by their overlaps directly.  A cross
// axis c (edge x edge, or segment direction x box axis) has any length |c|:
// its overlap is r / |c|, r = rA + rB - |s| projected on c unnormalised.  It
// is compared without a square root or a division (in double on the GPU
// both are long instruction sequences; before, each of the up to 9 cross
// axes took a square root, and each one kept a division): with
// sq(x) = x |x|, which is increasing, and |c|^2 = L,
//   r / |c| < r_k / |c_k|  iff  sq(r) L_k < sq(r_k) L.
// The kept axis k carries L_k split exactly into m_k 2^e_k (m_k in [1, 2),
// by bit operations: split_normal) and key = sq(r_k) 2^-e_k, so the test is
//   sq(r) m_k < key L,
// four products, both sides of the size of sq(r) (no product of two small
// |c|^2).  Only the winner is normalised (sat_overlap; 1 / |c| for n), so
// when the same axis wins, depth and n are bitwise what normalising every
// axis gave (r / sqrt(L)); the choice itself can differ from that only
// between axes whose overlaps agree to a few ulps (a tie up to rounding).
// Rounding: each side is two rounded products, so the comparison is right
// up to a few eps relative, except where a side is subnormal (L near the
// smallest normal number).  r is therefore scaled by kSatKeyScale = 1 / eps
// (a power of two: exact) before squaring, so the sides stay normal down to
// |r| ~ 4e-170 (double) / 1e-26 (float), and below that a side is off by at
// most half a subnormal ulp, i.e. by eps^3 / 2 in sq(overlap) (divided by
// kSatKeyScale^2 L >= smallest normal / eps^2).  Rounding is monotonic, so a
// kept axis has the smaller overlap to those bounds, and sides that round to
// equal values keep the earlier axis.  The scale needs |r| < ~3e138
// (double) / 2e12 (float) for sq(kSatKeyScale r) not to overflow
// (|r| <= |overlap| |c|, |c| <= 1 for box-box and <= |d| for segment-box).
// tests/gpu_collision SatAxisChoice checks the choice against every axis'
// overlap in long double.
template <class S>
struct SatBest {
  S key;   // sq(kSatKeyScale * r) 2^-e of the kept axis (|axis|^2 = m 2^e)
  S m;     // |axis|^2 / 2^e in [1, 2): 1 for a face axis
  S r;     // overlap * |axis|: the overlap itself for a face axis
  S len2;  // |axis|^2: 1 for a face axis
  S s;     // projection of (centre of B - centre of A) on the unnormalised axis
  int id;  // the caller's index of that axis (which features it belongs to)
};

template <class S> inline constexpr S kSatKeyScale = S(1) / ScalarTraits<S>::kEps;  // 2^52 / 2^23

// x = m 2^e for a positive normal x: m in [1, 2) and 2^-e, exactly, from
// x's bits (exponent field E, bias B: m = x with E set to B, 2^-e = the
// number with exponent field 2B - E; both normal for E in [1, 2B - 1]).
TRAJLUT_HD void split_normal(double x, double& m, double& inv_pow2) {
#if defined(__CUDA_ARCH__)
  const std::uint64_t b = static_cast<std::uint64_t>(__double_as_longlong(x));
#else
  std::uint64_t b;
  std::memcpy(&b, &x, sizeof b);
#endif
  const std::uint64_t mant = (b & ((std::uint64_t(1) << 52) - 1)) | (std::uint64_t(1023) << 52);
  const std::uint64_t pow2 = (std::uint64_t(2046) - (b >> 52)) << 52;
#if defined(__CUDA_ARCH__)
  m = __longlong_as_double(static_cast<long long>(mant));
  inv_pow2 = __longlong_as_double(static_cast<long long>(pow2));
#else
  std::memcpy(&m, &mant, sizeof m);
  std::memcpy(&inv_pow2, &pow2, sizeof inv_pow2);
#endif
}
TRAJLUT_HD void split_normal(float x, float& m, float& inv_pow2) {
#if defined(__CUDA_ARCH__)
  const std::uint32_t b = static_cast<std::uint32_t>(__float_as_int(x));
#else
  std::uint32_t b;
  std::memcpy(&b, &x, sizeof b);
#endif
  const std::uint32_t mant = (b & ((std::uint32_t(1) << 23) - 1)) | (std::uint32_t(127) << 23);
  const std::uint32_t pow2 = (std::uint32_t(254) - (b >> 23)) << 23;
#if defined(__CUDA_ARCH__)
  m = __int_as_float(static_cast<int>(mant));
  inv_pow2 = __int_as_float(static_cast<int>(pow2));
#else
  std::memcpy(&m, &mant, sizeof m);
  std::memcpy(&inv_pow2, &pow2, sizeof inv_pow2);
#endif
}

// The state after the face axes: the one of least overlap (face axes are
// unit: r = overlap, |axis|^2 = 1 = 1 * 2^0).
template <class S>
TRAJLUT_HD SatBest<S> sat_from_face(S overlap, S s, int id) {
  const S rs = kSatKeyScale<S> * overlap;
  return {rs * abs_s(rs), S(1), overlap, S(1), s, id};
}

// Cross axes whose |c|^2 is not a normal number (|c| < ~1e-19 in float) are
// skipped: they are the cross products of (nearly) parallel edge directions.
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
//    neighbours minus that width.  Here |c| = |d| sin(theta) for a segment
//    vector d (segment-box) and sin(theta) for unit box axes (box-box,
//    width 2 h sin(theta)), so the skip costs < 1e-19 * size.
// tests/gpu_collision NearlyParallelEdges checks angles down to 1e-7 and 0,
// SatAxisChoice down to 1e-150 (double) and 1e-18 (float).
template <class S>
TRAJLUT_HD bool sat_cross_axis_ok(S len2) {
  return len2 > ScalarTraits<S>::kMinNormal;
}

// Considers cross axis `id` (len2 = |c|^2, sat_cross_axis_ok; r = overlap *
// |c|; s = c.t): kept when its overlap is smaller than the kept one.
template <class S>
TRAJLUT_HD void sat_consider_cross(SatBest<S>& best, S r, S len2, S s, int id) {
  const S rs = kSatKeyScale<S> * r;
  const S q = rs * abs_s(rs);
  if (q * best.m < best.key * len2) {
    S m, inv_pow2;
    split_normal(len2, m, inv_pow2);
    best = {q * inv_pow2, m, r, len2, s, id};
  }
}

// The kept axis' overlap; *inv_len = 1 / |axis| for normalising it (1 for a
// face axis, where neither is computed).
template <class S>
TRAJLUT_HD S sat_overlap(const SatBest<S>& best, bool cross, S* inv_len) {
  if (!cross) {
    *inv_len = S(1);
    return best.r;
  }
  const S len = sqrt_s(best.len2);
  *inv_len = S(1) / len;
  return best.r / len;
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
