// trajlut-gpu-check: the CUDA batch path against the CPU batch path on the
// same inputs, on a machine with a GPU (not part of ctest: CI has no GPU).
//
//   trajlut-gpu-check [--pairs N] [--frames F] [--scenario YAML] [--help]
//
// 1. Flat lists: N (default 10 M) random pairs per pair type, float and
//    double; GPU output poisoned with NaN before each launch.
// 2. Trajectory layout through the CUDA BatchEvaluator (full, distances,
//    per-frame minimum) with each call plan (per-group kernels with copies,
//    the frame-row kernel in place in pinned memory and with copies): a
//    random 12-body, 48-geometry model over F frames, and the collision model
//    of a scenario (default examples/capture.yaml) at F random joint
//    configurations; four evaluators used at once from four threads; a
//    planner-like sequence of calls of the default plan; the two-phase call
//    (begin_evaluate / finish) of each plan at 40 frames with the caller's
//    poses overwritten between the two, and its misuse errors.
// Double must be bit-identical to the CPU (the planner's GPU and CPU runs
// reach the same optimum only so): every field of every result, 0 ulp; the
// mismatches are counted and any one fails the check.  Float keeps the
// tolerances below (nvcc contracts into fused multiply-adds there).
// Exit code 0 only when every check passes; 77 when there is no usable CUDA
// device (nothing checked: ctest's SKIP_RETURN_CODE).
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "trajlut/common/scenario.h"
#include "trajlut/gpu_collision/batch.h"
#include "trajlut/gpu_collision/batch_cuda.h"
#include "trajlut/gpu_collision/batch_flat.h"
#include "trajlut/test_support/random_scene.h"
#include "trajlut/test_support/scenario_frames.h"

namespace tc = trajlut::collision;
using tc::testing::RandomScene;

namespace {

constexpr int kNoGpuExit = 77;

// Float GPU vs CPU tolerances.  Both run the same source; nvcc contracts
// a*b+c into fused multiply-adds in float (not in double: --fmad=false) and
// g++ (x86-64) does not, so float results differ by rounding of quantities
// of order 1 m.  Distance: tens of ulp expected (float ulp at 1 m: 1.2e-7);
// the bound leaves ~1000x margin for cancellation (penetration = difference
// of projections) and is still far below any geometric bug (>= 1e-3 m).
//   distance     every pair: |d_gpu - d_cpu| <= distance
//   consistency  every GPU result: |p_B - p_A - d n| and ||n| - 1| <= consistency
//                (about 100 ulp: a few roundings of O(1) coordinates)
//   normal       |n_gpu - n_cpu| <= normal for kAgreement of the pairs: the
//                normal may flip where two separating axes tie within rounding
// Witness points are counted but not judged: on a flat contact (parallel
// faces, parallel segments, every AABB-AABB face contact) a whole set of
// witness pairs is valid, and rounding picks another one of them.
template <class S> struct Tol;
template <> struct Tol<float> { static constexpr double distance = 1e-4, consistency = 1e-5, normal = 1e-3; };
constexpr double kAgreement = 0.999;

bool g_all_pass = true;

double vec_diff(const tc::Vec3<float>& a, const tc::Vec3<float>& b) {
  return std::max({std::abs(double(a.x) - b.x), std::abs(double(a.y) - b.y), std::abs(double(a.z) - b.z)});
}

struct Comparison {
  std::size_t n = 0;
  double max_abs_d = 0, max_rel_d = 0, max_point = 0, max_normal = 0, max_inconsistency = 0;
  std::size_t bad_distance = 0, inconsistent = 0, normal_mismatch = 0, point_mismatch = 0;
  static double worst(double a, double b) { return std::isnan(b) ? INFINITY : std::max(a, b); }
  // NaN (an unwritten, poisoned slot) fails every test below: !(x <= tol).
  template <class S>
  void add(double d_gpu, double d_cpu, double point, double normal, double inconsistency) {
    ++n;
    const double ad = std::abs(d_gpu - d_cpu);
    bad_distance += !(ad <= Tol<S>::distance);
    inconsistent += !(inconsistency <= Tol<S>::consistency);
    normal_mismatch += !(normal <= Tol<S>::normal);
    point_mismatch += !(point <= Tol<S>::normal);
    max_abs_d = worst(max_abs_d, ad);
    max_rel_d = worst(max_rel_d, ad / std::max(std::abs(d_cpu), 1e-6));
    max_point = worst(max_point, point);
    max_normal = worst(max_normal, normal);
    max_inconsistency = worst(max_inconsistency, inconsistency);
  }
  template <class S>
  void add_result(const tc::DistanceResult<S>& g, const tc::DistanceResult<S>& c) {
    const double point = std::max(vec_diff(g.p_WCa, c.p_WCa), vec_diff(g.p_WCb, c.p_WCb));
    const tc::Vec3<S> e = (g.p_WCb - g.p_WCa) - g.distance * g.n_AB_W;
    const double inconsistency =
        std::max({std::abs(double(e.x)), std::abs(double(e.y)), std::abs(double(e.z)),
                  std::abs(std::sqrt(double(tc::squared_norm(g.n_AB_W))) - 1.0)});
    add<S>(g.distance, c.distance, point, vec_diff(g.n_AB_W, c.n_AB_W), inconsistency);
  }
  bool pass() const {
    return n > 0 && bad_distance == 0 && inconsistent == 0 && double(normal_mismatch) <= (1 - kAgreement) * double(n);
  }
};

template <class S>
void report(const std::string& name, const Comparison& c) {
  const bool ok = c.pass();
  g_all_pass = g_all_pass && ok;
  std::printf("%-34s %9zu %8.1e %8.1e %8.1e %8.1e %8.1e %6zu %6zu %7zu %7zu  %s\n", name.c_str(), c.n, c.max_abs_d,
              c.max_rel_d, c.max_inconsistency, c.max_normal, c.max_point, c.bad_distance, c.inconsistent,
              c.normal_mismatch, c.point_mismatch, ok ? "PASS" : "FAIL");
  std::fflush(stdout);
}

// Double: bit-identical or a mismatch.  Counts the results with any field
// differing in any bit (NaN from a poisoned, unwritten slot differs from
// every CPU value: the CPU never gives NaN), per field, and the largest
// distance difference in ulp for the diagnosis.
std::uint64_t ordered_bits(double x) {
  std::uint64_t u;
  std::memcpy(&u, &x, sizeof u);
  return (u >> 63) ? ~u : (u | (std::uint64_t(1) << 63));
}
bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
bool same_bits(const tc::Vec3<double>& a, const tc::Vec3<double>& b) {
  return same_bits(a.x, b.x) && same_bits(a.y, b.y) && same_bits(a.z, b.z);
}

struct BitCheck {
  std::size_t n = 0, mismatched = 0, distance = 0, points = 0, normal = 0, pair_index = 0;
  std::uint64_t max_ulp = 0;
  void add_distance(double g, double c) {
    ++n;
    const bool d_ok = same_bits(g, c);
    distance += !d_ok;
    mismatched += !d_ok;
    if (!d_ok) {
      const std::uint64_t a = ordered_bits(g), b = ordered_bits(c);
      max_ulp = std::isnan(g) ? UINT64_MAX : std::max(max_ulp, a > b ? a - b : b - a);
    }
  }
  void add_result(const tc::DistanceResult<double>& g, const tc::DistanceResult<double>& c) {
    add_distance(g.distance, c.distance);
    const bool p_ok = same_bits(g.p_WCa, c.p_WCa) && same_bits(g.p_WCb, c.p_WCb);
    const bool n_ok = same_bits(g.n_AB_W, c.n_AB_W);
    points += !p_ok;
    normal += !n_ok;
    mismatched += same_bits(g.distance, c.distance) && !(p_ok && n_ok);
  }
  void add_minimum(const tc::FrameMinimum& g, const tc::FrameMinimum& c) {
    add_distance(g.distance, c.distance);
    const bool pair_ok = g.pair == c.pair;
    pair_index += !pair_ok;
    mismatched += same_bits(g.distance, c.distance) && !pair_ok;
  }
  bool pass() const { return n > 0 && mismatched == 0; }
};

void report_bits(const std::string& name, const BitCheck& c) {
  const bool ok = c.pass();
  g_all_pass = g_all_pass && ok;
  std::printf("%-40s %9zu  mismatched %zu (distance %zu, witnesses %zu, normal %zu, pair %zu), max %llu ulp  %s\n",
              name.c_str(), c.n, c.mismatched, c.distance, c.points, c.normal, c.pair_index,
              static_cast<unsigned long long>(c.max_ulp), ok ? "PASS" : "FAIL");
  std::fflush(stdout);
}

void header(const char* what) {
  std::printf("\n%s\n%-34s %9s %8s %8s %8s %8s %8s %6s %6s %7s %7s\n", what, "case", "n", "max|dd|", "max rel",
              "max inc", "max|dn|", "max|dp|", "bad d", "inc", "n diff", "p diff");
}

template <class A, class B>
void check_flat(const char* name, std::size_t n, std::uint64_t seed) {
  using S = tc::detail::scalar_t<A>;
  std::vector<A> a(n);
  std::vector<B> b(n);
  // Generation in 64 seeded chunks over all cores: reproducible for any core count.
  const std::size_t chunks = 64;
  tc::parallel_for(chunks, 0, [&](std::size_t c0, std::size_t c1) {
    for (std::size_t c = c0; c < c1; ++c) {
      RandomScene scene(seed * 1000 + c);
      for (std::size_t i = n * c / chunks; i < n * (c + 1) / chunks; ++i) {
        a[i] = scene.primitive<A>();
        b[i] = scene.primitive<B>();
      }
    }
  });
  std::vector<tc::DistanceResult<S>> cpu(n), gpu(n);
  std::vector<S> gpu_d(n);
  tc::flat_cpu(a.data(), b.data(), n, cpu.data(), 0);

  namespace cu = tc::cuda;
  const cu::Stream stream;
  cu::DeviceBuffer<A> d_a(n);
  cu::DeviceBuffer<B> d_b(n);
  cu::DeviceBuffer<tc::DistanceResult<S>> d_out(n);
  cu::DeviceBuffer<S> d_dist(n);
  TRAJLUT_CUDA_CHECK(cudaMemcpy(d_a.data(), a.data(), n * sizeof(A), cudaMemcpyHostToDevice));
  TRAJLUT_CUDA_CHECK(cudaMemcpy(d_b.data(), b.data(), n * sizeof(B), cudaMemcpyHostToDevice));
  // Poison: all-ones bytes are NaN in float and double.
  TRAJLUT_CUDA_CHECK(cudaMemset(d_out.data(), 0xff, n * sizeof(tc::DistanceResult<S>)));
  TRAJLUT_CUDA_CHECK(cudaMemset(d_dist.data(), 0xff, n * sizeof(S)));
  cu::DeferredList deferred;
  cu::launch_flat(d_a.data(), d_b.data(), n, d_out.data(), deferred, stream.get());
  cu::launch_flat_distance(d_a.data(), d_b.data(), n, d_dist.data(), deferred, stream.get());
  stream.synchronize();
  TRAJLUT_CUDA_CHECK(cudaMemcpy(gpu.data(), d_out.data(), n * sizeof(gpu[0]), cudaMemcpyDeviceToHost));
  TRAJLUT_CUDA_CHECK(cudaMemcpy(gpu_d.data(), d_dist.data(), n * sizeof(S), cudaMemcpyDeviceToHost));

  if constexpr (std::is_same_v<S, double>) {
    BitCheck full, dist;
    for (std::size_t i = 0; i < n; ++i) {
      full.add_result(gpu[i], cpu[i]);
      dist.add_distance(gpu_d[i], cpu[i].distance);
    }
    report_bits(std::string(name) + " double bitwise", full);
    report_bits(std::string(name) + " double bitwise (dist only)", dist);
  } else {
    Comparison full, dist;
    for (std::size_t i = 0; i < n; ++i) {
      full.add_result(gpu[i], cpu[i]);
      dist.add<S>(gpu_d[i], cpu[i].distance, 0, 0, 0);
    }
    report<S>(std::string(name) + " float", full);
    report<S>(std::string(name) + " float (dist only)", dist);
  }
}

template <class S>
void check_all_flat(std::size_t n) {
  using namespace trajlut::collision;
  check_flat<Sphere<S>, Sphere<S>>("sphere-sphere", n, 1);
  check_flat<Sphere<S>, Capsule<S>>("sphere-capsule", n, 2);
  check_flat<Sphere<S>, Obb<S>>("sphere-obb", n, 3);
  check_flat<Sphere<S>, Aabb<S>>("sphere-aabb", n, 4);
  check_flat<Capsule<S>, Capsule<S>>("capsule-capsule", n, 5);
  check_flat<Capsule<S>, Obb<S>>("capsule-obb", n, 6);
  check_flat<Capsule<S>, Aabb<S>>("capsule-aabb", n, 7);
  check_flat<Obb<S>, Obb<S>>("obb-obb", n, 8);
  check_flat<Obb<S>, Aabb<S>>("obb-aabb", n, 9);
  check_flat<Aabb<S>, Aabb<S>>("aabb-aabb", n, 10);
}

// The CUDA evaluator's call plans (batch_cuda.h): the per-group kernels with
// copies (the default above kFrameRowsMaxFrames frames), the frame-row kernel
// in place in pinned host memory (the default at the planner's frame counts)
// and the frame-row kernel with copies.
constexpr const char* kPlans[] = {"per-group/copy", "frame-rows/mapped", "frame-rows/copy"};

template <class S>
void check_trajectory(const std::string& what, const tc::CollisionModel& model, const std::vector<tc::Pose<double>>& X,
                      int n_frames, const char* plan) {
  const tc::Precision prec = std::is_same_v<S, float> ? tc::Precision::kFloat : tc::Precision::kDouble;
  const std::string p = std::string(std::is_same_v<S, float> ? " float " : " double bitwise ") + plan;
  auto cpu = tc::make_evaluator(model, tc::Backend::kCpu, prec, tc::EvaluatorOptions{0});
  auto gpu = std::make_unique<tc::cuda::CudaEvaluator<S>>(model, tc::cuda::parse_call_plan(plan));
  std::vector<tc::DistanceResult<double>> rc, rg;
  std::vector<double> dg;
  std::vector<tc::FrameMinimum> mc, mg;
  cpu->evaluate(X, n_frames, rc);
  cpu->evaluate_min_per_frame(X, n_frames, mc);
  // Twice each: the second call reuses the grown buffers.
  for (int rep = 0; rep < 2; ++rep) {
    gpu->evaluate(X, n_frames, rg);
    gpu->evaluate_distances(X, n_frames, dg);
    gpu->evaluate_min_per_frame(X, n_frames, mg);
  }
  std::printf("trajectory model %s: %d bodies, %zu geometries, %zu pairs, %d frames (%s)\n", what.c_str(),
              model.n_bodies, model.geometries.size(), model.pairs.size(), n_frames, gpu->device_name().c_str());
  if constexpr (std::is_same_v<S, double>) {
    BitCheck full, dist, mins;
    for (std::size_t i = 0; i < rc.size(); ++i) {
      full.add_result(rg[i], rc[i]);
      dist.add_distance(dg[i], rc[i].distance);
    }
    for (int f = 0; f < n_frames; ++f) mins.add_minimum(mg[f], mc[f]);
    report_bits("trajectory full" + p, full);
    report_bits("trajectory distances" + p, dist);
    report_bits("trajectory min per frame" + p, mins);
  } else {
    Comparison full, dist, mins;
    std::size_t same_pair = 0;
    for (std::size_t i = 0; i < rc.size(); ++i) {
      // The evaluator hands out doubles; round back to S (exact) so the
      // consistency test runs at the computation's precision.
      const auto to_s = [](const tc::DistanceResult<double>& r) {
        const auto v = [](const tc::Vec3<double>& a) { return tc::Vec3<S>{S(a.x), S(a.y), S(a.z)}; };
        return tc::DistanceResult<S>{S(r.distance), v(r.p_WCa), v(r.p_WCb), v(r.n_AB_W)};
      };
      full.add_result(to_s(rg[i]), to_s(rc[i]));
      dist.add<S>(dg[i], rc[i].distance, 0, 0, 0);
    }
    // Which pair is closest may flip where two pairs are within rounding
    // (frequent in a symmetric model: capture.yaml's two solar panels): the
    // GPU's pair must be a minimum to the distance tolerance by the CPU's
    // own distances, in every frame.
    std::size_t pair_is_minimum = 0;
    const std::size_t n_pairs = model.pairs.size();
    for (int f = 0; f < n_frames; ++f) {
      mins.add<S>(mg[f].distance, mc[f].distance, 0, 0, 0);
      same_pair += mg[f].pair == mc[f].pair;
      const bool valid = mg[f].pair >= 0 && static_cast<std::size_t>(mg[f].pair) < n_pairs;
      pair_is_minimum +=
          valid && std::abs(rc[f * n_pairs + mg[f].pair].distance - mc[f].distance) <= Tol<S>::distance;
    }
    report<S>("trajectory full" + p, full);
    report<S>("trajectory distances" + p, dist);
    report<S>("trajectory min per frame" + p, mins);
    const bool pairs_ok = pair_is_minimum == static_cast<std::size_t>(n_frames);
    g_all_pass = g_all_pass && pairs_ok;
    std::printf("trajectory min pair: same index %zu / %d frames; a minimum within %.0e by the CPU's distances "
                "%zu / %d  %s\n",
                same_pair, n_frames, Tol<S>::distance, pair_is_minimum, n_frames, pairs_ok ? "PASS" : "FAIL");
  }

  // Four evaluators, four threads at once: each must equal the single one bitwise.
  std::vector<std::vector<double>> per_thread(4);
  std::vector<std::thread> threads;
  std::vector<std::string> errors(4);
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&, t] {
      try {
        auto e = std::make_unique<tc::cuda::CudaEvaluator<S>>(model, tc::cuda::parse_call_plan(plan));
        for (int rep = 0; rep < 3; ++rep) e->evaluate_distances(X, n_frames, per_thread[t]);
      } catch (const std::exception& ex) {
        errors[t] = ex.what();
      }
    });
  for (std::thread& t : threads) t.join();
  bool threads_ok = true;
  for (int t = 0; t < 4; ++t) {
    if (!errors[t].empty()) std::printf("thread %d: %s\n", t, errors[t].c_str());
    threads_ok = threads_ok && errors[t].empty() && per_thread[t].size() == dg.size() &&
                 std::memcmp(per_thread[t].data(), dg.data(), dg.size() * sizeof(double)) == 0;
  }
  g_all_pass = g_all_pass && threads_ok;
  std::printf("trajectory %s: 4 evaluators on 4 threads bit-identical to one: %s\n", plan,
              threads_ok ? "PASS" : "FAIL");
}

// The CUDA evaluator keeps its buffers and the model's scratch between calls
// and grows them on demand.  A planner-like sequence (one frame count again
// and again with new poses each time, the three modes interleaved, other
// frame counts in between, which grow and move buffers) must give, call by
// call, bit for bit what a fresh evaluator gives for that call alone.
template <class S>
void check_call_sequence(const std::string& what, const tc::CollisionModel& model,
                         const std::vector<tc::Pose<double>>& X, int n_frames) {
  const tc::Precision prec = std::is_same_v<S, float> ? tc::Precision::kFloat : tc::Precision::kDouble;
  const std::size_t nb = static_cast<std::size_t>(model.n_bodies);
  const int sequence[] = {30, 30, 30, 30, 64, 30, 30, 1, 30, 30, 2000, 30, 30, 30};
  auto gpu = tc::make_evaluator(model, tc::Backend::kCuda, prec);
  std::vector<tc::DistanceResult<double>> r, r0;
  std::vector<double> d, d0;
  std::vector<tc::FrameMinimum> m, m0;
  int calls = 0, mismatched = 0, first = 0;
  for (const int f : sequence) {
    if (f > n_frames) throw std::invalid_argument("check_call_sequence: needs " + std::to_string(f) + " frames");
    // A different window of the frames each call: a replay must read the new poses.
    const std::vector<tc::Pose<double>> Xi(X.begin() + static_cast<std::ptrdiff_t>(first * nb),
                                           X.begin() + static_cast<std::ptrdiff_t>((first + f) * nb));
    first = (first + 37) % (n_frames - 2000 + 1);
    auto fresh = tc::make_evaluator(model, tc::Backend::kCuda, prec);
    gpu->evaluate(Xi, f, r);
    fresh->evaluate(Xi, f, r0);
    gpu->evaluate_distances(Xi, f, d);
    fresh->evaluate_distances(Xi, f, d0);
    gpu->evaluate_min_per_frame(Xi, f, m);
    fresh->evaluate_min_per_frame(Xi, f, m0);
    calls += 3;
    mismatched += r.size() != r0.size() || std::memcmp(r.data(), r0.data(), r.size() * sizeof r[0]) != 0;
    mismatched += d.size() != d0.size() || std::memcmp(d.data(), d0.data(), d.size() * sizeof d[0]) != 0;
    bool mins_same = m.size() == m0.size();
    for (std::size_t i = 0; mins_same && i < m.size(); ++i)
      mins_same = same_bits(m[i].distance, m0[i].distance) && m[i].pair == m0[i].pair;
    mismatched += !mins_same;
  }
  const bool ok = mismatched == 0;
  g_all_pass = g_all_pass && ok;
  std::printf("trajectory %s%s: a sequence of calls bit-identical to a fresh evaluator's first call each: "
              "%d of %d calls differ  %s\n",
              what.c_str(), std::is_same_v<S, float> ? " float" : " double", mismatched, calls, ok ? "PASS" : "FAIL");
}

// The two-phase call (begin_evaluate, CPU work, finish) of every plan, both
// modes, at the planner's frame count, bit for bit against the CPU
// evaluator's evaluate() / evaluate_distances() on the same poses, with the
// caller's pose vector overwritten right after begin (the CUDA evaluator
// reads it only in begin_evaluate: batch_cuda.h); then the misuse errors
// (batch.h) on the GPU evaluator, each leaving it usable, and an evaluator
// destroyed with a call in flight.
void check_two_phase(const std::string& what, const tc::CollisionModel& model, const std::vector<tc::Pose<double>>& X,
                     int n_frames) {
  const std::size_t nb = static_cast<std::size_t>(model.n_bodies);
  const std::vector<tc::Pose<double>> Xi(X.begin(), X.begin() + static_cast<std::ptrdiff_t>(n_frames * nb));
  auto cpu = tc::make_evaluator(model, tc::Backend::kCpu, tc::Precision::kDouble);
  std::vector<tc::DistanceResult<double>> rc, rg;
  std::vector<double> dc, dg;
  cpu->evaluate(Xi, n_frames, rc);
  cpu->evaluate_distances(Xi, n_frames, dc);
  for (const char* plan : kPlans) {
    tc::cuda::CudaEvaluator<double> gpu(model, tc::cuda::parse_call_plan(plan));
    int calls = 0, mismatched = 0;
    for (int rep = 0; rep < 3; ++rep) {
      std::vector<tc::Pose<double>> scratch = Xi;
      gpu.begin_evaluate(scratch, n_frames, tc::ResultMode::kFull);
      std::fill(scratch.begin(), scratch.end(), tc::Pose<double>{});
      gpu.finish(rg);
      scratch = Xi;
      gpu.begin_evaluate(scratch, n_frames, tc::ResultMode::kDistances);
      std::fill(scratch.begin(), scratch.end(), tc::Pose<double>{});
      gpu.finish(dg);
      calls += 2;
      mismatched += rg.size() != rc.size() || std::memcmp(rg.data(), rc.data(), rc.size() * sizeof rc[0]) != 0;
      mismatched += dg.size() != dc.size() || std::memcmp(dg.data(), dc.data(), dc.size() * sizeof dc[0]) != 0;
    }
    // Misuse: each must throw its exception type and leave the evaluator as batch.h says.
    int misuse_failed = 0;
    const auto expect_throw = [&](auto&& f, auto exception_tag) {
      using E = decltype(exception_tag);
      try {
        f();
        ++misuse_failed;
      } catch (const E&) {
      } catch (...) {
        ++misuse_failed;
      }
    };
    std::vector<tc::FrameMinimum> mins;
    expect_throw([&] { gpu.finish(rg); }, std::logic_error(""));
    gpu.begin_evaluate(Xi, n_frames, tc::ResultMode::kFull);
    expect_throw([&] { gpu.begin_evaluate(Xi, n_frames, tc::ResultMode::kDistances); }, std::logic_error(""));
    expect_throw([&] { gpu.evaluate(Xi, n_frames, rg); }, std::logic_error(""));
    expect_throw([&] { gpu.evaluate_distances(Xi, n_frames, dg); }, std::logic_error(""));
    expect_throw([&] { gpu.evaluate_min_per_frame(Xi, n_frames, mins); }, std::logic_error(""));
    expect_throw([&] { gpu.finish(dg); }, std::logic_error(""));
    misuse_failed += !gpu.pending();
    gpu.finish(rg);
    mismatched += std::memcmp(rg.data(), rc.data(), rc.size() * sizeof rc[0]) != 0;
    ++calls;
    expect_throw([&] { gpu.begin_evaluate(Xi, n_frames + 1, tc::ResultMode::kFull); }, std::invalid_argument(""));
    misuse_failed += gpu.pending();
    gpu.evaluate_distances(Xi, n_frames, dg);
    mismatched += std::memcmp(dg.data(), dc.data(), dc.size() * sizeof dc[0]) != 0;
    ++calls;
    {
      tc::cuda::CudaEvaluator<double> abandoned(model, tc::cuda::parse_call_plan(plan));
      abandoned.begin_evaluate(Xi, n_frames, tc::ResultMode::kFull);
    }  // destroyed in flight: must wait, not crash
    const bool ok = mismatched == 0 && misuse_failed == 0;
    g_all_pass = g_all_pass && ok;
    std::printf("two-phase %s double bitwise %s: %d of %d calls differ from the CPU's; %d misuse checks failed  %s\n",
                what.c_str(), plan, mismatched, calls, misuse_failed, ok ? "PASS" : "FAIL");
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::size_t n = 10'000'000;
  int frames = 20'000;
  std::string scenario = "examples/capture.yaml";
  CLI::App app{"trajlut-gpu-check: the CUDA batch path against the CPU batch path, bit for bit in double"};
  app.add_option("--pairs", n, "random pairs per pair type and precision (flat lists)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  // 2000: the longest call of check_call_sequence's sequence.
  app.add_option("--frames", frames, "frames of the trajectory-layout checks (at least 2000)")
      ->capture_default_str()
      ->check(CLI::Range(2000, 100000000));
  app.add_option("--scenario", scenario, "scenario whose collision model is checked")
      ->capture_default_str()
      ->check(CLI::ExistingFile);
  CLI11_PARSE(app, argc, argv);
  if (!tc::cuda_available()) {
    std::printf("trajlut-gpu-check: no usable CUDA device, nothing checked\n");
    return kNoGpuExit;
  }
  try {
    tc::cuda::init_device();
    int dev = 0;
    TRAJLUT_CUDA_CHECK(cudaGetDevice(&dev));
    std::printf("device: %s\n", tc::cuda::device_properties(dev).name);
    header("flat lists, GPU vs CPU (same inputs, same precision)");
    check_all_flat<float>(n);
    check_all_flat<double>(n);
    header("trajectory layout, CUDA evaluator vs CPU evaluator");
    {
      RandomScene scene(77);
      const tc::CollisionModel model = scene.model(12, 48);
      const std::vector<tc::Pose<double>> X = scene.frames(frames, model.n_bodies);
      for (const char* plan : kPlans) {
        check_trajectory<float>("random", model, X, frames, plan);
        check_trajectory<double>("random", model, X, frames, plan);
      }
      check_two_phase("random", model, X, std::min(frames, 40));
    }
    {
      const trajlut::Scenario sc = trajlut::load_scenario(scenario);
      const trajlut::ScenarioCollision col = sc.collision();
      const std::vector<tc::Pose<double>> X = tc::testing::scenario_frames(sc, col, frames);
      for (const char* plan : kPlans) {
        check_trajectory<float>(scenario, col.model, X, frames, plan);
        check_trajectory<double>(scenario, col.model, X, frames, plan);
      }
      check_call_sequence<float>(scenario, col.model, X, frames);
      check_call_sequence<double>(scenario, col.model, X, frames);
      check_two_phase(scenario, col.model, X, std::min(frames, 40));
    }
  } catch (const std::exception& e) {
    std::printf("ERROR: %s\n", e.what());
    return 1;
  }
  std::printf("\nRESULT: %s\n", g_all_pass ? "PASS" : "FAIL");
  return g_all_pass ? 0 : 1;
}
