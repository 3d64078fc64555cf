// trajlut-bench-gpu-call: where the time of one planner-sized CUDA collision
// call goes, and the call plans (batch_cuda.h, CallPlan) side by side in one
// process.  A program, not a test: it prints tables (needs a GPU).
//
//   trajlut-bench-gpu-call [--scenario YAML]... [--frames F] [--calls N] [--sweep] [--help]
//
// Per scenario (default examples/capture.yaml and examples/catch.yaml), at
// its via-point count of frames (or F) of random states:
//  1. floors: what one operation plus a synchronize costs on this machine (a
//     4-byte memset; the poses' upload; the results' download; four memsets
//     in a row), so a call's time can be read as operations x floor;
//  2. per plan (per-group/copy = the call before the frame-row kernel;
//     frame-rows/copy; frame-rows/mapped = the auto plan at these sizes), full
//     results and distances only: the host wall time per call (median, 10th
//     and 90th percentile of N calls), the operations it enqueued, its host
//     stages (poses cast, enqueue, synchronize, results out of the pinned
//     buffer) and, in a second run with CUDA events between the stages, the
//     device time of upload / kernels / download; and whether the double
//     results are bit-identical to the CPU evaluator's (they must be);
//  3. overlap: per plan and mode the two-phase call (begin_evaluate, S us of
//     CPU spinning for S = 0, 20, 50, 100, finish): wall per call, the time
//     finish waited, and how much of the call the CPU work hid; the CPU
//     evaluator's time per call for scale;
//  4. the kernel time of each pair group alone (which pair type sets the
//     latency), in the frame-row kernel at the scenario's frames and at one
//     frame, and in that group's per-group kernels;
//  5. with --sweep, the same plans at 30 .. 8192 frames (full results): where
//     the frame-row kernel stops paying (kFrameRowsMaxFrames).
// Exit code 0 when every plan's double results equal the CPU's bit for bit;
// 77 when there is no usable CUDA device (ctest's SKIP_RETURN_CODE).
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "trajlut/common/scenario.h"
#include "trajlut/gpu_collision/batch.h"
#include "trajlut/gpu_collision/batch_cuda.h"
#include "trajlut/gpu_collision/cuda_support.h"
#include "trajlut/test_support/scenario_frames.h"

namespace tc = trajlut::collision;
namespace cu = trajlut::collision::cuda;

namespace {

using Clock = std::chrono::steady_clock;
constexpr int kNoGpuExit = 77;

// The call before the frame-row kernel, the frame-row kernel with copies and
// in place, and auto (at these sizes frame-rows/mapped).
constexpr const char* kPlans[] = {"per-group/copy", "frame-rows/copy", "frame-rows/mapped", "auto"};

struct Percentiles {
  double p10, median, p90;
};
Percentiles percentiles(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const auto at = [&](double q) { return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))]; };
  return {at(0.1), at(0.5), at(0.9)};
}

// Median microseconds of `op` followed by a synchronize of `stream`.
template <class F>
double floor_us(cudaStream_t stream, int calls, F&& op) {
  std::vector<double> t(calls);
  for (int i = 0; i < calls + 20; ++i) {
    const auto t0 = Clock::now();
    op();
    TRAJLUT_CUDA_CHECK(cudaStreamSynchronize(stream));
    if (i >= 20) t[i - 20] = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
  }
  return percentiles(t).median;
}

void print_floors(int n_poses, std::size_t n_results, int calls) {
  const cu::Stream stream;
  cu::DeviceBuffer<unsigned char> d(std::max<std::size_t>(n_results * sizeof(tc::DistanceResult<double>), 4));
  cu::PinnedBuffer<unsigned char> h;
  h.reserve(std::max<std::size_t>(n_results * sizeof(tc::DistanceResult<double>), 4));
  const std::size_t up = static_cast<std::size_t>(n_poses) * sizeof(tc::Pose<double>);
  const std::size_t full = n_results * sizeof(tc::DistanceResult<double>), dist = n_results * sizeof(double);
  const cudaStream_t s = stream.get();
  const double memset1 = floor_us(s, calls, [&] { TRAJLUT_CUDA_CHECK(cudaMemsetAsync(d.data(), 0, 4, s)); });
  const double memset4 = floor_us(s, calls, [&] {
    for (int i = 0; i < 4; ++i) TRAJLUT_CUDA_CHECK(cudaMemsetAsync(d.data(), 0, 4, s));
  });
  const auto copy = [&](std::size_t bytes, cudaMemcpyKind kind) {
    return floor_us(s, calls, [&] {
      void* dst = kind == cudaMemcpyHostToDevice ? static_cast<void*>(d.data()) : static_cast<void*>(h.data());
      const void* src = kind == cudaMemcpyHostToDevice ? static_cast<const void*>(h.data()) : d.data();
      TRAJLUT_CUDA_CHECK(cudaMemcpyAsync(dst, src, bytes, kind, s));
    });
  };
  std::printf("# floors, one operation + synchronize (median us): memset 4 B %.1f; 4 memsets %.1f; "
              "upload poses %zu B %.1f; download full %zu B %.1f; download distances %zu B %.1f\n",
              memset1, memset4, up, copy(up, cudaMemcpyHostToDevice), full, copy(full, cudaMemcpyDeviceToHost), dist,
              copy(dist, cudaMemcpyDeviceToHost));
}

bool same_bits(const std::vector<tc::DistanceResult<double>>& a, const std::vector<tc::DistanceResult<double>>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(a[0])) == 0;
}
bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(a[0])) == 0;
}

struct Timing {
  Percentiles wall;
  cu::CallProfile mean;  // host stages averaged over the timed calls; device stages from the profiled run
  cu::CallProfile last;
  bool bits_ok;
};

// N timed calls of `call` (after warm-up), then N/4 with events.
template <class F>
Timing time_calls(cu::CudaEvaluator<double>& e, int calls, F&& call) {
  for (int i = 0; i < 20; ++i) call();
  std::vector<double> wall(calls);
  cu::CallProfile sum;
  for (int i = 0; i < calls; ++i) {
    const auto t0 = Clock::now();
    call();
    wall[i] = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
    const cu::CallProfile& p = e.last_profile();
    sum.prepare_us += p.prepare_us;
    sum.enqueue_us += p.enqueue_us;
    sum.wait_us += p.wait_us;
    sum.finish_us += p.finish_us;
  }
  Timing t{percentiles(wall), sum, e.last_profile(), false};
  t.mean.prepare_us /= calls;
  t.mean.enqueue_us /= calls;
  t.mean.wait_us /= calls;
  t.mean.finish_us /= calls;
  e.set_profiling(true);
  const int profiled = std::max(1, calls / 4);
  double up = 0, kern = 0, down = 0;
  for (int i = 0; i < profiled; ++i) {
    call();
    up += e.last_profile().upload_us;
    kern += e.last_profile().kernels_us;
    down += e.last_profile().download_us;
  }
  e.set_profiling(false);
  t.mean.upload_us = static_cast<float>(up / profiled);
  t.mean.kernels_us = static_cast<float>(kern / profiled);
  t.mean.download_us = static_cast<float>(down / profiled);
  return t;
}

void print_header() {
  std::printf("%-18s %-5s %-18s %4s %8s %8s %8s | %7s %7s %7s %7s | %7s %7s %7s | %s\n", "plan", "mode", "used", "ops",
              "median", "p10", "p90", "prep", "enqueue", "wait", "finish", "dev up", "kernels", "down", "bits vs CPU");
}
void print_row(const char* plan, const char* mode, const Timing& t) {
  const std::string used = cu::call_plan_name({t.last.kernels, t.last.io});
  std::printf("%-18s %-5s %-18s %4d %8.1f %8.1f %8.1f | %7.1f %7.1f %7.1f %7.1f | %7.1f %7.1f %7.1f | %s\n", plan, mode,
              used.c_str(), t.last.operations, t.wall.median, t.wall.p10, t.wall.p90, t.mean.prepare_us, t.mean.enqueue_us,
              t.mean.wait_us, t.mean.finish_us, t.mean.upload_us, t.mean.kernels_us, t.mean.download_us,
              t.bits_ok ? "identical" : "DIFFERENT");
  std::fflush(stdout);
}

bool g_all_identical = true;

// Busy CPU work for `us` microseconds (the planner's cost and constraint rows
// between begin_evaluate and finish).
void spin_for(double us) {
  const auto end = Clock::now() + std::chrono::duration<double, std::micro>(us);
  while (Clock::now() < end) {
  }
}

// The two-phase call with CPU work in between: begin_evaluate, `spin_us` of
// spinning, finish.  Per plan and mode: the wall time per call (median), the
// time finish spent waiting for the GPU (mean of the profile's wait_us), and
// how much of the call the spinning hid: hidden = wall(0) + spin - wall(spin)
// (the whole call's wall(0) when the GPU's part fits in the spin).  The
// results of the last call must equal the CPU's bit for bit.
void print_overlap(const tc::CollisionModel& model, const std::vector<tc::Pose<double>>& X, int frames, int calls,
                   const std::vector<tc::DistanceResult<double>>& ref, const std::vector<double>& ref_d) {
  constexpr double kSpinsUs[] = {0, 20, 50, 100};
  auto cpu1 = tc::make_evaluator(model, tc::Backend::kCpu, tc::Precision::kDouble);
  std::vector<tc::DistanceResult<double>> full;
  std::vector<double> dist;
  const auto cpu_us = [&](auto&& call) {
    for (int i = 0; i < 20; ++i) call();
    std::vector<double> t(calls);
    for (int i = 0; i < calls; ++i) {
      const auto t0 = Clock::now();
      call();
      t[i] = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
    }
    return percentiles(t).median;
  };
  std::printf("# overlap: begin_evaluate, S us of CPU spin, finish (double, median of %d calls): wall per call, "
              "wall - S, finish's wait for the GPU (mean), hidden = wall(0) + S - wall(S); the CPU evaluator "
              "(1 thread, the planner's) for scale: full %.1f us, dist %.1f us per call\n",
              calls, cpu_us([&] { cpu1->evaluate(X, frames, full); }),
              cpu_us([&] { cpu1->evaluate_distances(X, frames, dist); }));
  for (const char* p : kPlans) {
    cu::CudaEvaluator<double> gpu(model, cu::parse_call_plan(p));
    for (const tc::ResultMode mode : {tc::ResultMode::kFull, tc::ResultMode::kDistances}) {
      const bool is_full = mode == tc::ResultMode::kFull;
      double wall0 = 0;
      for (const double spin : kSpinsUs) {
        const auto call = [&] {
          gpu.begin_evaluate(X, frames, mode);
          spin_for(spin);
          if (is_full) {
            gpu.finish(full);
          } else {
            gpu.finish(dist);
          }
        };
        for (int i = 0; i < 20; ++i) call();
        std::vector<double> wall(calls);
        double wait = 0;
        for (int i = 0; i < calls; ++i) {
          const auto t0 = Clock::now();
          call();
          wall[i] = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
          wait += gpu.last_profile().wait_us;
        }
        const double median = percentiles(wall).median;
        if (spin == 0) wall0 = median;
        const bool ok = is_full ? same_bits(full, ref) : same_bits(dist, ref_d);
        g_all_identical = g_all_identical && ok;
        const std::string used = cu::call_plan_name({gpu.last_profile().kernels, gpu.last_profile().io});
        std::printf("overlap %-18s %-4s (%-17s) spin %5.0f us: wall %7.1f, wall-spin %7.1f, wait %7.1f, hidden %7.1f us"
                    " | %s\n",
                    p, is_full ? "full" : "dist", used.c_str(), spin, median, median - spin, wait / calls,
                    wall0 + spin - median, ok ? "identical" : "DIFFERENT");
        std::fflush(stdout);
      }
    }
  }
}

void run_scenario(const std::string& path, int frames_arg, int calls, bool sweep) {
  const trajlut::Scenario sc = trajlut::load_scenario(path);
  const trajlut::ScenarioCollision col = sc.collision();
  const tc::CollisionModel& model = col.model;
  const int frames = frames_arg > 0 ? frames_arg : sc.n_via;
  const std::vector<tc::Pose<double>> X = tc::testing::scenario_frames(sc, col, frames);
  const tc::ModelTables tables = tc::build_tables(model);
  std::string groups;
  for (const tc::PairGroup& g : tables.groups)
    groups += std::string(groups.empty() ? "" : ", ") + tc::detail::shape_name(g.type_a) + "-" +
              tc::detail::shape_name(g.type_b) + " " + std::to_string(g.pairs.size());
  const std::size_t n = static_cast<std::size_t>(frames) * model.pairs.size();
  std::printf("\n## %s: %d bodies, %zu geometries, %zu pairs in %zu groups (%s), %d frames (random states); "
              "%zu results: full %zu B, distances %zu B, poses %zu B\n",
              path.c_str(), model.n_bodies, model.geometries.size(), model.pairs.size(), tables.groups.size(),
              groups.c_str(), frames, n, n * sizeof(tc::DistanceResult<double>), n * sizeof(double),
              X.size() * sizeof(tc::Pose<double>));
  print_floors(static_cast<int>(X.size()), n, calls);

  auto cpu = tc::make_evaluator(model, tc::Backend::kCpu, tc::Precision::kDouble, tc::EvaluatorOptions{0});
  std::vector<tc::DistanceResult<double>> ref, full;
  std::vector<double> ref_d, dist;
  cpu->evaluate(X, frames, ref);
  cpu->evaluate_distances(X, frames, ref_d);
  std::printf("# us per call (double): host wall median / p10 / p90 of %d calls; prep/enqueue/wait/finish: host "
              "stages (mean); dev: CUDA events between the stages (%d more calls, events on); ops: operations "
              "enqueued\n",
              calls, std::max(1, calls / 4));
  print_header();
  for (const char* p : kPlans) {
    cu::CudaEvaluator<double> gpu(model, cu::parse_call_plan(p));
    Timing tf = time_calls(gpu, calls, [&] { gpu.evaluate(X, frames, full); });
    tf.bits_ok = same_bits(full, ref);
    print_row(p, "full", tf);
    Timing td = time_calls(gpu, calls, [&] { gpu.evaluate_distances(X, frames, dist); });
    td.bits_ok = same_bits(dist, ref_d);
    print_row(p, "dist", td);
    g_all_identical = g_all_identical && tf.bits_ok && td.bits_ok;
  }
  print_overlap(model, X, frames, calls / 2, ref, ref_d);
  // The kernel time of each pair group alone (the model's geometries, that
  // group's pairs): the frame-row kernel lasts as long as its slowest warp,
  // so this says which pair type sets the call's latency.
  std::printf("# per pair group alone, full results: device us of the kernels (CUDA events, mean) of frame-rows/copy "
              "at %d frames and at 1 frame (one block: its latency without other blocks), and of per-group/copy at %d "
              "frames (that group's own kernels and, for box pairs, the counter reset and second pass)\n",
              frames, frames);
  const std::vector<tc::Pose<double>> X1(X.begin(), X.begin() + model.n_bodies);
  for (const tc::PairGroup& g : tables.groups) {
    tc::CollisionModel sub = model;
    sub.pairs.clear();
    for (const tc::PairRef& r : g.pairs) sub.pairs.push_back(model.pairs[r.pair]);
    cu::CudaEvaluator<double> rows(sub, cu::parse_call_plan("frame-rows/copy"));
    const Timing t = time_calls(rows, calls / 4, [&] { rows.evaluate(X, frames, full); });
    const Timing t1 = time_calls(rows, calls / 4, [&] { rows.evaluate(X1, 1, full); });
    cu::CudaEvaluator<double> per_group(sub, cu::parse_call_plan("per-group/copy"));
    const Timing tg = time_calls(per_group, calls / 4, [&] { per_group.evaluate(X, frames, full); });
    std::printf("  %s-%s %zu pairs: kernels %.1f us, call median %.1f us; 1 frame: kernels %.1f us; per-group: "
                "kernels %.1f us (%d ops), call median %.1f us\n",
                tc::detail::shape_name(g.type_a), tc::detail::shape_name(g.type_b), g.pairs.size(), t.mean.kernels_us,
                t.wall.median, t1.mean.kernels_us, tg.mean.kernels_us, tg.last.operations, tg.wall.median);
  }
  if (!sweep) return;
  std::printf("# sweep, full results (double): median us per call, and M pairs/s\n%8s", "frames");
  for (const char* p : kPlans) std::printf(" %24s", p);
  std::printf("\n");
  for (const int f : {30, 64, 128, 256, 512, 1024, 2048, 8192}) {
    const std::vector<tc::Pose<double>> Xf = tc::testing::scenario_frames(sc, col, f);
    cpu->evaluate(Xf, f, ref);
    std::printf("%8d", f);
    const int reps = std::max(10, calls * 30 / f);
    for (const char* p : kPlans) {
      cu::CudaEvaluator<double> gpu(model, cu::parse_call_plan(p));
      const Timing t = time_calls(gpu, reps, [&] { gpu.evaluate(Xf, f, full); });
      const bool ok = same_bits(full, ref);
      g_all_identical = g_all_identical && ok;
      const double pairs = static_cast<double>(f) * static_cast<double>(model.pairs.size());
      std::printf("   %8.1f us %7.1f M/s%s", t.wall.median, pairs / t.wall.median, ok ? " " : "!");
    }
    std::printf("\n");
    std::fflush(stdout);
  }
  std::printf("# (! after a cell: not bit-identical to the CPU)\n");
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> scenarios;
  int frames = 0, calls = 2000;
  bool sweep = false;
  CLI::App app{"trajlut-bench-gpu-call: where the time of a planner-sized CUDA collision call goes, per call plan"};
  app.add_option("--scenario", scenarios, "scenario (repeatable; default examples/capture.yaml and examples/catch.yaml)")
      ->check(CLI::ExistingFile);
  app.add_option("--frames", frames, "frames per call (default: the scenario's via points)")->check(CLI::PositiveNumber);
  app.add_option("--calls", calls, "calls timed per plan and mode")->capture_default_str()->check(CLI::Range(10, 1 << 30));
  app.add_flag("--sweep", sweep, "also the plans at 30 .. 8192 frames");
  CLI11_PARSE(app, argc, argv);
  if (!tc::cuda_available()) {
    std::printf("trajlut-bench-gpu-call: no usable CUDA device, nothing measured\n");
    return kNoGpuExit;
  }
  if (scenarios.empty()) scenarios = {"examples/capture.yaml", "examples/catch.yaml"};
  try {
    const int dev = cu::init_device();
    std::printf("# trajlut-bench-gpu-call on %s; kFrameRowsMaxFrames %d\n", cu::device_properties(dev).name,
                cu::kFrameRowsMaxFrames);
    for (const std::string& s : scenarios) run_scenario(s, frames, calls, sweep);
  } catch (const std::exception& e) {
    std::printf("ERROR: %s\n", e.what());
    return 1;
  }
  std::printf("\nRESULT: %s\n", g_all_identical ? "every plan bit-identical to the CPU" : "FAIL: a plan differs");
  return g_all_identical ? 0 : 1;
}
