#pragma once
// The certified fast paths of the box pairs (box_box_core, segment_box_core)
// as the first pass of a two-pass kernel: the pair functions run the fast
// path and, where its certificate fails (about 3 pairs in 100,000 of random
// poses), the full feature search.  Compiled into one kernel, the search sets
// the register count (obb-obb float: 160 against ~90 for the fast path) and
// so the occupancy of every pair.  The first pass runs only the fast path
// (pairs::*_fast) and defers the failed pairs; a second kernel runs the whole
// pair function on those.  Same operations in the same order, so a certified
// pair has the bits the one-function CPU path gives, and a deferred pair is
// computed by that very function.
#include <type_traits>

#include "trajlut/gpu_collision/batch_detail.h"

namespace trajlut::collision::cuda::kernels {

// FastPath<A, B>::run(a, b, r): true with r set when certified, false when
// the full search is needed.  Defined for the canonical pair types (A's type
// <= B's) that have a fallback; value = false for every other type.
template <class A, class B>
struct FastPath {
  static constexpr bool value = false;
};
template <class S>
struct FastPath<Capsule<S>, Obb<S>> {
  static constexpr bool value = true;
  __device__ static bool run(const Capsule<S>& a, const Obb<S>& b, DistanceResult<S>& r) {
    return pairs::capsule_obb_fast(a, b, r);
  }
};
template <class S>
struct FastPath<Capsule<S>, Aabb<S>> {
  static constexpr bool value = true;
  __device__ static bool run(const Capsule<S>& a, const Aabb<S>& b, DistanceResult<S>& r) {
    return pairs::capsule_aabb_fast(a, b, r);
  }
};
template <class S>
struct FastPath<Obb<S>, Obb<S>> {
  static constexpr bool value = true;
  __device__ static bool run(const Obb<S>& a, const Obb<S>& b, DistanceResult<S>& r) {
    return pairs::obb_obb_fast(a, b, r);
  }
};
template <class S>
struct FastPath<Obb<S>, Aabb<S>> {
  static constexpr bool value = true;
  __device__ static bool run(const Obb<S>& a, const Aabb<S>& b, DistanceResult<S>& r) {
    return pairs::obb_aabb_fast(a, b, r);
  }
};

template <class A, class B>
inline constexpr bool kTwoPass = FastPath<A, B>::value;

// Launch shape of the first-pass kernel of a box pair (kTwoPass): threads
// per block, and the blocks per SM that __launch_bounds__ makes the register
// allocation leave room for (at most 65536 / (threads * blocks) registers a
// thread, rounded down to a multiple of 8).  Register counts: ptxas -v,
// nvcc 13.0, sm_90.
//  * double, distances and minima: 256 threads, 2 blocks (128 registers, no
//    spills); uncapped, ptxas takes 126-134, and above 128 a 256-thread
//    block leaves a single block (8 warps) on an SM;
//  * double, full results: the witnesses' frames stay live through the
//    search (136-194 registers uncapped, one block of 256 per SM): 128
//    threads, 3 blocks (168 registers, 0-56 bytes of spills), 12 warps;
//  * float: 256 threads, `float_blocks` as the kernel family found room for
//    without spills.
// Pair types without a fast path launch 256 threads with the compiler's own
// register choice (memory-bound, few registers; a min-blocks bound of 1
// alone already changes ptxas' choice, sphere-capsule double 57 -> 67).
struct LaunchShape {
  int threads;
  int min_blocks;
};
template <class S>
constexpr LaunchShape box_first_pass_shape(bool full, int float_blocks) {
  if constexpr (std::is_same_v<S, double>) {
    return full ? LaunchShape{128, 3} : LaunchShape{256, 2};
  } else {
    return {256, float_blocks};
  }
}

// First-pass distance: the whole pair function for one-pass types, the fast
// path alone for two-pass types (false: deferred).
template <class A, class B>
__device__ __forceinline__ bool first_pass_distance(const A& a, const B& b, DistanceResult<detail::scalar_t<A>>& r) {
  if constexpr (kTwoPass<A, B>) {
    return FastPath<A, B>::run(a, b, r);
  } else {
    r = detail::pair_distance(a, b);
    return true;
  }
}

}  // namespace trajlut::collision::cuda::kernels
