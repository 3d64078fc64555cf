// One ISA's vectorized CPU kernels in one precision: compiled once per
// (TRAJLUT_CPU_ISA, TRAJLUT_CPU_SCALAR) with that ISA's -m flags,
// TRAJLUT_LANE_BYTES its register width, and -ffp-contract=off (see
// gpu_collision/CMakeLists.txt and flat_cpu_lanes.h).
#include "cpu_kernels_isa.h"
#include "flat_cpu_kernels.h"
#include "trajectory_cpu_kernels.h"

#if !defined(TRAJLUT_CPU_SCALAR)
#error "cpu_kernels_isa.cpp: TRAJLUT_CPU_SCALAR (double or float) must be defined"
#endif

namespace trajlut::collision::detail::TRAJLUT_CPU_ISA {

#define TRAJLUT_DEFINE_CPU_KERNELS(A, B, S) \
  TRAJLUT_FLAT_KERNELS(A, B, S)             \
  TRAJLUT_TRAJECTORY_KERNELS(A, B, S)
TRAJLUT_FOR_EACH_LANE_PAIR(TRAJLUT_DEFINE_CPU_KERNELS, TRAJLUT_CPU_SCALAR)
TRAJLUT_FOR_EACH_PRIMITIVE(TRAJLUT_PLACEMENT_KERNEL, TRAJLUT_CPU_SCALAR)

}  // namespace trajlut::collision::detail::TRAJLUT_CPU_ISA
