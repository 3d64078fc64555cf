// CPU batch path: the model's pair groups over frame chunks, optionally on
// several threads; the pair types with lane bodies run the vectorized
// trajectory kernels (trajectory_cpu.h), bit-identical to the same inline
// pair functions the CUDA kernels run, the others those functions directly.
#include <algorithm>
#include <exception>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "batch_impl.h"
#include "trajectory_cpu.h"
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
      : tables_(build_tables(model)),
        local_pairs_(local_pair_refs(tables_)),
        geoms_(geometry_records<S>(model)),
        threads_(threads) {
    if (threads < 0) throw std::invalid_argument("EvaluatorOptions::cpu_threads < 0");
    // Fail at construction, not at the first evaluate, for a pair type this build lacks.
    for (const PairGroup& g : tables_.groups) visit_pair_type<S>(g.type_a, g.type_b, [](auto, auto) {});
  }

  void evaluate(const std::vector<Pose<double>>& X_W_bodies, int n_frames,
                std::vector<DistanceResult<double>>& out) override {
    const std::size_t n_pairs = tables_.n_pairs;
    out.resize(checked_frames(X_W_bodies, n_frames) * n_pairs);
    run(X_W_bodies, n_frames, [&](const PairGroup&, const auto& g, std::size_t f0, std::vector<double>&) {
      detail::group_full(g, out.data() + f0 * n_pairs, n_pairs);
    });
  }

  void evaluate_distances(const std::vector<Pose<double>>& X_W_bodies, int n_frames,
                          std::vector<double>& out) override {
    const std::size_t n_pairs = tables_.n_pairs;
    out.resize(checked_frames(X_W_bodies, n_frames) * n_pairs);
    run(X_W_bodies, n_frames, [&](const PairGroup&, const auto& g, std::size_t f0, std::vector<double>&) {
      detail::group_distance(g, out.data() + f0 * n_pairs, n_pairs);
    });
  }

  void evaluate_min_per_frame(const std::vector<Pose<double>>& X_W_bodies, int n_frames,
                              std::vector<FrameMinimum>& out) override {
    out.assign(checked_frames(X_W_bodies, n_frames), FrameMinimum{std::numeric_limits<double>::infinity(), -1});
    // The group's distances go to a per-thread scratch (slot = the group
    // pair's index j, through local_pairs_), then into the frames' minima.
    // float -> double is exact and monotone, so comparing in double keeps the
    // order of the S-precision distances; `better` is a total order on
    // (distance, pair), so the minimum does not depend on the visiting order.
    run(X_W_bodies, n_frames,
        [&](const PairGroup& group, const auto& g, std::size_t f0, std::vector<double>& scratch) {
          const std::size_t ng = group.pairs.size();
          scratch.resize(static_cast<std::size_t>(g.n_frames) * ng);
          auto local = g;
          local.pairs = local_pairs_[&group - tables_.groups.data()].data();
          detail::group_distance(local, scratch.data(), ng);
          for (int f = 0; f < g.n_frames; ++f) {
            FrameMinimum& best = out[f0 + f];
            for (std::size_t j = 0; j < ng; ++j) {
              const double d = scratch[f * ng + j];
              if (detail::better(d, group.pairs[j].pair, best.distance, best.pair)) best = {d, group.pairs[j].pair};
            }
          }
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

  // For every pair group and run of frames: places the group's geometries
  // at those frames and calls emit(group, GroupFrames, first frame, the
  // thread's scratch).  Each frame belongs to one thread's range, so emits
  // of different threads never share an output slot.
  template <class Emit>
  void run(const std::vector<Pose<double>>& X_W_bodies, int n_frames, const Emit& emit) {
    const Pose<S>* X = pose_data(X_W_bodies);
    const std::size_t n_bodies = tables_.n_bodies;
    parallel_for(n_frames, threads_, [&](std::size_t f0, std::size_t f1) {
      std::vector<double> scratch;
      for (const PairGroup& group : tables_.groups) {
        visit_pair_type<S>(group.type_a, group.type_b, [&](auto pa, auto pb) {
          using A = decltype(pa);
          using B = decltype(pb);
          const std::size_t n_a = group.geoms_a.size(), n_b = group.geoms_b.size();
          // Runs of frames of about kRunPairs evaluations: a small group
          // still fills whole lane blocks, and the placed geometries stay in
          // cache between placement and evaluation.
          const std::size_t run_frames =
              std::clamp<std::size_t>(kRunPairs / std::max<std::size_t>(group.pairs.size(), 1), 1, f1 - f0);
          std::vector<A> placed_a(run_frames * n_a);
          std::vector<B> placed_b(run_frames * n_b);
          for (std::size_t r0 = f0; r0 < f1; r0 += run_frames) {
            const std::size_t frames = std::min(run_frames, f1 - r0);
            for (std::size_t f = 0; f < frames; ++f) {
              const Pose<S>* X_W = X + (r0 + f) * n_bodies;
              for (std::size_t i = 0; i < n_a; ++i) {
                const detail::GeometryRecord<S>& rec = geoms_[group.geoms_a[i]];
                placed_a[f * n_a + i] = detail::place<A>(rec, X_W[rec.body]);
              }
              for (std::size_t i = 0; i < n_b; ++i) {
                const detail::GeometryRecord<S>& rec = geoms_[group.geoms_b[i]];
                placed_b[f * n_b + i] = detail::place<B>(rec, X_W[rec.body]);
              }
            }
            const detail::GroupFrames<A, B> g{placed_a.data(),     static_cast<int>(n_a),
                                              placed_b.data(),     static_cast<int>(n_b),
                                              group.pairs.data(),  static_cast<int>(group.pairs.size()),
                                              static_cast<int>(frames)};
            emit(group, g, r0, scratch);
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

  // Evaluations per run of frames (see run()).
  static constexpr std::size_t kRunPairs = 1024;

  // Each group's pairs with pair = its index in the group: the slots of
  // evaluate_min_per_frame's scratch.
  static std::vector<std::vector<PairRef>> local_pair_refs(const ModelTables& tables) {
    std::vector<std::vector<PairRef>> out;
    for (const PairGroup& g : tables.groups) {
      std::vector<PairRef> local = g.pairs;
      for (std::size_t j = 0; j < local.size(); ++j) local[j].pair = static_cast<int>(j);
      out.push_back(std::move(local));
    }
    return out;
  }

  const ModelTables tables_;
  const std::vector<std::vector<PairRef>> local_pairs_;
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
