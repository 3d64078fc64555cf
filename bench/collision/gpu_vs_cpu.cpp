// trajlut-gpu-check: the CUDA batch path against the CPU batch path on the
// same inputs, on a machine with a GPU (not part of ctest: CI has no GPU).
//
//   trajlut-gpu-check [--pairs N] [--frames F]
//
// 1. Flat lists: N (default 10 M) random pairs per pair type, float and
//    double; GPU output poisoned with NaN before each launch.
// 2. Trajectory layout: a random 12-body, 48-geometry model over F frames,
//    through the CUDA BatchEvaluator (full, distances, per-frame minimum),
//    and four evaluators used at once from four threads.
// Exit code 0 only when every check passes.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "random_scene.h"
#include "trajlut/gpu_collision/batch.h"
#include "trajlut/gpu_collision/batch_cuda.h"
#include "trajlut/gpu_collision/batch_flat.h"

namespace tc = trajlut::collision;
using tc::testing::RandomScene;

namespace {

// GPU vs CPU tolerances.  Both run the same source; nvcc contracts a*b+c
// into fused multiply-adds and g++ (ISO mode, x86-64) does not, so results
// differ by rounding of quantities of order 1 m.  Distance: tens of ulp
// expected (float ulp at 1 m: 1.2e-7, double: 2.2e-16); the bounds leave
// ~1000x margin for cancellation (penetration = difference of projections)
// and are still far below any geometric bug (>= 1e-3 m).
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
template <> struct Tol<double> { static constexpr double distance = 1e-10, consistency = 1e-12, normal = 1e-8; };
constexpr double kAgreement = 0.999;

bool g_all_pass = true;

double vec_diff(const tc::Vec3<float>& a, const tc::Vec3<float>& b) {
  return std::max({std::abs(double(a.x) - b.x), std::abs(double(a.y) - b.y), std::abs(double(a.z) - b.z)});
}
double vec_diff(const tc::Vec3<double>& a, const tc::Vec3<double>& b) {
  return std::max({std::abs(a.x - b.x), std::abs(a.y - b.y), std::abs(a.z - b.z)});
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
    const double point = std::max(vec_diff(g.p_A_W, c.p_A_W), vec_diff(g.p_B_W, c.p_B_W));
    const tc::Vec3<S> e = (g.p_B_W - g.p_A_W) - g.distance * g.n_AB_W;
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
  cu::launch_flat(d_a.data(), d_b.data(), n, d_out.data(), stream.get());
  cu::launch_flat_distance(d_a.data(), d_b.data(), n, d_dist.data(), stream.get());
  stream.synchronize();
  TRAJLUT_CUDA_CHECK(cudaMemcpy(gpu.data(), d_out.data(), n * sizeof(gpu[0]), cudaMemcpyDeviceToHost));
  TRAJLUT_CUDA_CHECK(cudaMemcpy(gpu_d.data(), d_dist.data(), n * sizeof(S), cudaMemcpyDeviceToHost));

  Comparison full, dist;
  for (std::size_t i = 0; i < n; ++i) {
    full.add_result(gpu[i], cpu[i]);
    dist.add<S>(gpu_d[i], cpu[i].distance, 0, 0, 0);
  }
  const std::string prec = std::is_same_v<S, float> ? " float" : " double";
  report<S>(std::string(name) + prec, full);
  report<S>(std::string(name) + prec + " (dist only)", dist);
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

template <class S>
void check_trajectory(int n_frames) {
  const tc::Precision prec = std::is_same_v<S, float> ? tc::Precision::kFloat : tc::Precision::kDouble;
  const std::string p = std::is_same_v<S, float> ? " float" : " double";
  RandomScene scene(77);
  const tc::CollisionModel model = scene.model(12, 48);
  const std::vector<tc::Pose<double>> X = scene.frames(n_frames, model.n_bodies);
  auto cpu = tc::make_evaluator(model, tc::Backend::kCpu, prec, tc::EvaluatorOptions{0});
  auto gpu = tc::make_evaluator(model, tc::Backend::kCuda, prec);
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
  Comparison full, dist, mins;
  std::size_t same_pair = 0;
  for (std::size_t i = 0; i < rc.size(); ++i) {
    // The evaluator hands out doubles; round back to S (exact) so the
    // consistency test runs at the computation's precision.
    const auto to_s = [](const tc::DistanceResult<double>& r) {
      const auto v = [](const tc::Vec3<double>& a) { return tc::Vec3<S>{S(a.x), S(a.y), S(a.z)}; };
      return tc::DistanceResult<S>{S(r.distance), v(r.p_A_W), v(r.p_B_W), v(r.n_AB_W)};
    };
    full.add_result(to_s(rg[i]), to_s(rc[i]));
    dist.add<S>(dg[i], rc[i].distance, 0, 0, 0);
  }
  for (int f = 0; f < n_frames; ++f) {
    mins.add<S>(mg[f].distance, mc[f].distance, 0, 0, 0);
    same_pair += mg[f].pair == mc[f].pair;
  }
  std::printf("trajectory model: %d bodies, %zu geometries, %zu pairs, %d frames (%s)\n", model.n_bodies,
              model.geometries.size(), model.pairs.size(), n_frames, gpu->device_name().c_str());
  report<S>("trajectory full" + p, full);
  report<S>("trajectory distances" + p, dist);
  report<S>("trajectory min per frame" + p, mins);
  // Which pair is closest may flip where two pairs are within rounding.
  const bool pairs_ok = double(same_pair) >= kAgreement * n_frames;
  g_all_pass = g_all_pass && pairs_ok;
  std::printf("trajectory min pair index agrees: %zu / %d frames  %s\n", same_pair, n_frames, pairs_ok ? "PASS" : "FAIL");

  // Four evaluators, four threads at once: each must equal the single one bitwise.
  std::vector<std::vector<double>> per_thread(4);
  std::vector<std::thread> threads;
  std::vector<std::string> errors(4);
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&, t] {
      try {
        auto e = tc::make_evaluator(model, tc::Backend::kCuda, prec);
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
  std::printf("trajectory 4 evaluators on 4 threads bit-identical to one: %s\n", threads_ok ? "PASS" : "FAIL");
}

}  // namespace

int main(int argc, char** argv) {
  std::size_t n = 10'000'000;
  int frames = 20'000;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--pairs" && i + 1 < argc) {
      n = std::stoull(argv[++i]);
    } else if (arg == "--frames" && i + 1 < argc) {
      frames = std::stoi(argv[++i]);
    } else {
      std::fprintf(stderr, "usage: %s [--pairs N] [--frames F]\n", argv[0]);
      return 2;
    }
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
    check_trajectory<float>(frames);
    check_trajectory<double>(frames);
  } catch (const std::exception& e) {
    std::printf("ERROR: %s\n", e.what());
    return 1;
  }
  std::printf("\nRESULT: %s\n", g_all_pass ? "PASS" : "FAIL");
  return g_all_pass ? 0 : 1;
}
