#pragma once
// Flat pair-list kernels: one pair per thread, inputs and outputs contiguous.
#include <climits>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <algorithm>

#include "fast_path.cuh"
#include "trajlut/gpu_collision/batch_cuda.h"

namespace trajlut::collision::cuda {

namespace kernels {

// Threads per block: pair types without a fast path and the second pass.
constexpr int kFlatBlock = 256;
// First pass of the box pairs (fast_path.cuh).  Float: distances only fit
// 64 registers (61-64, 4 blocks of 256 per SM); full results 80 (76-78, 3
// blocks), except capsule-aabb, which keeps the 4 blocks it had uncapped
// (64 registers, 4 bytes spilled; 68 at 3 blocks).
template <class A, class B, bool kFull>
inline constexpr LaunchShape kFlatBoxShape = box_first_pass_shape<detail::scalar_t<A>>(
    kFull, kFull && !(detail::ShapeOf<A>::value == ShapeType::kCapsule && detail::ShapeOf<B>::value == ShapeType::kAabb)
               ? 3
               : 4);
template <class A, class B, bool kFull>
inline constexpr int kFlatThreads = kTwoPass<A, B> ? kFlatBoxShape<A, B, kFull>.threads : kFlatBlock;

// First pass over the list (the only pass for one-pass types); a block of
// kFlatThreads<A, B, kFull> threads.
template <class A, class B, bool kFull, class Out>
__device__ __forceinline__ void flat_pairs(const A* __restrict__ a, const B* __restrict__ b, std::size_t n,
                                           Out* __restrict__ out, unsigned* n_deferred, unsigned* deferred) {
  using S = detail::scalar_t<A>;
  const std::size_t stride = static_cast<std::size_t>(gridDim.x) * blockDim.x;
  // Two-pass types: a pair the fast path cannot certify goes to the list
  // (its slot is left to the second pass; rare, so one atomic each).
  const auto defer = [&](std::size_t i) {
    if constexpr (kTwoPass<A, B>) deferred[atomicAdd(n_deferred, 1u)] = static_cast<unsigned>(i);
  };
  if constexpr (kFull) {
    // Results go through shared memory and out as consecutive 4-byte words:
    // each thread storing its own 40- or 80-byte result makes every warp
    // store hit 32 slots that far apart (a fraction of the copy bandwidth,
    // where distances only reach nearly all of it).
    static_assert(sizeof(Out) % sizeof(unsigned) == 0, "result must be whole words");
    __shared__ Out staged[kFlatThreads<A, B, kFull>];
    for (std::size_t base = static_cast<std::size_t>(blockIdx.x) * blockDim.x; base < n; base += stride) {
      const std::size_t i = base + threadIdx.x;
      if (i < n && !first_pass_distance(a[i], b[i], staged[threadIdx.x])) defer(i);
      __syncthreads();
      const std::size_t count = min(static_cast<std::size_t>(blockDim.x), n - base);
      const int words = static_cast<int>(count * (sizeof(Out) / sizeof(unsigned)));
      const unsigned* src = reinterpret_cast<const unsigned*>(staged);
      unsigned* dst = reinterpret_cast<unsigned*>(out + base);
      for (int w = threadIdx.x; w < words; w += blockDim.x) dst[w] = src[w];
      __syncthreads();  // staged is rewritten by the next iteration
    }
  } else {
    for (std::size_t i = static_cast<std::size_t>(blockIdx.x) * blockDim.x + threadIdx.x; i < n; i += stride) {
      DistanceResult<S> r;
      if (first_pass_distance(a[i], b[i], r)) out[i] = r.distance;
      else defer(i);
    }
  }
}

template <class A, class B, bool kFull, class Out>
__global__ void __launch_bounds__(kFlatBlock) flat_kernel(const A* __restrict__ a, const B* __restrict__ b,
                                                          std::size_t n, Out* __restrict__ out,
                                                          unsigned* n_deferred, unsigned* deferred) {
  flat_pairs<A, B, kFull>(a, b, n, out, n_deferred, deferred);
}
template <class A, class B, bool kFull, class Out>
__global__ void __launch_bounds__(kFlatBoxShape<A, B, kFull>.threads, kFlatBoxShape<A, B, kFull>.min_blocks)
    flat_box_kernel(const A* __restrict__ a, const B* __restrict__ b, std::size_t n, Out* __restrict__ out,
                    unsigned* n_deferred, unsigned* deferred) {
  flat_pairs<A, B, kFull>(a, b, n, out, n_deferred, deferred);
}

// Second pass: the deferred pairs with the whole pair function, over the
// count the first pass left on the device (grid-stride; the host never waits).
template <class A, class B, bool kFull, class Out>
__global__ void __launch_bounds__(kFlatBlock) deferred_flat_kernel(const A* __restrict__ a,
                                                                   const B* __restrict__ b, Out* __restrict__ out,
                                                                   const unsigned* n_deferred,
                                                                   const unsigned* deferred) {
  const unsigned n = *n_deferred;
  for (unsigned e = blockIdx.x * blockDim.x + threadIdx.x; e < n; e += gridDim.x * blockDim.x) {
    const unsigned i = deferred[e];
    const DistanceResult<detail::scalar_t<A>> r = detail::pair_distance(a[i], b[i]);
    if constexpr (kFull) {
      out[i] = r;
    } else {
      out[i] = r.distance;
    }
  }
}

template <class A, class B, bool kFull, class Out>
void launch_flat_impl(const A* d_a, const B* d_b, std::size_t n, Out* d_out, DeferredList& deferred,
                      cudaStream_t stream) {
  if constexpr (!detail::kPairAvailable<A, B>) {
    throw std::runtime_error(std::string("launch_flat: no signed_distance for ") +
                             detail::shape_name(detail::ShapeOf<A>::value) + "-" +
                             detail::shape_name(detail::ShapeOf<B>::value) + " in this build");
  } else {
    if (n == 0) return;
    if (d_a == nullptr || d_b == nullptr || d_out == nullptr)
      throw std::invalid_argument("launch_flat: null device pointer for n > 0 pairs");
    unsigned* n_deferred = nullptr;
    unsigned* items = nullptr;
    if constexpr (kTwoPass<A, B>) {
      if (n > UINT_MAX)
        throw std::invalid_argument("launch_flat: " + std::to_string(n) +
                                    " box pairs in one launch exceed 2^32; split the list");
      deferred.prepare(n, 1, stream);
      n_deferred = deferred.counter(0);
      items = deferred.items();
    }
    // One pair per thread up to the grid limit; the grid-stride loop covers the rest.
    constexpr int threads = kFlatThreads<A, B, kFull>;
    const std::size_t blocks = (n + threads - 1) / threads;
    const unsigned grid = static_cast<unsigned>(std::min<std::size_t>(blocks, std::numeric_limits<int>::max()));
    if constexpr (kTwoPass<A, B>) {
      flat_box_kernel<A, B, kFull><<<grid, threads, 0, stream>>>(d_a, d_b, n, d_out, n_deferred, items);
    } else {
      flat_kernel<A, B, kFull><<<grid, threads, 0, stream>>>(d_a, d_b, n, d_out, n_deferred, items);
    }
    TRAJLUT_CUDA_CHECK(cudaGetLastError());
    if constexpr (kTwoPass<A, B>) {
      // Two blocks per SM: the deferred pairs are few (a few in 1e5).
      int device = 0;
      TRAJLUT_CUDA_CHECK(cudaGetDevice(&device));
      const unsigned grid2 = static_cast<unsigned>(2 * device_properties(device).multiProcessorCount);
      deferred_flat_kernel<A, B, kFull><<<grid2, kFlatBlock, 0, stream>>>(d_a, d_b, d_out, n_deferred, items);
      TRAJLUT_CUDA_CHECK(cudaGetLastError());
    }
  }
}

}  // namespace kernels

template <class A, class B>
void launch_flat(const A* d_a, const B* d_b, std::size_t n, DistanceResult<detail::scalar_t<A>>* d_out,
                 DeferredList& deferred, cudaStream_t stream) {
  kernels::launch_flat_impl<A, B, true>(d_a, d_b, n, d_out, deferred, stream);
}

template <class A, class B>
void launch_flat_distance(const A* d_a, const B* d_b, std::size_t n, detail::scalar_t<A>* d_out,
                          DeferredList& deferred, cudaStream_t stream) {
  kernels::launch_flat_impl<A, B, false>(d_a, d_b, n, d_out, deferred, stream);
}

template <class A, class B>
void flat_gpu(const std::vector<A>& a, const std::vector<B>& b,
              std::vector<DistanceResult<detail::scalar_t<A>>>& out) {
  if (a.size() != b.size())
    throw std::invalid_argument("flat_gpu: " + std::to_string(a.size()) + " A primitives but " +
                                std::to_string(b.size()) + " B primitives");
  const std::size_t n = a.size();
  out.resize(n);
  if (n == 0) return;
  init_device();
  const Stream stream;
  DeviceBuffer<A> d_a(n);
  DeviceBuffer<B> d_b(n);
  DeviceBuffer<DistanceResult<detail::scalar_t<A>>> d_out(n);
  DeferredList deferred;
  TRAJLUT_CUDA_CHECK(cudaMemcpyAsync(d_a.data(), a.data(), n * sizeof(A), cudaMemcpyHostToDevice, stream.get()));
  TRAJLUT_CUDA_CHECK(cudaMemcpyAsync(d_b.data(), b.data(), n * sizeof(B), cudaMemcpyHostToDevice, stream.get()));
  launch_flat(d_a.data(), d_b.data(), n, d_out.data(), deferred, stream.get());
  TRAJLUT_CUDA_CHECK(cudaMemcpyAsync(out.data(), d_out.data(), n * sizeof(out[0]), cudaMemcpyDeviceToHost,
                                     stream.get()));
  stream.synchronize();
}

// Explicit instantiations for one canonical pair type.
#define TRAJLUT_INSTANTIATE_FLAT(A, B)                                                                        \
  template void launch_flat<A, B>(const A*, const B*, std::size_t, DistanceResult<detail::scalar_t<A>>*,      \
                                  DeferredList&, cudaStream_t);                                               \
  template void launch_flat_distance<A, B>(const A*, const B*, std::size_t, detail::scalar_t<A>*, DeferredList&, \
                                           cudaStream_t);                                                     \
  template void flat_gpu<A, B>(const std::vector<A>&, const std::vector<B>&,                                  \
                               std::vector<DistanceResult<detail::scalar_t<A>>>&);

}  // namespace trajlut::collision::cuda
