#pragma once
// Flat pair lists on the CPU: out[i] = signed_distance(a[i], b[i]) for arrays
// of world-frame primitives, bit-identical to the inline pair functions the
// CUDA kernels run (through vectorized twins for most pair types, see
// detail::flat_kernel).  The CUDA twin is in batch_cuda.h.
#include <cstddef>
#include <functional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

#include "trajlut/gpu_collision/batch_detail.h"

namespace trajlut::collision {

// Runs body(begin, end) over [0, n) split into contiguous chunks, one per
// thread (n_threads: 1 = the calling thread only, 0 = hardware concurrency).
// The first exception thrown by a chunk is rethrown after all have joined.
void parallel_for(std::size_t n, int n_threads, const std::function<void(std::size_t, std::size_t)>& body);

namespace detail {
// The instruction set of the vectorized CPU kernels (flat lists and the
// trajectory layout).  By default the best this CPU has; every ISA gives
// the same bits (each is bit-identical to the scalar pair bodies), so
// set_cpu_isa exists for tests and benchmarks: it throws
// std::invalid_argument for an ISA the CPU lacks.  Process-wide; not to be
// changed while kernels run on other threads.
enum class CpuIsa { kSse2, kAvx2, kAvx512 };
const char* cpu_isa_name(CpuIsa isa);
// The ISA cpu_isa_name gives `name`; std::invalid_argument for any other name.
CpuIsa cpu_isa_from_name(const std::string& name);
bool cpu_supports(CpuIsa isa);
CpuIsa cpu_isa();
void set_cpu_isa(CpuIsa isa);

// Vectorized kernels (src/cpu_kernels.cpp) for the pair types where
// lanes pay: out[i] equals the scalar signed_distance(a[i], b[i]) bit for
// bit (swap: swapped() of it, the reversed query).
// The pair types with lane bodies (src/flat_cpu_kernels.h), canonical order: the one list
// behind the flat and trajectory kernel declarations and the per-ISA definitions.
#define TRAJLUT_FOR_EACH_LANE_PAIR(X, S) \
  X(Sphere, Sphere, S)                   \
  X(Sphere, Capsule, S)                  \
  X(Sphere, Obb, S)                      \
  X(Sphere, Aabb, S)                     \
  X(Capsule, Capsule, S)                 \
  X(Capsule, Obb, S)                     \
  X(Capsule, Aabb, S)                    \
  X(Obb, Obb, S)                         \
  X(Obb, Aabb, S)                        \
  X(Aabb, Aabb, S)
#define TRAJLUT_DECLARE_FLAT_KERNELS(A, B, S)                                                          \
  void flat_kernel(const A<S>* a, const B<S>* b, std::size_t n, DistanceResult<S>* out, bool swap); \
  void flat_kernel_distance(const A<S>* a, const B<S>* b, std::size_t n, S* out);
TRAJLUT_FOR_EACH_LANE_PAIR(TRAJLUT_DECLARE_FLAT_KERNELS, double)
TRAJLUT_FOR_EACH_LANE_PAIR(TRAJLUT_DECLARE_FLAT_KERNELS, float)

template <class A, class B, class = void>
struct HasFlatKernel : std::false_type {};
template <class A, class B>
struct HasFlatKernel<A, B,
                     std::void_t<decltype(flat_kernel_distance(std::declval<const A*>(), std::declval<const B*>(),
                                                               std::size_t{}, std::declval<scalar_t<A>*>()))>>
    : std::true_type {};

// out[0, n) for one chunk: the vectorized kernel of (A, B), or of (B, A)
// with swapped results (every unordered pair type has one).
template <class A, class B>
void flat_chunk(const A* a, const B* b, std::size_t n, DistanceResult<scalar_t<A>>* out) {
  static_assert(HasFlatKernel<A, B>::value || HasFlatKernel<B, A>::value, "no flat kernel for this pair type");
  if constexpr (HasFlatKernel<A, B>::value) flat_kernel(a, b, n, out, false);
  else flat_kernel(b, a, n, out, true);
}
template <class A, class B>
void flat_chunk_distance(const A* a, const B* b, std::size_t n, scalar_t<A>* out) {
  static_assert(HasFlatKernel<A, B>::value || HasFlatKernel<B, A>::value, "no flat kernel for this pair type");
  if constexpr (HasFlatKernel<A, B>::value) flat_kernel_distance(a, b, n, out);
  else flat_kernel_distance(b, a, n, out);
}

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
    detail::flat_chunk(a + begin, b + begin, end - begin, out + begin);
  });
}

template <class A, class B>
void flat_cpu_distance(const A* a, const B* b, std::size_t n, detail::scalar_t<A>* out, int n_threads = 1) {
  detail::check_flat_args<A, B>(a, b, n, out);
  parallel_for(n, n_threads, [&](std::size_t begin, std::size_t end) {
    detail::flat_chunk_distance(a + begin, b + begin, end - begin, out + begin);
  });
}

}  // namespace trajlut::collision
