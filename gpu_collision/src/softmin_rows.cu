// Soft-min rows on the device (softmin_rows.h says what a row is): a block
// per row, after the frame kernels in the same stream.  Why: the planner's
// CPU then receives 39 rows (catch) instead of 1,170 full results and does not
// chain them (the CPU rows were about half of a gradient evaluation's
// collision time).
//
// Same bits as the CPU rows (TrajectoryProblem::collision_rows with the AVX-512
// chaining kernel): every sum runs in the CPU's order (the rows' sum and T
// column by one thread in k order, each spline column by one thread in k
// order), each term's arithmetic is the CPU's expression by expression, exp is
// softmin_exp, and this file builds with --fmad=false.  The threads only split
// independent work: the via points' minimum (exact whatever the order; ties go
// to the lowest k, as the CPU's first strict minimum), the exps, the terms
// (one thread per via point and joint) and the columns.
#include <climits>
#include <cstddef>
#include <limits>

#include "trajlut/gpu_collision/batch_cuda.h"
#include "trajlut/gpu_collision/softmin_rows.h"

namespace trajlut::collision::cuda {
namespace {

constexpr int kRowWarp = 32;

// The first strict minimum of a sequence split over the warp's lanes (each
// lane's (m, k) the first minimum of its own elements): the smallest value,
// the lowest index among equal values (== holds for -0 and +0, as the
// sequential "x < m" keeps the first of them; NaNs never win).  Every lane
// gets the result.
__device__ __forceinline__ void first_minimum(double& m, int& k) {
  for (int offset = kRowWarp / 2; offset > 0; offset /= 2) {
    const double om = __shfl_down_sync(0xffffffffu, m, offset);
    const int ok = __shfl_down_sync(0xffffffffu, k, offset);
    if (om < m || (om == m && ok < k)) {
      m = om;
      k = ok;
    }
  }
  m = __shfl_sync(0xffffffffu, m, 0);
  k = __shfl_sync(0xffffffffu, k, 0);
}

// One block of kRowThreads per row.  Why that many: one warp per row ran at
// many cycles per instruction (each SM held one warp, every latency
// exposed); threads over (via point, joint) and
// over columns leave only the two sums in k order to one thread.
constexpr int kRowThreads = 256;

__global__ void __launch_bounds__(kRowThreads)
    softmin_row_kernel(const SoftminRowArgs a, const DistanceResult<double>* __restrict__ R,
                       const double* __restrict__ in, double* __restrict__ out) {
  extern __shared__ double shared[];
  const int nv = a.n_frames, njp = a.njp, np = a.n_points;
  double* e = shared;             // nv: exp(-beta (d_k - m)); first the distances
  double* wg = e + nv;            // nv * njp: the term's weight * g_j
  double* tc = wg + nv * njp;     // nv * 2: the term's T column per side
  double* N = tc + 2 * nv;        // nv * np: the basis (a copy of a.N: the column loops read it k after k)
  double* scalars = N + nv * np;  // 2: m, sum
  int* active = reinterpret_cast<int*>(scalars + 2);  // nv: weight >= 1e-12
  int* lo = active + nv;          // nv: a.basis_lo
  int* hi = lo + nv;              // nv: a.basis_hi
  int* k_min_shared = hi + nv;    // 1
  long long* lane_mask = reinterpret_cast<long long*>(k_min_shared + 1 + ((3 * nv + 1) & 1));  // 3 * njp
  const int tid = threadIdx.x;
  const int warp = tid / kRowWarp, lane = tid % kRowWarp;
  const int c = blockIdx.x;
  const int p = a.row_pair[c];
  const int k_end = a.row_via_end[c];
  const int stride = softmin_row_stride(np, njp);
  const double inf = std::numeric_limits<double>::infinity();
  const RowSide side_kind[2] = {a.side[2 * p], a.side[2 * p + 1]};
  const int n_arm = (side_kind[0] == RowSide::kArm) + (side_kind[1] == RowSide::kArm);

  // The problem's tables first: they do not depend on the frame kernel, so
  // this runs while it still computes (programmatic dependent launch, below).
  for (int i = tid; i < nv * np; i += kRowThreads) N[i] = a.N[i];
  for (int k = tid; k < nv; k += kRowThreads) {
    lo[k] = a.basis_lo[k];
    hi[k] = a.basis_hi[k];
  }
  for (int j = tid; j < njp; j += kRowThreads) {
    lane_mask[j] = a.revolute[j];
    for (int s = 0; s < 2; ++s) {
      const int body = a.side_body[2 * p + s];
      lane_mask[(1 + s) * njp + j] = side_kind[s] == RowSide::kArm ? a.moves[static_cast<std::size_t>(body) * njp + j] : 0;
    }
  }
  // Wait until the frame kernel has finished and its results (R, and the
  // inputs it copied) are visible; a no-op when launched without the attribute.
#if defined(__CUDA_ARCH__)
  asm volatile("griddepcontrol.wait;" ::: "memory");
#endif
  for (int k = 1 + tid; k < k_end; k += kRowThreads) e[k] = R[static_cast<std::size_t>(k) * a.n_pairs + p].distance;
  __syncthreads();

  if (warp == 0) {
    // The first strict minimum over k in [1, k_end) (ties: lowest k).
    double m = inf;
    int k_min = INT_MAX;
    for (int k = 1 + lane; k < k_end; k += kRowWarp) {
      if (e[k] < m) {
        m = e[k];
        k_min = k;
      }
    }
    first_minimum(m, k_min);
    if (lane == 0) {
      scalars[0] = m;
      *k_min_shared = k_min == INT_MAX ? 1 : k_min;  // no distance below +inf: the CPU's initial k_min
    }
  } else if (warp == 1 && c == 0) {
    // Via point 0 is always enforced by the rows' caller: its smallest
    // distance, the value the CPU's d0 = min(d0, d_p) in pair order keeps.
    double d0 = inf;
    int p0 = INT_MAX;
    for (int q = lane; q < a.n_pairs; q += kRowWarp) {
      const double d = R[q].distance;
      if (d < d0) {
        d0 = d;
        p0 = q;
      }
    }
    first_minimum(d0, p0);
    if (lane == 0) out[static_cast<std::size_t>(a.n_rows) * stride] = d0;
  }
  __syncthreads();
  const double m = scalars[0];
  const int k_min = *k_min_shared;
  for (int k = 1 + tid; k < k_end; k += kRowThreads) {
    const double x = -a.beta * (e[k] - m);
    e[k] = k == k_min ? 1.0 : x < -37.0 ? 0.0 : softmin_exp(x);
  }
  __syncthreads();
  if (tid == 0) {
    // In k order; the zeros the CPU skips leave a sum >= 1 unchanged, and so
    // does the +0 added for k_min (branch-free: the loads run ahead of the adds).
    double sum = 1.0;
#pragma unroll 4
    for (int k = 1; k < k_end; ++k) sum = sum + (k != k_min ? e[k] : 0.0);
    scalars[1] = sum;
  }
  __syncthreads();
  const double sum = scalars[1];

  // Terms: a thread per (via point, joint); the joint-0 thread also does the T column.
  for (int t = tid; t < (k_end - 1) * njp; t += kRowThreads) {
    const int k = 1 + t / njp, j = t % njp;
    const double w = e[k] / sum;
    const bool on = !(w < 1e-12);  // the CPU skips w < 1e-12 only
    if (j == 0) active[k] = on;
    if (!on) continue;
    const double weight = -w;
    const DistanceResult<double>& r = R[static_cast<std::size_t>(k) * a.n_pairs + p];
    const double n[3] = {r.n_AB_W.x, r.n_AB_W.y, r.n_AB_W.z};
    const double wit[2][3] = {{r.p_WCa.x, r.p_WCa.y, r.p_WCa.z}, {r.p_WCb.x, r.p_WCb.y, r.p_WCb.z}};
    if (j == 0) {
      for (int s = 0; s < 2; ++s) {
        tc[2 * k + s] = 0.0;
        if (side_kind[s] != RowSide::kTarget) continue;
        const double* ts = in + static_cast<std::size_t>(k) * a.inputs_per_frame + 6 * njp;
        const double sign = s == 0 ? -1.0 : 1.0;
        tc[2 * k + s] = sign * weight * softmin_target_rate(n, wit[s], ts, ts + 3, ts + 6) * a.s_via[k];
      }
    }
    if (n_arm == 0) continue;
    const double* ax = in + static_cast<std::size_t>(k) * a.inputs_per_frame;
    const double* og = ax + 3 * njp;
    const double a0 = ax[j], a1 = ax[njp + j], a2 = ax[2 * njp + j];
    const double p0 = og[j], p1 = og[njp + j], p2 = og[2 * njp + j];
    const bool revolute = lane_mask[j] != 0;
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
      const bool moves = lane_mask[(1 + s) * njp + j] != 0;
      g = g + (moves ? sign * column : 0.0);
    }
    wg[static_cast<std::size_t>(k) * njp + j] = weight * g;
  }
  __syncthreads();

  double* row = out + static_cast<std::size_t>(c) * stride;
  if (tid == kRowThreads - 1) {
    // In k order, sides in order.  Adding +0 for a skipped term leaves row_T
    // unchanged: it starts at +0 and never becomes -0 (x + y is -0 only if
    // both are), as the CPU's row (zeroed) starts.
    double row_T = 0.0;
    int terms = 0;
    const bool target0 = side_kind[0] == RowSide::kTarget, target1 = side_kind[1] == RowSide::kTarget;
#pragma unroll 4
    for (int k = 1; k < k_end; ++k) {
      const bool on = active[k] != 0;
      terms += on;
      row_T = row_T + (on && target0 ? tc[2 * k] : 0.0);
      row_T = row_T + (on && target1 ? tc[2 * k + 1] : 0.0);
    }
    row[0] = m;
    row[1] = sum;
    row[2] = row_T;
    row[3] = static_cast<double>(terms);
  }
  const int n_cols = (np - 2) * njp;
  for (int col = tid; col < n_cols; col += kRowThreads) {
    const int i = 2 + col / njp, j = col % njp;
    double acc = 0.0;
    if (n_arm > 0) {
      // +0 for the terms the CPU does not add to this column: the same bits
      // (acc starts at +0 and never becomes -0).
#pragma unroll 4
      for (int k = 1; k < k_end; ++k) {
        const bool on = active[k] != 0 && i >= lo[k] && i < hi[k];
        acc = acc + (on ? wg[k * njp + j] * N[k * np + i] : 0.0);
      }
    }
    row[kSoftminRowHead + col] = acc;
  }
}

}  // namespace

void launch_softmin_rows(const SoftminRowArgs& args, const DistanceResult<double>* d_full, const double* d_inputs,
                         double* out, cudaStream_t stream) {
  if (args.n_rows <= 0) return;
  const std::size_t nv = static_cast<std::size_t>(args.n_frames);
  const std::size_t ints = 3 * nv + 1;
  const std::size_t shared = (nv * (args.njp + 3 + args.n_points) + 2) * sizeof(double) +
                             (ints + (ints & 1)) * sizeof(int) + 3 * static_cast<std::size_t>(args.njp) * sizeof(long long);
  // Programmatic dependent launch (sm_90): the kernel may start while the
  // frame kernel before it in the stream runs (that kernel lets it, at its
  // start) and waits for it in griddepcontrol.wait; its launch latency and
  // table staging hide behind the frame kernel.
  cudaLaunchConfig_t config = {};
  config.gridDim = dim3(static_cast<unsigned>(args.n_rows));
  config.blockDim = dim3(kRowThreads);
  config.dynamicSmemBytes = shared;
  config.stream = stream;
  cudaLaunchAttribute attribute[1];
  attribute[0].id = cudaLaunchAttributeProgrammaticStreamSerialization;
  attribute[0].val.programmaticStreamSerializationAllowed = 1;
  config.attrs = attribute;
  config.numAttrs = 1;
  TRAJLUT_CUDA_CHECK(cudaLaunchKernelEx(&config, softmin_row_kernel, args, d_full, d_inputs, out));
  TRAJLUT_CUDA_CHECK(cudaGetLastError());
}

}  // namespace trajlut::collision::cuda
