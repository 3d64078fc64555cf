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
