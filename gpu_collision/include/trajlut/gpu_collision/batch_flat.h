#pragma once
// Flat pair lists on the CPU: out[i] = signed_distance(a[i], b[i]) for arrays
// of world-frame primitives, through the same inline pair functions the CUDA
// kernels run.  The CUDA twin is in batch_cuda.h.
#include <cstddef>
#include <functional>
#include <stdexcept>
#include <type_traits>

#include "trajlut/gpu_collision/batch_detail.h"

namespace trajlut::collision {

// Runs body(begin, end) over [0, n) split into contiguous chunks, one per
// thread (n_threads: 1 = the calling thread only, 0 = hardware concurrency).
// The first exception thrown by a chunk is rethrown after all have joined.
void parallel_for(std::size_t n, int n_threads, const std::function<void(std::size_t, std::size_t)>& body);

namespace detail {
template <class A, class B>
void check_flat_args(const void* a, const void* b, std::size_t n, const void* out) {
  static_assert(std::is_same_v<scalar_t<A>, scalar_t<B>>, "both primitives need the same scalar type");
  if (n > 0 && (a == nullptr || b == nullptr || out == nullptr))
    throw std::invalid_argument("flat pair list: null array for n > 0 pairs");
}
}  // namespace detail

template <class A, class B>
void flat_cpu(const A* a, const B* b, std::size_t n, DistanceResult<detail::scalar_t<A>>* out,
              int n_threads = 1) {
  detail::check_flat_args<A, B>(a, b, n, out);
  parallel_for(n, n_threads, [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) out[i] = detail::pair_distance(a[i], b[i]);
  });
}

template <class A, class B>
void flat_cpu_distance(const A* a, const B* b, std::size_t n, detail::scalar_t<A>* out, int n_threads = 1) {
  detail::check_flat_args<A, B>(a, b, n, out);
  parallel_for(n, n_threads, [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) out[i] = detail::pair_distance(a[i], b[i]).distance;
  });
}

}  // namespace trajlut::collision
