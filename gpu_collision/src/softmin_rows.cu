// Soft-min rows on the device (softmin_rows.h says what a row is): one warp
// per row, after the frame kernels in the same stream.  Why: the planner's
// CPU then receives 39 rows (catch) instead of 1,170 full results and does not
// chain them (on the H200 host the CPU rows took 35 of a gradient
// evaluation's 64 us of collision).
//
// Same bits as the CPU rows (TrajectoryProblem::collision_rows with the AVX-512
// chaining kernel): every sum runs in the CPU's order (the rows' sum and T
// column by one lane in k order, each spline column by one lane in k order),
// each term's arithmetic is the CPU's expression by expression, exp is
// softmin_exp, and this file builds with --fmad=false.  The warp's lanes only
// split independent work: the via points' minimum (exact whatever the order;
// ties go to the lowest k, as the CPU's first strict minimum), the exps, the
// terms and the columns.
#include <climits>
#include <cstddef>
#include <limits>

#include "trajlut/gpu_collision/batch_cuda.h"
#include "trajlut/gpu_collision/softmin_rows.h"

namespace trajlut::collision::cuda {
namespace {

constexpr int kRowWarp = 32;

__global__ void __launch_bounds__(kRowWarp)
    softmin_row_kernel(const SoftminRowArgs a, const DistanceResult<double>* __restrict__ R,
                       const double* __restrict__ in, double* __restrict__ out) {
  extern __shared__ double shared[];
  const int nv = a.n_frames, njp = a.njp, np = a.n_points;
  double* e = shared;             // nv: exp(-beta (d_k - m))
  double* wg = e + nv;            // nv * njp: the term's weight * g_j
  double* tc = wg + nv * njp;     // nv * 2: the term's T column per side
  int* active = reinterpret_cast<int*>(tc + 2 * nv);  // nv: weight >= 1e-12
  const int lane = threadIdx.x;
  const int c = blockIdx.x;
  const int stride = kSoftminRowHead + (np - 2) * njp;
  const double inf = std::numeric_limits<double>::infinity();

  if (c == 0 && lane == 0) {
    // Via point 0 is always enforced by the rows' caller: its smallest distance, in pair order (std::min's rule).
    double d0 = inf;
    for (int p = 0; p < a.n_pairs; ++p) d0 = R[p].distance < d0 ? R[p].distance : d0;
    out[static_cast<std::size_t>(a.n_rows) * stride] = d0;
  }

  const int p = a.row_pair[c];
  const int k_end = a.row_via_end[c];
  // The first strict minimum over k in [1, k_end): per lane over its k, then across lanes (lowest k on ties).
  double m = inf;
  int k_min = INT_MAX;
  for (int k = 1 + lane; k < k_end; k += kRowWarp) {
    const double d = R[static_cast<std::size_t>(k) * a.n_pairs + p].distance;
    if (d < m) {
      m = d;
      k_min = k;
    }
  }
  for (int offset = kRowWarp / 2; offset > 0; offset /= 2) {
    const double om = __shfl_down_sync(0xffffffffu, m, offset);
    const int ok = __shfl_down_sync(0xffffffffu, k_min, offset);
    if (om < m || (om == m && ok < k_min)) {
      m = om;
      k_min = ok;
    }
  }
  m = __shfl_sync(0xffffffffu, m, 0);
  k_min = __shfl_sync(0xffffffffu, k_min, 0);
  if (k_min == INT_MAX) k_min = 1;  // no distance below +inf: the CPU's initial k_min

  for (int k = 1 + lane; k < k_end; k += kRowWarp) {
    if (k == k_min) {
      e[k] = 1.0;
      continue;
    }
    const double x = -a.beta * (R[static_cast<std::size_t>(k) * a.n_pairs + p].distance - m);
    e[k] = x < -37.0 ? 0.0 : softmin_exp(x);
  }
  __syncwarp();
  double sum = 1.0;
  if (lane == 0) {
    // In k order; the zeros the CPU skips leave a sum >= 1 unchanged.
    for (int k = 1; k < k_end; ++k)
      if (k != k_min) sum += e[k];
  }
  sum = __shfl_sync(0xffffffffu, sum, 0);

  const RowSide side_kind[2] = {a.side[2 * p], a.side[2 * p + 1]};
  const int n_arm = (side_kind[0] == RowSide::kArm) + (side_kind[1] == RowSide::kArm);
  const double* axis = in;
  const double* origin = in + static_cast<std::size_t>(nv) * 3 * njp;
  const double* target = origin + static_cast<std::size_t>(nv) * 3 * njp;
  for (int k = 1 + lane; k < k_end; k += kRowWarp) {
    const double w = e[k] / sum;
    active[k] = !(w < 1e-12);  // the CPU skips w < 1e-12 only
    if (!active[k]) continue;
    const double weight = -w;
    const DistanceResult<double>& r = R[static_cast<std::size_t>(k) * a.n_pairs + p];
    const double n[3] = {r.n_AB_W.x, r.n_AB_W.y, r.n_AB_W.z};
    const double wit[2][3] = {{r.p_A_W.x, r.p_A_W.y, r.p_A_W.z}, {r.p_B_W.x, r.p_B_W.y, r.p_B_W.z}};
    for (int s = 0; s < 2; ++s) {
      tc[2 * k + s] = 0.0;
      if (side_kind[s] != RowSide::kTarget) continue;
      const double* ts = target + static_cast<std::size_t>(k) * 9;
      const double sign = s == 0 ? -1.0 : 1.0;
      tc[2 * k + s] = sign * weight * softmin_target_rate(n, wit[s], ts, ts + 3, ts + 6) * a.s_via[k];
    }
    if (n_arm == 0) continue;
    const double* ax = axis + static_cast<std::size_t>(k) * 3 * njp;
    const double* og = origin + static_cast<std::size_t>(k) * 3 * njp;
    for (int j = 0; j < njp; ++j) {
      const double a0 = ax[j], a1 = ax[njp + j], a2 = ax[2 * njp + j];
      const double p0 = og[j], p1 = og[njp + j], p2 = og[2 * njp + j];
      const bool revolute = a.revolute[j] != 0;
      const double along = (a0 * n[0] + a1 * n[1]) + a2 * n[2];
      double g = 0.0;
      for (int s = 0; s < 2; ++s) {
        if (side_kind[s] != RowSide::kArm) continue;
        const double sign = s == 0 ? -1.0 : 1.0;
        const double d0 = wit[s][0] - p0, d1 = wit[s][1] - p1, d2 = wit[s][2] - p2;
        const double c0 = a1 * d2 - a2 * d1, c1 = a2 * d0 - a0 * d2, c2 = a0 * d1 - a1 * d0;
        const double about = (c0 * n[0] + c1 * n[1]) + c2 * n[2];
        // The CPU's select(revolute, about) + select(~revolute, along): one of them is +0.
        const double column = (revolute ? about : 0.0) + (revolute ? 0.0 : along);
        const bool moves = a.moves[static_cast<std::size_t>(a.side_body[2 * p + s]) * njp + j] != 0;
        g = g + (moves ? sign * column : 0.0);
      }
      wg[static_cast<std::size_t>(k) * njp + j] = weight * g;
    }
  }
  __syncwarp();

  double* row = out + static_cast<std::size_t>(c) * stride;
  if (lane == 0) {
    double row_T = 0.0;
    int terms = 0;
    for (int k = 1; k < k_end; ++k) {
      if (!active[k]) continue;
      ++terms;
      for (int s = 0; s < 2; ++s)
        if (side_kind[s] == RowSide::kTarget) row_T += tc[2 * k + s];
    }
    row[0] = m;
    row[1] = sum;
    row[2] = row_T;
    row[3] = static_cast<double>(terms);
  }
  const int n_cols = (np - 2) * njp;
  for (int col = lane; col < n_cols; col += kRowWarp) {
    const int i = 2 + col / njp, j = col % njp;
    double acc = 0.0;
    if (n_arm > 0) {
      for (int k = 1; k < k_end; ++k) {
        if (!active[k] || i < a.basis_lo[k] || i >= a.basis_hi[k]) continue;
        acc = acc + wg[static_cast<std::size_t>(k) * njp + j] * a.N[static_cast<std::size_t>(k) * np + i];
      }
    }
    row[kSoftminRowHead + col] = acc;
  }
}

}  // namespace

void launch_softmin_rows(const SoftminRowArgs& args, const DistanceResult<double>* d_full, const double* d_inputs,
                         double* out, cudaStream_t stream) {
  if (args.n_rows <= 0) return;
  const std::size_t shared = static_cast<std::size_t>(args.n_frames) * (args.njp + 3) * sizeof(double) +
                             static_cast<std::size_t>(args.n_frames) * sizeof(int);
  softmin_row_kernel<<<args.n_rows, kRowWarp, shared, stream>>>(args, d_full, d_inputs, out);
  TRAJLUT_CUDA_CHECK(cudaGetLastError());
}

}  // namespace trajlut::collision::cuda
