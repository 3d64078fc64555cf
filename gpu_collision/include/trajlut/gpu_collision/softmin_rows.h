#pragma once
// Soft-min collision rows of one candidate trajectory, computed where the
// distances are (the planner's constraint rows, TrajectoryProblem::
// collision_rows; on a GPU: BatchEvaluator::begin_softmin_rows).
//
// Row c belongs to pair p = row_pair[c] and covers the via points k in
// [1, row_via_end[c]).  With m = min_k d_k (the first k attaining it: k_min)
// and e_k = exp(-beta (d_k - m)) (e_kmin = 1, e_k = 0 when the exponent is
// below -37: it cannot change a sum >= 1), sum = 1 + the others in k order,
// the row is margin - (m - log(sum) / beta) and its gradient
//   sum over k with w_k = e_k / sum >= 1e-12 of  -w_k d(d_k)/dx,
// chained per arm side (sign -1 for A, +1 for B; witness w on the body) to
// the joints that move the body,
//   g_j = sum_sides sign (revolute j ? n . (a_j x (w - p_j)) : n . a_j),
// and through the spline basis to the free control points,
//   acc(i, j) += (-w_k g_j) N_i(s_k)   for i in [basis_lo_k, basis_hi_k),
// and for a target side to T (t_k = s_k T moves the target):
//   row_T += (sign (-w_k)) (n . (v_t + w_t x (w - p_t))) s_k.
// Every scalar operation is written out in one fixed order (no FMA: the
// planner builds with -ffp-contract=off, the CUDA file with --fmad=false), so
// the CPU rows (AVX-512 lanes, collision_chain.h) and the GPU rows give the
// same bits; exp is softmin_exp below on both, log stays on the host.
//
// Fixed base only: a free-floating base adds the base's sensitivity to every
// term (6 x n_ctrl * njp doubles per via point to upload per evaluation),
// which the GPU rows do not do; the planner keeps such rows on the CPU.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include "trajlut/gpu_collision/hd.h"

namespace trajlut::collision {

// exp(x), the same bits on host and device (glibc's and CUDA's exp differ in
// the last bit): x = k ln2 + r with k = floor(x / ln2 + 1/2) and r reduced in
// two steps (Cody-Waite; k ln2_hi is exact for |k| < 2^20), exp(r) for
// |r| <= 0.347 by its Taylor series to r^13 in Horner form (the next term is
// below 2e-18 relative), times 2^k set in the exponent bits.  Within 2 ulp of
// exp for x in [-708, 709] (tests/planner: <= 2 ulp on [-37, 0], the
// soft-min's range); NaN stays NaN, below -708 gives 0, above 709 +inf.
TRAJLUT_HD double softmin_exp(double x) {
  if (x != x) return x;
  if (x < -708.0) return 0.0;
  if (x > 709.0) return std::numeric_limits<double>::infinity();
  const double kf = std::floor(x * 0x1.71547652b82fep+0 + 0.5);
  const double r = (x - kf * 0x1.62e42fee00000p-1) - kf * 0x1.a39ef35793c76p-33;
  double p = 0x1.6124613a86d09p-33;  // 1/13!
  p = p * r + 0x1.1eed8eff8d898p-29;
  p = p * r + 0x1.ae64567f544e4p-26;
  p = p * r + 0x1.27e4fb7789f5cp-22;
  p = p * r + 0x1.71de3a556c734p-19;
  p = p * r + 0x1.a01a01a01a01ap-16;
  p = p * r + 0x1.a01a01a01a01ap-13;
  p = p * r + 0x1.6c16c16c16c17p-10;
  p = p * r + 0x1.1111111111111p-7;
  p = p * r + 0x1.5555555555555p-5;
  p = p * r + 0x1.5555555555555p-3;
  p = p * r + 0.5;
  p = p * r + 1.0;
  p = p * r + 1.0;
  // 2^k in two exact factors (k in [-1022, 1024] is not one normal power for k = 1024).
  const int k = static_cast<int>(kf);
  const int k1 = k / 2, k2 = k - k1;
  const auto pow2 = [](int e) {
    const std::uint64_t bits = static_cast<std::uint64_t>(e + 1023) << 52;
#if defined(__CUDA_ARCH__)
    return __longlong_as_double(static_cast<long long>(bits));
#else
    double v;
    std::memcpy(&v, &bits, sizeof v);
    return v;
#endif
  };
  return p * pow2(k1) * pow2(k2);
}

// n . (v_t + w_t x (w - p_t)): the rate at which the target's motion moves a
// witness point w on it along n, in the rows' fixed order.
TRAJLUT_HD double softmin_target_rate(const double n[3], const double w[3], const double p_t[3],
                                      const double v_t[3], const double w_t[3]) {
  const double d0 = w[0] - p_t[0], d1 = w[1] - p_t[1], d2 = w[2] - p_t[2];
  const double v0 = v_t[0] + (w_t[1] * d2 - w_t[2] * d1);
  const double v1 = v_t[1] + (w_t[2] * d0 - w_t[0] * d2);
  const double v2 = v_t[2] + (w_t[0] * d1 - w_t[1] * d0);
  return (n[0] * v0 + n[1] * v1) + n[2] * v2;
}

// What a pair's side is attached to, for the rows.
enum class RowSide : std::int8_t { kNone = 0, kArm = 1, kTarget = 2 };

// The rows' fixed description (set once per problem).
struct SoftminRowSpec {
  int n_frames = 0;   // via points (frames of the batch)
  int n_pairs = 0;    // pairs of the batch's model
  int njp = 0;        // joints padded to the lane width (8)
  int n_points = 0;   // spline basis functions (control points, the first two fixed)
  double beta = 0;
  std::vector<int> row_pair;      // per row
  std::vector<int> row_via_end;   // per row: via points [1, end)
  std::vector<RowSide> side;      // 2 * n_pairs: side A then B of each pair
  std::vector<int> side_body;     // 2 * n_pairs: arm sides: row of `moves`
  std::vector<long long> moves;   // n_arm_bodies * njp lane masks (all ones: the joint moves the body)
  std::vector<long long> revolute;  // njp lane masks (all ones: revolute joint)
  std::vector<double> N;          // n_frames * n_points basis values
  std::vector<int> basis_lo, basis_hi;  // n_frames: the free control points nonzero there, [lo, hi)
  std::vector<double> s_via;      // n_frames
  bool has_target_sides() const {
    for (RowSide s : side)
      if (s == RowSide::kTarget) return true;
    return false;
  }
};

// Per evaluation, frame-major: n_frames * 3 * njp joint axes and origins in
// the rows' lanes ([k * 3 * njp + c * njp + j], padding lanes 0), and
// n_frames * 9 target states (p_W, v_W, w_W; may be empty without target sides).
struct SoftminRowInputs {
  const double* axis = nullptr;
  const double* origin = nullptr;
  const double* target = nullptr;
  int rows_id = 0;  // what set_softmin_rows returned for the rows these inputs belong to
};

// Output: per row kSoftminRowHead doubles (m, sum, row_T, terms chained) then
// the row's spline columns acc[(i - 2) * njp + j] (n_points - 2 blocks of njp),
// then one double: the smallest distance of any pair at via point 0.
inline constexpr int kSoftminRowHead = 4;
TRAJLUT_HD int softmin_row_stride(int n_points, int njp) { return kSoftminRowHead + (n_points - 2) * njp; }
inline int softmin_row_stride(const SoftminRowSpec& s) { return softmin_row_stride(s.n_points, s.njp); }
inline std::size_t softmin_rows_size(const SoftminRowSpec& s) {
  return s.row_pair.size() * static_cast<std::size_t>(softmin_row_stride(s)) + 1;
}

}  // namespace trajlut::collision
