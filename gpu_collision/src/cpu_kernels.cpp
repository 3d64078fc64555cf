// The vectorized CPU kernels' entry points: each forwards to the kernel of
// the ISA in use (cpu_kernels_isa.h), by default the best this CPU has.
#include <atomic>
#include <stdexcept>
#include <string>

#include "cpu_kernels_isa.h"

namespace trajlut::collision::detail {

// AVX-512: the cpu_kernels_isa.cpp build's -mavx512f -mavx512dq -mavx512vl -mavx512bw.
bool cpu_supports(CpuIsa isa) {
  __builtin_cpu_init();
  switch (isa) {
    case CpuIsa::kSse2: return true;  // the x86-64 baseline
    case CpuIsa::kAvx2: return __builtin_cpu_supports("avx2");
    case CpuIsa::kAvx512:
      return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
             __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512bw");
  }
  return false;
}

namespace {
CpuIsa best_isa() {
  if (cpu_supports(CpuIsa::kAvx512)) return CpuIsa::kAvx512;
  if (cpu_supports(CpuIsa::kAvx2)) return CpuIsa::kAvx2;
  return CpuIsa::kSse2;
}
std::atomic<CpuIsa> g_isa{best_isa()};
}  // namespace

const char* cpu_isa_name(CpuIsa isa) {
  switch (isa) {
    case CpuIsa::kSse2: return "sse2";
    case CpuIsa::kAvx2: return "avx2";
    case CpuIsa::kAvx512: return "avx512";
  }
  return "unknown";
}
CpuIsa cpu_isa_from_name(const std::string& name) {
  for (const CpuIsa isa : {CpuIsa::kAvx512, CpuIsa::kAvx2, CpuIsa::kSse2})
    if (name == cpu_isa_name(isa)) return isa;
  throw std::invalid_argument("unknown CPU ISA '" + name + "': expected avx512, avx2 or sse2");
}
CpuIsa cpu_isa() { return g_isa.load(std::memory_order_relaxed); }
void set_cpu_isa(CpuIsa isa) {
  if (!cpu_supports(isa))
    throw std::invalid_argument(std::string("set_cpu_isa: this CPU lacks ") + cpu_isa_name(isa));
  g_isa.store(isa, std::memory_order_relaxed);
}

#define TRAJLUT_DISPATCH(call)                          \
  switch (cpu_isa()) {                                  \
    case CpuIsa::kAvx512: return avx512::call;          \
    case CpuIsa::kAvx2: return avx2::call;              \
    case CpuIsa::kSse2: return sse2::call;              \
  }                                                     \
  throw std::logic_error("trajlut::collision: unknown CpuIsa")
#define TRAJLUT_DEFINE_DISPATCH(A, B, S)                                                                   \
  void flat_kernel(const A<S>* a, const B<S>* b, std::size_t n, DistanceResult<S>* out, bool swap) {       \
    TRAJLUT_DISPATCH(flat_kernel(a, b, n, out, swap));                                                     \
  }                                                                                                        \
  void flat_kernel_distance(const A<S>* a, const B<S>* b, std::size_t n, S* out) {                         \
    TRAJLUT_DISPATCH(flat_kernel_distance(a, b, n, out));                                                  \
  }                                                                                                        \
  void trajectory_kernel(const GroupRun<A<S>, B<S>>& g, DistanceResult<double>* out) {                   \
    TRAJLUT_DISPATCH(trajectory_kernel(g, out));                                                           \
  }                                                                                                        \
  void trajectory_kernel_distance(const GroupRun<A<S>, B<S>>& g, double* out) {                            \
    TRAJLUT_DISPATCH(trajectory_kernel_distance(g, out));                                                  \
  }
TRAJLUT_FOR_EACH_LANE_PAIR(TRAJLUT_DEFINE_DISPATCH, double)
TRAJLUT_FOR_EACH_LANE_PAIR(TRAJLUT_DEFINE_DISPATCH, float)
#define TRAJLUT_DEFINE_PLACEMENT_DISPATCH(P, S)                                                \
  void place_geometries(const PlacementSide<S>& side, const Pose<S>* X_W, P<S>* placed) {      \
    TRAJLUT_DISPATCH(place_geometries(side, X_W, placed));                                       \
  }
TRAJLUT_FOR_EACH_PRIMITIVE(TRAJLUT_DEFINE_PLACEMENT_DISPATCH, double)
TRAJLUT_FOR_EACH_PRIMITIVE(TRAJLUT_DEFINE_PLACEMENT_DISPATCH, float)

}  // namespace trajlut::collision::detail
