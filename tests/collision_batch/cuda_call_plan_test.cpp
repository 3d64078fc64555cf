// The CUDA call plans' names (batch_cuda.h): host code, runnable without a
// GPU; TRAJLUT_CUDA_CALL and the GPU programs (trajlut-bench-gpu-call,
// trajlut-gpu-check) name plans this way.
#include <gtest/gtest.h>

#include <cstdlib>
#include <stdexcept>
#include <string>

#if defined(TRAJLUT_HAVE_CUDA)
#include "trajlut/gpu_collision/batch_cuda.h"

namespace trajlut::collision::cuda {
namespace {

TEST(CudaCallPlan, EveryNameRoundTrips) {
  for (const char* k : {"auto", "per-group", "frame-rows"})
    for (const char* io : {"auto", "copy", "mapped"}) {
      const std::string name = std::string(k) + "/" + io;
      EXPECT_EQ(call_plan_name(parse_call_plan(name)), name);
      EXPECT_EQ(call_plan_name(parse_call_plan(name + "/stream")), name + "/stream");
      EXPECT_EQ(call_plan_name(parse_call_plan(name + "/auto")), name) << "the default launch is not written";
    }
  const CallPlan rows = parse_call_plan("frame-rows/mapped");
  EXPECT_EQ(rows.kernels, CallKernels::kFrameRows);
  EXPECT_EQ(rows.io, CallIo::kMapped);
  EXPECT_EQ(rows.launch, CallLaunch::kAuto);
  EXPECT_EQ(parse_call_plan("auto/auto/stream").launch, CallLaunch::kStream);
  const CallPlan old = parse_call_plan("per-group/copy");
  EXPECT_EQ(old.kernels, CallKernels::kPerGroup);
  EXPECT_EQ(old.io, CallIo::kCopy);
}

TEST(CudaCallPlan, KernelsAloneMeansAutoIo) {
  EXPECT_EQ(call_plan_name(parse_call_plan("auto")), "auto/auto");
  EXPECT_EQ(call_plan_name(parse_call_plan("frame-rows")), "frame-rows/auto");
}

TEST(CudaCallPlan, UnknownWordsAreRejectedWithTheValidOnes) {
  for (const char* bad : {"", "rows/mapped", "frame-rows/zero-copy", "per-group/", "/copy", "frame-rows/mapped/x",
                          "auto/auto/graph", "auto//stream", "auto/mapped/", "auto/auto/stream/x"}) {
    try {
      parse_call_plan(bad);
      ADD_FAILURE() << "'" << bad << "' was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("per-group or frame-rows"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("auto or stream"), std::string::npos) << e.what();
    }
  }
}

TEST(CudaCallPlan, EnvironmentVariable) {
  ASSERT_EQ(setenv("TRAJLUT_CUDA_CALL", "per-group/copy", 1), 0);
  EXPECT_EQ(call_plan_name(default_call_plan()), "per-group/copy");
  ASSERT_EQ(setenv("TRAJLUT_CUDA_CALL", "frame-rows/sideways", 1), 0);
  EXPECT_THROW(default_call_plan(), std::invalid_argument);
  ASSERT_EQ(setenv("TRAJLUT_CUDA_CALL", "auto", 1), 0);
  EXPECT_EQ(call_plan_name(default_call_plan()), "auto/auto");
  // Empty or unset: the verified plan (kVerifiedCallPlan), auto/auto.
  ASSERT_EQ(setenv("TRAJLUT_CUDA_CALL", "", 1), 0);
  EXPECT_EQ(call_plan_name(default_call_plan()), "auto/auto");
  ASSERT_EQ(unsetenv("TRAJLUT_CUDA_CALL"), 0);
  EXPECT_EQ(call_plan_name(default_call_plan()), "auto/auto");
}

}  // namespace
}  // namespace trajlut::collision::cuda
#endif
