// The frame-row kernel (trajlut/gpu_collision/frame_row_kernels.cuh) run as host
// code: its source compiled by g++ with the CUDA keywords shimmed, one
// std::thread per CUDA thread of a block and a barrier for __syncthreads,
// blocks one after another over one shared-memory array poisoned with NaN
// bytes before each block.  Its arguments come from the same row_args() and
// frame_row_layout() as DeviceModel::launch_rows.  So the kernel's indexing
// (warps to groups and pairs, shared-memory regions, the staged row, the
// frame loop) is checked here, without a GPU, against the CPU evaluator;
// trajlut-gpu-check checks the compiled device code on a GPU.
//
// Tolerance 0 (bit for bit) in float and double: the kernel calls the CPU
// path's own pair functions and placement in the same order, compiled for
// x86-64 without FMA contraction on either side.
#include <cuda_runtime_api.h>  // first: its keyword macros are replaced below

#undef __global__
#undef __device__
#undef __host__
#undef __forceinline__
#undef __launch_bounds__
#undef __grid_constant__
#undef __shared__
#undef __align__
#define __global__
#define __device__
#define __host__
#define __forceinline__ inline
#define __launch_bounds__(...)
#define __grid_constant__
#define __shared__
#define __align__(n) __attribute__((aligned(n)))

#include <cmath>
#include <condition_variable>
#include <cstring>
#include <mutex>
#include <thread>
#include <vector>

struct EmulatedDim {
  unsigned x = 0, y = 0, z = 0;
};
thread_local EmulatedDim threadIdx, blockIdx;
EmulatedDim blockDim, gridDim;

namespace {
// A reusable barrier for the threads of one emulated block (C++17 has no std::barrier).
class Barrier {
 public:
  void reset(int n) { n_ = n, waiting_ = 0, generation_ = 0; }
  void arrive_and_wait() {
    std::unique_lock<std::mutex> lock(m_);
    const long generation = generation_;
    if (++waiting_ == n_) {
      waiting_ = 0;
      ++generation_;
      cv_.notify_all();
    } else {
      cv_.wait(lock, [&] { return generation_ != generation; });
    }
  }

 private:
  std::mutex m_;
  std::condition_variable cv_;
  int n_ = 0, waiting_ = 0;
  long generation_ = 0;
};
Barrier g_block_barrier;
}  // namespace

void __syncthreads() { g_block_barrier.arrive_and_wait(); }

#include "trajlut/gpu_collision/frame_row_kernels.cuh"

// The kernel's dynamic shared memory (its block-scope extern declaration
// names this array); as large as an H100 block may opt in to (227 KB).
namespace trajlut::collision::cuda::kernels {
alignas(16) unsigned char shared_raw[227 * 1024];
}

#include <gtest/gtest.h>

#include "trajlut/test_support/random_scene.h"
#include "trajlut/test_support/scenario_frames.h"
#include "trajlut/common/scenario.h"
#include "trajlut/gpu_collision/batch.h"

namespace trajlut::collision {
namespace {

using testing::RandomScene;

// The kernel over n_frames frames on a grid of `blocks` blocks (fewer than
// frames: the kernel's frame loop), with the model's tables in host memory.
template <class S, class Out>
std::vector<Out> emulate(const CollisionModel& model, const std::vector<Pose<double>>& X_double, int n_frames,
                         unsigned blocks) {
  const ModelTables t = build_tables(model);
  const FrameRowLayout layout = frame_row_layout<S>(t);
  if (layout.shared_bytes(sizeof(Out)) > sizeof(cuda::kernels::shared_raw)) {
    ADD_FAILURE() << "the model needs " << layout.shared_bytes(sizeof(Out)) << " bytes of shared memory";
    return {};
  }
  const std::vector<detail::GeometryRecord<S>> records = geometry_records<S>(model);
  std::vector<std::vector<detail::GeometryRecord<S>>> geoms_a(t.groups.size()), geoms_b(t.groups.size());
  std::vector<cuda::kernels::RowGroupTables<S>> tables(t.groups.size());
  for (std::size_t gi = 0; gi < t.groups.size(); ++gi) {
    for (const int i : t.groups[gi].geoms_a) geoms_a[gi].push_back(records[i]);
    for (const int i : t.groups[gi].geoms_b) geoms_b[gi].push_back(records[i]);
    tables[gi] = {geoms_a[gi].data(), geoms_b[gi].data(), t.groups[gi].pairs.data()};
  }
  std::vector<Pose<S>> X(X_double.size());
  for (std::size_t i = 0; i < X.size(); ++i) X[i] = cast_pose<S>(X_double[i]);
  // Poisoned output: a slot the kernel does not write stays NaN.
  std::vector<Out> out(static_cast<std::size_t>(n_frames) * t.n_pairs);
  std::memset(static_cast<void*>(out.data()), 0xff, out.size() * sizeof(Out));
  // Scalars riding along with each frame (FrameCopy, as the soft-min rows'
  // inputs do), into a poisoned destination.
  const int per_frame = 57;
  std::vector<S> ride(static_cast<std::size_t>(n_frames) * per_frame), rode(ride.size());
  for (std::size_t i = 0; i < ride.size(); ++i) ride[i] = static_cast<S>(0.25 * static_cast<double>(i) + 1.0);
  std::memset(static_cast<void*>(rode.data()), 0xff, rode.size() * sizeof(S));
  const cuda::kernels::RowArgs<S> args = cuda::kernels::row_args(t, layout, tables.data(), X.data(), n_frames,
                                                                 cuda::FrameCopy<S>{ride.data(), rode.data(), per_frame});
  const int threads = cuda::kernels::row_threads(layout);
  gridDim.x = blocks;
  blockDim.x = static_cast<unsigned>(threads);
  for (unsigned b = 0; b < blocks; ++b) {
    std::memset(cuda::kernels::shared_raw, 0xff, sizeof(cuda::kernels::shared_raw));
    g_block_barrier.reset(threads);
    std::vector<std::thread> block;
    for (int i = 0; i < threads; ++i)
      block.emplace_back([&, i, b] {
        threadIdx.x = static_cast<unsigned>(i);
        blockIdx.x = b;
        cuda::kernels::frame_row_kernel<S, Out>(args, out.data());
      });
    for (std::thread& th : block) th.join();
  }
  EXPECT_EQ(std::memcmp(ride.data(), rode.data(), ride.size() * sizeof(S)), 0) << "the frame copy";
  return out;
}

template <class S>
void expect_kernel_equals_cpu(const CollisionModel& model, const std::vector<Pose<double>>& X, int n_frames,
                              unsigned blocks) {
  const Precision p = std::is_same_v<S, float> ? Precision::kFloat : Precision::kDouble;
  auto cpu = make_evaluator(model, Backend::kCpu, p);
  std::vector<DistanceResult<double>> ref;
  std::vector<double> ref_d;
  cpu->evaluate(X, n_frames, ref);
  cpu->evaluate_distances(X, n_frames, ref_d);

  const std::vector<DistanceResult<S>> full = emulate<S, DistanceResult<S>>(model, X, n_frames, blocks);
  const std::vector<S> dist = emulate<S, S>(model, X, n_frames, blocks);
  ASSERT_EQ(full.size(), ref.size());
  ASSERT_EQ(dist.size(), ref_d.size());
  std::size_t mismatched = 0, first = full.size();
  for (std::size_t i = 0; i < full.size(); ++i) {
    // The CPU evaluator hands out doubles; the kernel's S converted the same way.
    const DistanceResult<double> g = to_double(full[i]);
    const bool same = std::memcmp(&g, &ref[i], sizeof g) == 0 &&
                      std::memcmp(&ref_d[i], &ref[i].distance, sizeof(double)) == 0 &&
                      static_cast<double>(dist[i]) == ref_d[i] && !std::isnan(static_cast<double>(dist[i]));
    mismatched += !same;
    if (!same && first == full.size()) first = i;
  }
  EXPECT_EQ(mismatched, 0u) << "of " << full.size() << "; first at frame " << first / model.pairs.size() << " pair "
                            << first % model.pairs.size();
}

TEST(FrameRowEmulation, RandomModelAllPairTypesManyWarps) {
  RandomScene scene(91);
  const CollisionModel model = scene.model(12, 48);  // ten groups, ~1,000 pairs: 8 warps loop over ~35
  const int n_frames = 6;
  const std::vector<Pose<double>> X = scene.frames(n_frames, model.n_bodies);
  expect_kernel_equals_cpu<double>(model, X, n_frames, 4);  // 4 blocks, 6 frames: two blocks take two
  expect_kernel_equals_cpu<float>(model, X, n_frames, 4);
}

// The planner's models (capture: 3 groups in 4 warps; catch: 5 groups in 5
// warps, one of them a single pair), 12 random states on 6 blocks (an
// emulated block costs a thread per CUDA thread: a planner call's 30-40
// frames would take ~30 s here; the frame count does not change the indexing).
TEST(FrameRowEmulation, CaptureAndCatchModels) {
  for (const char* name : {"/capture.yaml", "/catch.yaml"}) {
    SCOPED_TRACE(name);
    const Scenario sc = load_scenario(std::string(TRAJLUT_EXAMPLES_DIR) + name);
    const ScenarioCollision col = sc.collision();
    const int n_frames = 12;
    const std::vector<Pose<double>> X = testing::scenario_frames(sc, col, n_frames);
    expect_kernel_equals_cpu<double>(col.model, X, n_frames, 6);
    expect_kernel_equals_cpu<float>(col.model, X, n_frames, 6);
  }
}

}  // namespace
}  // namespace trajlut::collision
