#pragma once
// Runs f() once per instruction set of the vectorized CPU kernels that this
// machine has (detail::set_cpu_isa), each under a SCOPED_TRACE naming it;
// the default ISA is restored afterwards, also when f() fails.  Every ISA
// build must equal the scalar bodies, not only the one the dispatch picks.
#include <gtest/gtest.h>

#include <string>

#include "trajlut/gpu_collision/batch_flat.h"

namespace trajlut::collision::testing {

template <class F>
void for_each_cpu_isa(F&& f) {
  using detail::CpuIsa;
  struct Restore {
    CpuIsa isa = detail::cpu_isa();
    ~Restore() { detail::set_cpu_isa(isa); }
  } restore;
  int ran = 0;
  for (const CpuIsa isa : {CpuIsa::kSse2, CpuIsa::kAvx2, CpuIsa::kAvx512}) {
    if (!detail::cpu_supports(isa)) continue;
    SCOPED_TRACE(std::string("CPU kernels ISA ") + detail::cpu_isa_name(isa));
    detail::set_cpu_isa(isa);
    f();
    ++ran;
    if (::testing::Test::HasFatalFailure()) return;
  }
  EXPECT_GE(ran, 1);
}

}  // namespace trajlut::collision::testing
