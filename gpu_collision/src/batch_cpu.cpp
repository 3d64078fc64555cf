// CPU batch path: the model's pair groups over frame chunks, optionally on
// several threads, with the same inline pair functions as the CUDA kernels.
#include <exception>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "batch_impl.h"
#include "trajlut/gpu_collision/batch_flat.h"
#include "trajlut/gpu_collision/batch_groups.h"

namespace trajlut::collision {

void parallel_for(std::size_t n, int n_threads, const std::function<void(std::size_t, std::size_t)>& body) {
  if (n_threads < 0) throw std::invalid_argument("parallel_for: n_threads < 0");
  std::size_t threads = n_threads == 0 ? std::max(1u, std::thread::hardware_concurrency())
                                       : static_cast<std::size_t>(n_threads);
  threads = std::min(threads, std::max<std::size_t>(n, 1));
  if (threads <= 1) {
    body(0, n);
    return;
  }
  std::exception_ptr first_error;
  std::mutex error_mutex;
  const auto run_chunk = [&](std::size_t t) {
    try {
      body(n * t / threads, n * (t + 1) / threads);
    } catch (...) {
      const std::lock_guard<std::mutex> lock(error_mutex);
      if (!first_error) first_error = std::current_exception();
    }
  };
  std::vector<std::thread> workers;
  workers.reserve(threads - 1);
  for (std::size_t t = 1; t < threads; ++t) workers.emplace_back(run_chunk, t);
  run_chunk(0);
  for (std::thread& w : workers) w.join();
  if (first_error) std::rethrow_exception(first_error);
}

namespace {

template <class S>
class CpuEvaluator final : public BatchEvaluator {
 public:
  CpuEvaluator(const CollisionModel& model, int threads)
      : tables_(build_tables(model)), geoms_(geometry_records<S>(model)), threads_(threads) {
    if (threads < 0) throw std::invalid_argument("EvaluatorOptions::cpu_threads < 0");
    // Fail at construction, not at the first evaluate, for a pair type this build lacks.
    for (const PairGroup& g : tables_.groups) visit_pair_type<S>(g.type_a, g.type_b, [](auto, auto) {});
  }

  void evaluate(const std::vector<Pose<double>>& X_W_bodies, int n_frames,
                std::vector<DistanceResult<double>>& out) override {
    const std::size_t n_pairs = tables_.n_pairs;
    out.resize(checked_frames(X_W_bodies, n_frames) * n_pairs);
    run(X_W_bodies, n_frames, [&](std::size_t f, const PairRef& p, const DistanceResult<S>& r) {
      out[f * n_pairs + p.pair] = to_double(p.swap ? swapped(r) : r);
    });
  }

  void evaluate_distances(const std::vector<Pose<double>>& X_W_bodies, int n_frames,
                          std::vector<double>& out) override {
    const std::size_t n_pairs = tables_.n_pairs;
    out.resize(checked_frames(X_W_bodies, n_frames) * n_pairs);
    run(X_W_bodies, n_frames, [&](std::size_t f, const PairRef& p, const DistanceResult<S>& r) {
      out[f * n_pairs + p.pair] = static_cast<double>(r.distance);
    });
  }

  void evaluate_min_per_frame(const std::vector<Pose<double>>& X_W_bodies, int n_frames,
                              std::vector<FrameMinimum>& out) override {
    out.assign(checked_frames(X_W_bodies, n_frames), FrameMinimum{std::numeric_limits<double>::infinity(), -1});
    // float -> double is exact and monotone, so comparing in double keeps the
    // order of the S-precision distances.
    run(X_W_bodies, n_frames, [&](std::size_t f, const PairRef& p, const DistanceResult<S>& r) {
      const double d = static_cast<double>(r.distance);
      if (detail::better(d, p.pair, out[f].distance, out[f].pair)) out[f] = {d, p.pair};
    });
  }

  int n_pairs() const override { return tables_.n_pairs; }
  Backend backend() const override { return Backend::kCpu; }
  Precision precision() const override { return std::is_same_v<S, float> ? Precision::kFloat : Precision::kDouble; }
  std::string device_name() const override { return "cpu (" + std::to_string(threads_) + " threads requested)"; }

 private:
  std::size_t checked_frames(const std::vector<Pose<double>>& X_W_bodies, int n_frames) const {
    detail::check_pose_count(X_W_bodies.size(), n_frames, tables_.n_bodies);
    return static_cast<std::size_t>(n_frames);
  }

  // Calls sink(frame, pair_ref, result) for every pair of every frame; each
  // frame belongs to one chunk, so sinks of different threads never share a slot.
  template <class Sink>
  void run(const std::vector<Pose<double>>& X_W_bodies, int n_frames, const Sink& sink) {
    const Pose<S>* X = pose_data(X_W_bodies);
    const std::size_t n_bodies = tables_.n_bodies;
    parallel_for(n_frames, threads_, [&](std::size_t f0, std::size_t f1) {
      for (const PairGroup& g : tables_.groups) {
        visit_pair_type<S>(g.type_a, g.type_b, [&](auto pa, auto pb) {
          using A = decltype(pa);
          using B = decltype(pb);
          std::vector<A> placed_a(g.geoms_a.size());
          std::vector<B> placed_b(g.geoms_b.size());
          for (std::size_t f = f0; f < f1; ++f) {
            const Pose<S>* X_W = X + f * n_bodies;
            for (std::size_t i = 0; i < placed_a.size(); ++i) {
              const detail::GeometryRecord<S>& rec = geoms_[g.geoms_a[i]];
              placed_a[i] = detail::place<A>(rec, X_W[rec.body]);
            }
            for (std::size_t i = 0; i < placed_b.size(); ++i) {
              const detail::GeometryRecord<S>& rec = geoms_[g.geoms_b[i]];
              placed_b[i] = detail::place<B>(rec, X_W[rec.body]);
            }
            for (const PairRef& p : g.pairs) sink(f, p, detail::pair_distance(placed_a[p.a], placed_b[p.b]));
          }
        });
      }
    });
  }

  const Pose<S>* pose_data(const std::vector<Pose<double>>& X_W_bodies) {
    if constexpr (std::is_same_v<S, double>) {
      return X_W_bodies.data();
    } else {
      poses_.resize(X_W_bodies.size());
      for (std::size_t i = 0; i < X_W_bodies.size(); ++i) poses_[i] = cast_pose<S>(X_W_bodies[i]);
      return poses_.data();
    }
  }

  const ModelTables tables_;
  const std::vector<detail::GeometryRecord<S>> geoms_;
  const int threads_;
  std::vector<Pose<S>> poses_;  // float copies of the poses, reused across calls
};

}  // namespace

std::unique_ptr<BatchEvaluator> make_cpu_evaluator(const CollisionModel& model, Precision precision,
                                                   const EvaluatorOptions& options) {
  if (precision == Precision::kFloat) return std::make_unique<CpuEvaluator<float>>(model, options.cpu_threads);
  return std::make_unique<CpuEvaluator<double>>(model, options.cpu_threads);
}

}  // namespace trajlut::collision
