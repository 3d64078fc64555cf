#pragma once
// The vectorized CPU kernels of each instruction set, one namespace per ISA
// (avx512, avx2, sse2), defined in cpu_kernels_isa.cpp (compiled once per
// ISA and precision); cpu_kernels.cpp forwards the public detail::
// flat_kernel*, trajectory_kernel* and place_geometries to the ISA in use.  Same contracts as
// those (batch_flat.h, trajectory_cpu.h).
#include <cstddef>

#include "trajlut/gpu_collision/trajectory_cpu.h"
#include "trajlut/gpu_collision/batch_flat.h"

// Each ISA's kernels have the signatures of the public ones (batch_flat.h, trajectory_cpu.h).
#define TRAJLUT_DECLARE_CPU_KERNELS(A, B, S) \
  TRAJLUT_DECLARE_FLAT_KERNELS(A, B, S)      \
  TRAJLUT_DECLARE_TRAJECTORY_KERNELS(A, B, S)

namespace trajlut::collision::detail {
namespace avx512 {
TRAJLUT_FOR_EACH_LANE_PAIR(TRAJLUT_DECLARE_CPU_KERNELS, double)
TRAJLUT_FOR_EACH_LANE_PAIR(TRAJLUT_DECLARE_CPU_KERNELS, float)
TRAJLUT_FOR_EACH_PRIMITIVE(TRAJLUT_DECLARE_PLACEMENT, double)
TRAJLUT_FOR_EACH_PRIMITIVE(TRAJLUT_DECLARE_PLACEMENT, float)
}  // namespace avx512
namespace avx2 {
TRAJLUT_FOR_EACH_LANE_PAIR(TRAJLUT_DECLARE_CPU_KERNELS, double)
TRAJLUT_FOR_EACH_LANE_PAIR(TRAJLUT_DECLARE_CPU_KERNELS, float)
TRAJLUT_FOR_EACH_PRIMITIVE(TRAJLUT_DECLARE_PLACEMENT, double)
TRAJLUT_FOR_EACH_PRIMITIVE(TRAJLUT_DECLARE_PLACEMENT, float)
}  // namespace avx2
namespace sse2 {
TRAJLUT_FOR_EACH_LANE_PAIR(TRAJLUT_DECLARE_CPU_KERNELS, double)
TRAJLUT_FOR_EACH_LANE_PAIR(TRAJLUT_DECLARE_CPU_KERNELS, float)
TRAJLUT_FOR_EACH_PRIMITIVE(TRAJLUT_DECLARE_PLACEMENT, double)
TRAJLUT_FOR_EACH_PRIMITIVE(TRAJLUT_DECLARE_PLACEMENT, float)
}  // namespace sse2
}  // namespace trajlut::collision::detail
