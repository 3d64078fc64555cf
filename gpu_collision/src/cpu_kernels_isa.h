#pragma once
// The vectorized CPU kernels of each instruction set, one namespace per ISA
// (avx512, avx2, sse2), defined in cpu_kernels_isa.cpp (compiled once per
// ISA and precision); cpu_kernels.cpp forwards the public detail::
// flat_kernel* and trajectory_kernel* to the ISA in use.  Same contracts as
// those (batch_flat.h, trajectory_cpu.h).
#include <cstddef>

#include "trajectory_cpu.h"
#include "trajlut/gpu_collision/batch_flat.h"

#define TRAJLUT_DECLARE_CPU_KERNELS(A, B, S)                                                              \
  void flat_kernel(const A<S>* a, const B<S>* b, std::size_t n, DistanceResult<S>* out, bool swap);       \
  void flat_kernel_distance(const A<S>* a, const B<S>* b, std::size_t n, S* out);                         \
  void trajectory_kernel(const GroupRun<A<S>, B<S>>& g, DistanceResult<double>* out);               \
  void trajectory_kernel_distance(const GroupRun<A<S>, B<S>>& g, double* out);
// The pair types with lane bodies (flat_cpu_kernels.h), canonical order.
#define TRAJLUT_FOR_EACH_LANE_PAIR(X, S) \
  X(Sphere, Sphere, S)                   \
  X(Sphere, Capsule, S)                  \
  X(Sphere, Obb, S)                      \
  X(Sphere, Aabb, S)                     \
  X(Capsule, Capsule, S)                 \
  X(Obb, Obb, S)                         \
  X(Obb, Aabb, S)

namespace trajlut::collision::detail {
namespace avx512 {
TRAJLUT_FOR_EACH_LANE_PAIR(TRAJLUT_DECLARE_CPU_KERNELS, double)
TRAJLUT_FOR_EACH_LANE_PAIR(TRAJLUT_DECLARE_CPU_KERNELS, float)
}  // namespace avx512
namespace avx2 {
TRAJLUT_FOR_EACH_LANE_PAIR(TRAJLUT_DECLARE_CPU_KERNELS, double)
TRAJLUT_FOR_EACH_LANE_PAIR(TRAJLUT_DECLARE_CPU_KERNELS, float)
}  // namespace avx2
namespace sse2 {
TRAJLUT_FOR_EACH_LANE_PAIR(TRAJLUT_DECLARE_CPU_KERNELS, double)
TRAJLUT_FOR_EACH_LANE_PAIR(TRAJLUT_DECLARE_CPU_KERNELS, float)
}  // namespace sse2
}  // namespace trajlut::collision::detail
