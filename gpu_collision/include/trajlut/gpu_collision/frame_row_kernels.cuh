#pragma once
// The frame-row kernel: one launch for every pair group of the model, one
// block per frame (FrameRowLayout, batch_groups.h).  Why: at the planner's
// 30-40 frames each per-group kernel lasts about as long as one thread's
// pair whatever its size, and the per-group launches (plus the box pairs'
// second pass and its counter reset) queued one after another added up their
// latencies; here the groups' warps run side by side in one kernel.  Every
// pair runs the whole pair function (detail::pair_distance: for the box
// pairs the certified fast path and, where it fails, the full search), the
// function the CPU path runs: the same bits in double.  The block stages its
// row in shared memory and writes it contiguously, so the row may go
// straight to pinned host memory (zero-copy) in full-width stores.
#include <algorithm>
#include <cstddef>
#include <stdexcept>
#include <type_traits>

#include "trajlut/gpu_collision/batch_cuda.h"

namespace trajlut::collision::cuda::kernels {

// Threads per block at most: 256 leaves 255 registers a thread (the whole
// box-box search in double needs up to ~200); more warps loop.
constexpr int kRowThreads = 256;
// Canonical pair types in one kernel; ModelTables has at most one group each.
constexpr int kMaxRowGroups = 10;

template <class S>
struct RowGroupArgs {
  const detail::GeometryRecord<S>* geoms_a;
  const detail::GeometryRecord<S>* geoms_b;
  const PairRef* pairs;
  int n_a;
  int n_b;
  int n_p;
  int warp_begin;
  unsigned placed_a;  // byte offsets in shared memory
  unsigned placed_b;
  ShapeType type_a;
  ShapeType type_b;
};

template <class S>
struct RowArgs {
  const Pose<S>* X_WB;  // device memory or mapped pinned host memory
  int n_frames;
  int n_bodies;
  int n_pairs;
  int n_groups;
  int n_warps;
  unsigned row_offset;
  FrameCopy<S> copy;  // scalars that ride along with each frame (copy.per_frame = 0: none)
  RowGroupArgs<S> groups[kMaxRowGroups];
};

// A group's tables as the kernel reads them (device memory for a launch).
template <class S>
struct RowGroupTables {
  const detail::GeometryRecord<S>* geoms_a;
  const detail::GeometryRecord<S>* geoms_b;
  const PairRef* pairs;
};

// The kernel's arguments from the model's tables, its layout and each
// group's tables (tables[gi] for ModelTables::groups[gi]).
template <class S>
RowArgs<S> row_args(const ModelTables& t, const FrameRowLayout& layout, const RowGroupTables<S>* tables,
                    const Pose<S>* X_WB, int n_frames, const FrameCopy<S>& copy = {}) {
  if (t.groups.size() > static_cast<std::size_t>(kMaxRowGroups))
    throw std::logic_error("row_args: more pair groups than canonical pair types");
  RowArgs<S> args{};
  args.X_WB = X_WB;
  args.n_frames = n_frames;
  args.n_bodies = t.n_bodies;
  args.n_pairs = t.n_pairs;
  args.n_groups = static_cast<int>(t.groups.size());
  args.n_warps = layout.n_warps;
  args.row_offset = static_cast<unsigned>(layout.row_offset);
  args.copy = copy;
  for (std::size_t gi = 0; gi < t.groups.size(); ++gi) {
    const PairGroup& g = t.groups[gi];
    const FrameRowGroup& r = layout.groups[gi];
    args.groups[gi] = {tables[gi].geoms_a, tables[gi].geoms_b, tables[gi].pairs,
                       static_cast<int>(g.geoms_a.size()), static_cast<int>(g.geoms_b.size()),
                       static_cast<int>(g.pairs.size()), r.warp_begin, static_cast<unsigned>(r.placed_a),
                       static_cast<unsigned>(r.placed_b), g.type_a, g.type_b};
  }
  return args;
}

// Threads of a block: the layout's warps, at most kRowThreads (more warps loop).
inline int row_threads(const FrameRowLayout& layout) { return std::min(kRowThreads, layout.n_warps * kFrameRowWarp); }

// Calls f(A{}, B{}) for the canonical pair type (a, b) (device twin of
// visit_pair_type; the host checked that every type of the model exists).
template <class S, class F>
__device__ __forceinline__ void visit_row_type(ShapeType a, ShapeType b, F&& f) {
  const auto call = [&](auto pa, auto pb) {
    if constexpr (detail::kPairAvailable<decltype(pa), decltype(pb)>) f(pa, pb);
  };
  switch (static_cast<int>(a) * 4 + static_cast<int>(b)) {
    case 0: return call(Sphere<S>{}, Sphere<S>{});
    case 1: return call(Sphere<S>{}, Capsule<S>{});
    case 2: return call(Sphere<S>{}, Obb<S>{});
    case 3: return call(Sphere<S>{}, Aabb<S>{});
    case 5: return call(Capsule<S>{}, Capsule<S>{});
    case 6: return call(Capsule<S>{}, Obb<S>{});
    case 7: return call(Capsule<S>{}, Aabb<S>{});
    case 10: return call(Obb<S>{}, Obb<S>{});
    case 11: return call(Obb<S>{}, Aabb<S>{});
    case 15: return call(Aabb<S>{}, Aabb<S>{});
    default: return;
  }
}

// Out: DistanceResult<S> (full results) or S (distances only).
// __grid_constant__: the warps index args.groups at run time; without it the
// compiler would copy the whole argument block into each thread's local memory.
template <class S, class Out>
__global__ void __launch_bounds__(kRowThreads)
    frame_row_kernel(const __grid_constant__ RowArgs<S> args, Out* __restrict__ out) {
  // A kernel launched after this one with programmatic dependent launch (the
  // soft-min rows, softmin_rows.cu) may start now and wait for this one's
  // results itself; without such a launch this does nothing.
#if defined(__CUDA_ARCH__)
  asm volatile("griddepcontrol.launch_dependents;");
#endif
  extern __shared__ __align__(16) unsigned char shared_raw[];
  Pose<S>* const X_W = reinterpret_cast<Pose<S>*>(shared_raw);
  Out* const row = reinterpret_cast<Out*>(shared_raw + args.row_offset);
  const int lane = threadIdx.x % kFrameRowWarp;
  const int n_pose_scalars = args.n_bodies * static_cast<int>(sizeof(Pose<S>) / sizeof(S));
  const int n_row_scalars = args.n_pairs * static_cast<int>(sizeof(Out) / sizeof(S));
  for (int f = blockIdx.x; f < args.n_frames; f += gridDim.x) {
    {
      // Scalar by scalar: consecutive threads read consecutive words (one
      // coalesced read, also over PCIe from mapped host memory).
      const S* src = reinterpret_cast<const S*>(args.X_WB + static_cast<std::size_t>(f) * args.n_bodies);
      S* dst = reinterpret_cast<S*>(X_W);
      for (int i = threadIdx.x; i < n_pose_scalars; i += blockDim.x) dst[i] = src[i];
      // The ride-along scalars, read in the same pass (also from mapped host memory).
      const std::size_t c0 = static_cast<std::size_t>(f) * args.copy.per_frame;
      for (int i = threadIdx.x; i < args.copy.per_frame; i += blockDim.x) args.copy.dst[c0 + i] = args.copy.src[c0 + i];
    }
    __syncthreads();
    for (int gi = 0; gi < args.n_groups; ++gi) {
      const RowGroupArgs<S>& g = args.groups[gi];
      visit_row_type<S>(g.type_a, g.type_b, [&](auto pa, auto pb) {
        using A = decltype(pa);
        using B = decltype(pb);
        A* placed_a = reinterpret_cast<A*>(shared_raw + g.placed_a);
        B* placed_b = reinterpret_cast<B*>(shared_raw + g.placed_b);
        for (int i = threadIdx.x; i < g.n_a; i += blockDim.x) placed_a[i] = detail::place<A>(g.geoms_a[i], X_W[g.geoms_a[i].body]);
        for (int i = threadIdx.x; i < g.n_b; i += blockDim.x) placed_b[i] = detail::place<B>(g.geoms_b[i], X_W[g.geoms_b[i].body]);
      });
    }
    __syncthreads();
    for (int w = threadIdx.x / kFrameRowWarp; w < args.n_warps; w += blockDim.x / kFrameRowWarp) {
      int gi = 0;  // the warp's group (warp-uniform): groups' warps are consecutive
      while (gi + 1 < args.n_groups && args.groups[gi + 1].warp_begin <= w) ++gi;
      const RowGroupArgs<S>& g = args.groups[gi];
      const int k = (w - g.warp_begin) * kFrameRowWarp + lane;
      if (k >= g.n_p) continue;
      visit_row_type<S>(g.type_a, g.type_b, [&](auto pa, auto pb) {
        using A = decltype(pa);
        using B = decltype(pb);
        const PairRef p = g.pairs[k];
        const DistanceResult<S> r = detail::pair_distance(reinterpret_cast<const A*>(shared_raw + g.placed_a)[p.a],
                                                          reinterpret_cast<const B*>(shared_raw + g.placed_b)[p.b]);
        if constexpr (std::is_same_v<Out, S>) {
          row[p.pair] = r.distance;
        } else {
          row[p.pair] = p.swap ? swapped(r) : r;
        }
      });
    }
    __syncthreads();
    {
      const S* src = reinterpret_cast<const S*>(row);
      S* dst = reinterpret_cast<S*>(out + static_cast<std::size_t>(f) * args.n_pairs);
      for (int i = threadIdx.x; i < n_row_scalars; i += blockDim.x) dst[i] = src[i];
    }
    __syncthreads();  // the next frame overwrites the poses, primitives and row
  }
}

}  // namespace trajlut::collision::cuda::kernels
