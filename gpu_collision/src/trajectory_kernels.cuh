#pragma once
// Trajectory-layout kernels: a block takes a run of consecutive frames, reads
// their body poses once into shared memory, places the pair group's geometries
// in W there, and computes every pair of the group for those frames.  Box
// pairs run in two passes (fast_path.cuh): the first kernel runs the
// certified fast path and defers the rare pairs it cannot certify, a second
// kernel computes those with the whole pair function.
#include <algorithm>
#include <climits>
#include <limits>
#include <stdexcept>
#include <string>

#include "fast_path.cuh"
#include "trajlut/gpu_collision/frame_row_kernels.cuh"
#include "trajlut/gpu_collision/batch_cuda.h"

namespace trajlut::collision::cuda {

namespace kernels {

// Threads per block: pair types without a fast path and the second pass.
constexpr int kTrajBlock = 256;
constexpr int kModeFull = 0;
constexpr int kModeDistance = 1;
constexpr int kModeMin = 2;
// First pass of the box pairs (fast_path.cuh).  Float, distances or minima:
// capsule-box fits 64 registers (63-64, 4 blocks of 256 per SM, no spills),
// box-box 80 (69-72, 3 blocks; at 64 it spills); full results 128 (95-103,
// 2 blocks).
template <class A, int kMode>
inline constexpr LaunchShape kTrajBoxShape = box_first_pass_shape<detail::scalar_t<A>>(
    kMode == kModeFull, kMode == kModeFull ? 2 : (detail::ShapeOf<A>::value == ShapeType::kCapsule ? 4 : 3));
template <class A, class B, int kMode>
inline constexpr int kTrajThreads = kTwoPass<A, B> ? kTrajBoxShape<A, kMode>.threads : kTrajBlock;
// Pairs per thread aimed for: enough work (8) to amortize the pose load and
// geometry placement of the block's frames.
constexpr int kPairsPerThread = 8;
// Shared memory a block uses without opting in to more (CUDA's default limit).
constexpr std::size_t kDefaultSharedBytes = 48 * 1024;

template <class S>
struct TrajectoryArgs {
  const Pose<S>* X_WB;
  int n_frames;
  int n_bodies;
  int frames_per_block;
  const detail::GeometryRecord<S>* geoms_a;
  int n_a;
  const detail::GeometryRecord<S>* geoms_b;
  int n_b;
  const PairRef* pairs;
  int n_p;          // pairs in this group
  int n_pairs;      // pairs in the model (output row length)
  int group;        // group index (row of the per-group minima)
  // Two-pass groups: the first pass appends what it defers at deferred[*n_deferred]
  // (kModeMin: frames; else frame * n_p + k), the second reads them.
  unsigned* n_deferred;
  unsigned* deferred;
};

// Warp-wide minimum of (best, best_pair) in the order of detail::better
// (a total order over distinct pairs, so the result does not depend on the
// reduction order); lane 0 holds it.
template <class S>
__device__ __forceinline__ void warp_min(S& best, int& best_pair) {
  for (int offset = 16; offset > 0; offset /= 2) {
    const S other = __shfl_down_sync(0xffffffffu, best, offset);
    const int other_pair = __shfl_down_sync(0xffffffffu, best_pair, offset);
    if (detail::better(other, other_pair, best, best_pair)) {
      best = other;
      best_pair = other_pair;
    }
  }
}

template <int kMode, class S, class Out>
__device__ __forceinline__ void store(Out* out, std::size_t slot, const PairRef& p, const DistanceResult<S>& r) {
  if constexpr (kMode == kModeFull) {
    out[slot] = p.swap ? swapped(r) : r;
  } else {
    out[slot] = r.distance;
  }
}

template <class A, class B>
std::size_t shared_bytes_per_frame(int n_bodies, int n_a, int n_b) {
  using S = detail::scalar_t<A>;
  return n_bodies * sizeof(Pose<S>) + n_a * sizeof(A) + n_b * sizeof(B);
}

// First pass (the only pass for one-pass types) over a block of frames.
template <class A, class B, int kMode, class Out>
__device__ __forceinline__ void trajectory_pairs(const TrajectoryArgs<detail::scalar_t<A>>& args,
                                                 Out* __restrict__ out) {
  using S = detail::scalar_t<A>;
  extern __shared__ __align__(16) unsigned char shared_raw[];
  const int f0 = blockIdx.x * args.frames_per_block;
  const int nf = min(args.frames_per_block, args.n_frames - f0);
  Pose<S>* const X_W = reinterpret_cast<Pose<S>*>(shared_raw);
  A* const placed_a = reinterpret_cast<A*>(X_W + args.frames_per_block * args.n_bodies);
  B* const placed_b = reinterpret_cast<B*>(placed_a + args.frames_per_block * args.n_a);

  // The frames' poses are contiguous in global memory: copy them scalar by
  // scalar so consecutive threads read consecutive words.
  {
    const S* src = reinterpret_cast<const S*>(args.X_WB + static_cast<std::size_t>(f0) * args.n_bodies);
    S* dst = reinterpret_cast<S*>(X_W);
    const int n_scalars = nf * args.n_bodies * static_cast<int>(sizeof(Pose<S>) / sizeof(S));
    for (int i = threadIdx.x; i < n_scalars; i += blockDim.x) dst[i] = src[i];
  }
  __syncthreads();
  for (int i = threadIdx.x; i < nf * args.n_a; i += blockDim.x) {
    const int f = i / args.n_a;
    const detail::GeometryRecord<S>& g = args.geoms_a[i - f * args.n_a];
    placed_a[i] = detail::place<A>(g, X_W[f * args.n_bodies + g.body]);
  }
  for (int i = threadIdx.x; i < nf * args.n_b; i += blockDim.x) {
    const int f = i / args.n_b;
    const detail::GeometryRecord<S>& g = args.geoms_b[i - f * args.n_b];
    placed_b[i] = detail::place<B>(g, X_W[f * args.n_bodies + g.body]);
  }
  __syncthreads();

  if constexpr (kMode == kModeMin) {
    // One warp per frame: lanes stride over the group's pairs, then a
    // shuffle reduction in the order of detail::better (deterministic).  A
    // frame with a deferred pair is recomputed whole by the second pass.
    const int lane = threadIdx.x % 32;
    for (int f = threadIdx.x / 32; f < nf; f += blockDim.x / 32) {
      S best = std::numeric_limits<S>::infinity();
      int best_pair = std::numeric_limits<int>::max();
      bool deferred = false;
      for (int k = lane; k < args.n_p; k += 32) {
        const PairRef p = args.pairs[k];
        DistanceResult<S> r;
        if (!first_pass_distance(placed_a[f * args.n_a + p.a], placed_b[f * args.n_b + p.b], r)) {
          deferred = true;
        } else if (detail::better(r.distance, p.pair, best, best_pair)) {
          best = r.distance;
          best_pair = p.pair;
        }
      }
      warp_min(best, best_pair);
      if (lane == 0) out[static_cast<std::size_t>(args.group) * args.n_frames + f0 + f] = {best, best_pair};
      if constexpr (kTwoPass<A, B>) {
        if (__any_sync(0xffffffffu, deferred) && lane == 0)
          args.deferred[atomicAdd(args.n_deferred, 1u)] = static_cast<unsigned>(f0 + f);
      }
    }
  } else {
    // Walks i = f * n_p + k in steps of blockDim with (f, k) updated
    // incrementally: an integer division per pair would cost about as much
    // as a sphere-capsule distance.
    const int step_f = blockDim.x / args.n_p;
    const int step_k = blockDim.x - step_f * args.n_p;
    int f = threadIdx.x / args.n_p;
    int k = threadIdx.x - f * args.n_p;
    for (; f < nf; f += step_f, k += step_k) {
      if (k >= args.n_p) {
        k -= args.n_p;
        ++f;
        if (f >= nf) break;
      }
      const PairRef p = args.pairs[k];
      DistanceResult<S> r;
      if (first_pass_distance(placed_a[f * args.n_a + p.a], placed_b[f * args.n_b + p.b], r)) {
        store<kMode>(out, static_cast<std::size_t>(f0 + f) * args.n_pairs + p.pair, p, r);
      } else if constexpr (kTwoPass<A, B>) {
        // Rare (a few in 1e5 pairs): one atomic each is cheaper than a warp vote on every pair.
        args.deferred[atomicAdd(args.n_deferred, 1u)] = static_cast<unsigned>(f0 + f) * args.n_p + k;
      }
    }
  }
}

template <class A, class B, int kMode, class Out>
__global__ void __launch_bounds__(kTrajBlock) trajectory_kernel(const TrajectoryArgs<detail::scalar_t<A>> args,
                                                                Out* __restrict__ out) {
  trajectory_pairs<A, B, kMode>(args, out);
}
template <class A, class B, int kMode, class Out>
__global__ void __launch_bounds__(kTrajBoxShape<A, kMode>.threads, kTrajBoxShape<A, kMode>.min_blocks)
    trajectory_box_kernel(const TrajectoryArgs<detail::scalar_t<A>> args, Out* __restrict__ out) {
  trajectory_pairs<A, B, kMode>(args, out);
}

// Second pass of a two-pass group: the deferred pairs (kModeMin: the
// deferred frames, whole) with the whole pair function, geometries placed
// from the poses in global memory by the same detail::place.  A grid-stride
// loop over the count the first pass left on the device, so the host never
// waits for it.
template <class A, class B, int kMode, class Out>
__global__ void __launch_bounds__(kTrajBlock) deferred_kernel(const TrajectoryArgs<detail::scalar_t<A>> args,
                                                              Out* __restrict__ out) {
  using S = detail::scalar_t<A>;
  const unsigned n = *args.n_deferred;
  const auto placed = [&](int f, const PairRef& p, A& a, B& b) {
    const Pose<S>* X_W = args.X_WB + static_cast<std::size_t>(f) * args.n_bodies;
    const detail::GeometryRecord<S>& ga = args.geoms_a[p.a];
    const detail::GeometryRecord<S>& gb = args.geoms_b[p.b];
    a = detail::place<A>(ga, X_W[ga.body]);
    b = detail::place<B>(gb, X_W[gb.body]);
  };
  if constexpr (kMode == kModeMin) {
    const int lane = threadIdx.x % 32;
    const unsigned warps = gridDim.x * (blockDim.x / 32);
    for (unsigned e = blockIdx.x * (blockDim.x / 32) + threadIdx.x / 32; e < n; e += warps) {
      const int f = static_cast<int>(args.deferred[e]);
      S best = std::numeric_limits<S>::infinity();
      int best_pair = std::numeric_limits<int>::max();
      for (int k = lane; k < args.n_p; k += 32) {
        const PairRef p = args.pairs[k];
        A a;
        B b;
        placed(f, p, a, b);
        const S d = detail::pair_distance(a, b).distance;
        if (detail::better(d, p.pair, best, best_pair)) {
          best = d;
          best_pair = p.pair;
        }
      }
      warp_min(best, best_pair);
      if (lane == 0) out[static_cast<std::size_t>(args.group) * args.n_frames + f] = {best, best_pair};
    }
  } else {
    const unsigned stride = gridDim.x * blockDim.x;
    for (unsigned e = blockIdx.x * blockDim.x + threadIdx.x; e < n; e += stride) {
      const unsigned i = args.deferred[e];
      const int f = static_cast<int>(i / static_cast<unsigned>(args.n_p));
      const PairRef p = args.pairs[i - static_cast<unsigned>(f) * args.n_p];
      A a;
      B b;
      placed(f, p, a, b);
      store<kMode>(out, static_cast<std::size_t>(f) * args.n_pairs + p.pair, p, detail::pair_distance(a, b));
    }
  }
}

}  // namespace kernels

template <class S>
DeviceModel<S>::DeviceModel(const CollisionModel& model) : tables_(build_tables(model)), device_(init_device()) {
  const std::vector<detail::GeometryRecord<S>> records = geometry_records<S>(model);
  const auto upload = [](const auto& host, auto& buffer) {
    buffer.reserve(host.size());
    TRAJLUT_CUDA_CHECK(cudaMemcpy(buffer.data(), host.data(), host.size() * sizeof(host[0]), cudaMemcpyHostToDevice));
  };
  for (const PairGroup& g : tables_.groups) {
    visit_pair_type<S>(g.type_a, g.type_b, [](auto, auto) {});  // throws for a pair type this build lacks
    std::vector<detail::GeometryRecord<S>> a, b;
    for (const int i : g.geoms_a) a.push_back(records[i]);
    for (const int i : g.geoms_b) b.push_back(records[i]);
    Group d{g.type_a, g.type_b, static_cast<int>(a.size()), static_cast<int>(b.size()),
            static_cast<int>(g.pairs.size()), {}, {}, {}};
    upload(a, d.geoms_a);
    upload(b, d.geoms_b);
    upload(g.pairs, d.pairs);
    groups_.push_back(std::move(d));
  }
  // At most one group per canonical pair type (build_tables): the frame-row
  // kernel's argument block has room for every one.
  if (groups_.size() > static_cast<std::size_t>(kernels::kMaxRowGroups))
    throw std::logic_error("DeviceModel: more pair groups than canonical pair types");
  rows_ = collision::frame_row_layout<S>(tables_);
  const std::size_t rows_shared = rows_.shared_bytes(sizeof(DistanceResult<S>));  // the larger of the two rows
  rows_fit_ = rows_shared <= device_properties(device_).sharedMemPerBlockOptin;
  if (rows_fit_ && rows_shared > kernels::kDefaultSharedBytes) {
    // Once per model, not per call: the attribute is the kernel's, for this device.
    TRAJLUT_CUDA_CHECK(cudaFuncSetAttribute(kernels::frame_row_kernel<S, DistanceResult<S>>,
                                            cudaFuncAttributeMaxDynamicSharedMemorySize, static_cast<int>(rows_shared)));
    TRAJLUT_CUDA_CHECK(cudaFuncSetAttribute(kernels::frame_row_kernel<S, S>,
                                            cudaFuncAttributeMaxDynamicSharedMemorySize, static_cast<int>(rows_shared)));
  }
}

template <class S>
template <class Out>
int DeviceModel<S>::launch_rows(const Pose<S>* X_WB, int n_frames, Out* out, cudaStream_t stream,
                                const FrameCopy<S>& copy) const {
  if (n_frames < 0) throw std::invalid_argument("DeviceModel::launch_rows: n_frames < 0");
  if (n_frames == 0 || groups_.empty()) return 0;
  if (X_WB == nullptr || out == nullptr) throw std::invalid_argument("DeviceModel::launch_rows: null pointer");
  if (!rows_fit_)
    throw std::runtime_error("DeviceModel::launch_rows: one frame of this model (" + std::to_string(tables_.n_bodies) +
                             " bodies, " + std::to_string(tables_.n_pairs) + " pairs) needs " +
                             std::to_string(rows_.shared_bytes(sizeof(DistanceResult<S>))) +
                             " bytes of shared memory, more than the device allows a block; use the per-group kernels");
  TRAJLUT_CUDA_CHECK(cudaSetDevice(device_));
  kernels::RowGroupTables<S> tables[kernels::kMaxRowGroups];
  for (std::size_t gi = 0; gi < groups_.size(); ++gi)
    tables[gi] = {groups_[gi].geoms_a.data(), groups_[gi].geoms_b.data(), groups_[gi].pairs.data()};
  if (copy.per_frame < 0 || (copy.per_frame > 0 && (copy.src == nullptr || copy.dst == nullptr)))
    throw std::invalid_argument("DeviceModel::launch_rows: a frame copy needs per_frame >= 0 and both pointers");
  const kernels::RowArgs<S> args = kernels::row_args(tables_, rows_, tables, X_WB, n_frames, copy);
  const unsigned grid = static_cast<unsigned>(n_frames);  // a block per frame
  kernels::frame_row_kernel<S, Out><<<grid, kernels::row_threads(rows_), rows_.shared_bytes(sizeof(Out)), stream>>>(
      args, out);
  TRAJLUT_CUDA_CHECK(cudaGetLastError());
  return 1;
}

template <class S>
int DeviceModel<S>::launch_rows_full(const Pose<S>* X_WB, int n_frames, DistanceResult<S>* out,
                                     cudaStream_t stream, const FrameCopy<S>& copy) const {
  return launch_rows(X_WB, n_frames, out, stream, copy);
}
template <class S>
int DeviceModel<S>::launch_rows_distances(const Pose<S>* X_WB, int n_frames, S* out, cudaStream_t stream) const {
  return launch_rows(X_WB, n_frames, out, stream, FrameCopy<S>{});
}

template <class S>
template <int kMode>
int DeviceModel<S>::launch(const Pose<S>* d_X_W_bodies, int n_frames, void* d_out, cudaStream_t stream) const {
  if (n_frames < 0) throw std::invalid_argument("DeviceModel::launch: n_frames < 0");
  if (n_frames == 0 || groups_.empty()) return 0;
  if (d_X_W_bodies == nullptr || d_out == nullptr)
    throw std::invalid_argument("DeviceModel::launch: null device pointer");
  TRAJLUT_CUDA_CHECK(cudaSetDevice(device_));
  const cudaDeviceProp& props = device_properties(device_);
  // Room for the worst case of every two-pass group (all pairs deferred), so
  // nothing is dropped; the list is reused group after group on the stream.
  std::size_t deferred_capacity = 0;
  for (const Group& g : groups_)
    visit_pair_type<S>(g.type_a, g.type_b, [&](auto pa, auto pb) {
      if constexpr (kernels::kTwoPass<decltype(pa), decltype(pb)>) {
        const std::size_t n = kMode == kernels::kModeMin ? static_cast<std::size_t>(n_frames)
                                                         : static_cast<std::size_t>(n_frames) * g.n_p;
        if (n > UINT_MAX)
          throw std::invalid_argument("DeviceModel::launch: " + std::to_string(n_frames) + " frames x " +
                                      std::to_string(g.n_p) + " pairs of a " + detail::shape_name(g.type_a) + "-" +
                                      detail::shape_name(g.type_b) +
                                      " group exceed 2^32 pair evaluations in one launch; split the frames");
        deferred_capacity = std::max(deferred_capacity, n);
      }
    });
  int operations = 0;
  if (deferred_capacity > 0) {
    deferred_.prepare(deferred_capacity, static_cast<int>(groups_.size()), stream);
    ++operations;
  }
  for (std::size_t gi = 0; gi < groups_.size(); ++gi) {
    const Group& g = groups_[gi];
    visit_pair_type<S>(g.type_a, g.type_b, [&](auto pa, auto pb) {
      using A = decltype(pa);
      using B = decltype(pb);
      using Out = std::conditional_t<kMode == kernels::kModeFull, DistanceResult<S>,
                                     std::conditional_t<kMode == kernels::kModeDistance, S, detail::MinCandidate<S>>>;
      const std::size_t per_frame = kernels::shared_bytes_per_frame<A, B>(tables_.n_bodies, g.n_a, g.n_b);
      const std::size_t max_shared = props.sharedMemPerBlockOptin;
      if (per_frame > max_shared)
        throw std::runtime_error("DeviceModel: one frame of a " + std::string(detail::shape_name(g.type_a)) + "-" +
                                 detail::shape_name(g.type_b) + " group needs " + std::to_string(per_frame) +
                                 " bytes of shared memory, the device allows " + std::to_string(max_shared) +
                                 " per block (too many bodies or geometries)");
      // Frames per block: enough pairs per block (kMin: a frame per warp),
      // enough blocks to fill every SM twice, within the default shared
      // memory when a frame fits it.
      constexpr int threads = kernels::kTrajThreads<A, B, kMode>;
      int fpb = (kernels::kPairsPerThread * threads + g.n_p - 1) / g.n_p;
      if (kMode == kernels::kModeMin) fpb = std::max(fpb, threads / 32);
      fpb = std::min(fpb, std::max(1, n_frames / (2 * props.multiProcessorCount)));
      const std::size_t budget = std::max(kernels::kDefaultSharedBytes, per_frame);
      fpb = std::max(1, std::min(fpb, static_cast<int>(budget / per_frame)));
      const std::size_t shared = per_frame * fpb;
      const auto kernel = [] {
        if constexpr (kernels::kTwoPass<A, B>) return kernels::trajectory_box_kernel<A, B, kMode, Out>;
        else return kernels::trajectory_kernel<A, B, kMode, Out>;
      }();
      if (shared > kernels::kDefaultSharedBytes)
        TRAJLUT_CUDA_CHECK(
            cudaFuncSetAttribute(kernel, cudaFuncAttributeMaxDynamicSharedMemorySize, static_cast<int>(shared)));
      const kernels::TrajectoryArgs<S> args{d_X_W_bodies,     n_frames,         tables_.n_bodies, fpb,
                                            g.geoms_a.data(), g.n_a,            g.geoms_b.data(), g.n_b,
                                            g.pairs.data(),   g.n_p,            tables_.n_pairs,  static_cast<int>(gi),
                                            deferred_.counter(static_cast<int>(gi)), deferred_.items()};
      const unsigned grid = static_cast<unsigned>((n_frames + fpb - 1) / fpb);
      kernel<<<grid, threads, shared, stream>>>(args, static_cast<Out*>(d_out));
      TRAJLUT_CUDA_CHECK(cudaGetLastError());
      ++operations;
      if constexpr (kernels::kTwoPass<A, B>) {
        // Two blocks per SM: the deferred pairs are few (a few in 1e5), and
        // the grid-stride loop covers any number.
        const unsigned grid2 = static_cast<unsigned>(2 * props.multiProcessorCount);
        kernels::deferred_kernel<A, B, kMode, Out><<<grid2, kernels::kTrajBlock, 0, stream>>>(args,
                                                                                                static_cast<Out*>(d_out));
        TRAJLUT_CUDA_CHECK(cudaGetLastError());
        ++operations;
      }
    });
  }
  return operations;
}

template <class S>
int DeviceModel<S>::launch_full(const Pose<S>* d_X_W_bodies, int n_frames, DistanceResult<S>* d_out,
                                cudaStream_t stream) const {
  return launch<kernels::kModeFull>(d_X_W_bodies, n_frames, d_out, stream);
}
template <class S>
int DeviceModel<S>::launch_distances(const Pose<S>* d_X_W_bodies, int n_frames, S* d_out,
                                     cudaStream_t stream) const {
  return launch<kernels::kModeDistance>(d_X_W_bodies, n_frames, d_out, stream);
}
template <class S>
int DeviceModel<S>::launch_min_per_frame(const Pose<S>* d_X_W_bodies, int n_frames,
                                         detail::MinCandidate<S>* d_out, cudaStream_t stream) const {
  return launch<kernels::kModeMin>(d_X_W_bodies, n_frames, d_out, stream);
}

template <class S>
void merge_group_minima(const detail::MinCandidate<S>* group_minima, int n_groups, int n_frames,
                        std::vector<FrameMinimum>& out) {
  out.assign(n_frames, FrameMinimum{std::numeric_limits<double>::infinity(), -1});
  for (int g = 0; g < n_groups; ++g)
    for (int f = 0; f < n_frames; ++f) {
      const detail::MinCandidate<S>& c = group_minima[static_cast<std::size_t>(g) * n_frames + f];
      const double d = static_cast<double>(c.distance);
      if (detail::better(d, c.pair, out[f].distance, out[f].pair)) out[f] = {d, c.pair};
    }
}

}  // namespace trajlut::collision::cuda
