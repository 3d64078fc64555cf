// CPU batch path: the model's pair groups over frame chunks, optionally on
// several threads; the pair types with lane bodies run the vectorized
// trajectory kernels (trajectory_cpu.h), bit-identical to the same inline
// pair functions the CUDA kernels run, the others those functions directly.
#include <algorithm>
#include <cstddef>
#include <exception>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

#include "batch_impl.h"
#include "trajlut/gpu_collision/trajectory_cpu.h"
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

namespace detail {

std::vector<BlockRuns> block_runs(const int* a, const int* b, const int* slot, const int* swap, std::size_t n) {
  std::vector<BlockRuns> runs(n);
  const auto longer = [](std::uint8_t next) { return static_cast<std::uint8_t>(std::min(next + 1, kRunCap)); };
  for (std::size_t k = n; k-- > 0;) {
    const bool last = k + 1 == n;
    const BlockRuns next = last ? BlockRuns{} : runs[k + 1];
    const auto slot_at = [&](std::size_t i) { return slot ? static_cast<std::size_t>(slot[i]) : i; };
    runs[k].same_a = !last && a[k + 1] == a[k] ? longer(next.same_a) : 1;
    runs[k].next_b = !last && b[k + 1] == b[k] + 1 ? longer(next.next_b) : 1;
    runs[k].next_slot = !last && slot_at(k + 1) == slot_at(k) + 1 ? longer(next.next_slot) : 1;
    runs[k].no_swap = swap[k] != 0 ? 0 : !last && swap[k + 1] == 0 ? longer(next.no_swap) : 1;
  }
  return runs;
}

}  // namespace detail

namespace {

template <class S>
class CpuEvaluator final : public BatchEvaluator {
 public:
  CpuEvaluator(const CollisionModel& model, int threads)
      : tables_(build_tables(model)),
        plans_(make_plans(tables_, geometry_records<S>(model))),
        threads_(threads) {
    if (threads < 0) throw std::invalid_argument("EvaluatorOptions::cpu_threads < 0");
    // Fail at construction, not at the first evaluate, for a pair type this build lacks.
    for (const PairGroup& g : tables_.groups) visit_pair_type<S>(g.type_a, g.type_b, [](auto, auto) {});
  }

  void evaluate(const std::vector<Pose<double>>& X_WB, int n_frames,
                std::vector<DistanceResult<double>>& out) override {
    check_idle("evaluate");
    const std::size_t n_pairs = tables_.n_pairs;
    out.resize(checked_frames(X_WB, n_frames) * n_pairs);
    run(X_WB, n_frames, [&](const GroupPlan&, const auto& g, std::size_t r0, std::vector<double>&) {
      detail::trajectory_kernel(g, out.data() + r0 * n_pairs);
    });
  }

  void evaluate_distances(const std::vector<Pose<double>>& X_WB, int n_frames,
                          std::vector<double>& out) override {
    check_idle("evaluate_distances");
    const std::size_t n_pairs = tables_.n_pairs;
    out.resize(checked_frames(X_WB, n_frames) * n_pairs);
    run(X_WB, n_frames, [&](const GroupPlan&, const auto& g, std::size_t r0, std::vector<double>&) {
      detail::trajectory_kernel_distance(g, out.data() + r0 * n_pairs);
    });
  }

  void evaluate_min_per_frame(const std::vector<Pose<double>>& X_WB, int n_frames,
                              std::vector<FrameMinimum>& out) override {
    check_idle("evaluate_min_per_frame");
    out.assign(checked_frames(X_WB, n_frames), FrameMinimum{std::numeric_limits<double>::infinity(), -1});
    // The run's distances go to a per-thread scratch (slot k: frame-major,
    // k = f * n_group_pairs + j), then into the frames' minima.  float ->
    // double is exact and monotone, so comparing in double keeps the order
    // of the S-precision distances; `better` is a total order on (distance,
    // pair), so the minimum does not depend on the visiting order.
    run(X_WB, n_frames,
        [&](const GroupPlan& plan, const auto& g, std::size_t r0, std::vector<double>& scratch) {
          scratch.resize(g.n);
          auto dense = g;
          dense.slot = nullptr;
          detail::trajectory_kernel_distance(dense, scratch.data());
          const std::vector<PairRef>& pairs = plan.group->pairs;
          const std::size_t ng = pairs.size();
          for (std::size_t f = 0; f * ng < g.n; ++f) {
            FrameMinimum& best = out[r0 + f];
            const double* d = scratch.data() + f * ng;
            for (std::size_t j = 0; j < ng; ++j)
              if (detail::better(d[j], pairs[j].pair, best.distance, best.pair)) best = {d[j], pairs[j].pair};
          }
        });
  }

  int n_pairs() const override { return tables_.n_pairs; }
  Backend backend() const override { return Backend::kCpu; }
  Precision precision() const override { return std::is_same_v<S, float> ? Precision::kFloat : Precision::kDouble; }
  std::string device_name() const override { return "cpu (" + std::to_string(threads_) + " threads requested)"; }

 protected:
  // Two-phase call: begin_evaluate only checks the pose count; finish
  // computes through evaluate*() (the base's complete_* hooks; batch.h says why).
  void start(const PendingCall& call) override { checked_frames(*call.X_WB, call.n_frames); }

 private:
  std::size_t checked_frames(const std::vector<Pose<double>>& X_WB, int n_frames) const {
    detail::check_pose_count(X_WB.size(), n_frames, tables_.n_bodies);
    return static_cast<std::size_t>(n_frames);
  }

  // A pair group's evaluations over run_frames frames, frame-major (see
  // detail::GroupRun): a run of fewer frames uses a prefix; and its two
  // sides' geometries for placing them (detail::PlacementSide).
  struct GroupPlan {
    const PairGroup* group;
    std::size_t run_frames;
    std::vector<int> a, b, slot, swap;
    std::vector<detail::BlockRuns> runs;
    std::vector<S> local_a, local_b;
    std::vector<int> body_a, body_b;
    detail::PlacementSide<S> side_a() const { return {local_a.data(), body_a.data(), body_a.size()}; }
    detail::PlacementSide<S> side_b() const { return {local_b.data(), body_b.data(), body_b.size()}; }
  };
  // Runs of about kRunPairs evaluations: a small group still fills whole
  // lane blocks, and a run's placed geometries stay in cache between
  // placement and evaluation.
  static constexpr std::size_t kRunPairs = 1024;
  static std::vector<GroupPlan> make_plans(const ModelTables& tables,
                                           const std::vector<detail::GeometryRecord<S>>& geoms) {
    std::vector<GroupPlan> plans;
    for (const PairGroup& g : tables.groups) {
      GroupPlan p;
      p.group = &g;
      p.run_frames = std::max<std::size_t>(1, kRunPairs / std::max<std::size_t>(g.pairs.size(), 1));
      detail::fill_placement_side(geoms.data(), g.geoms_a.data(), g.geoms_a.size(), p.local_a, p.body_a);
      detail::fill_placement_side(geoms.data(), g.geoms_b.data(), g.geoms_b.size(), p.local_b, p.body_b);
      for (std::size_t f = 0; f < p.run_frames; ++f)
        for (const PairRef& r : g.pairs) {
          p.a.push_back(static_cast<int>(f * g.geoms_a.size()) + r.a);
          p.b.push_back(static_cast<int>(f * g.geoms_b.size()) + r.b);
          p.slot.push_back(static_cast<int>(f * tables.n_pairs) + r.pair);
          p.swap.push_back(r.swap);
        }
      p.runs = detail::block_runs(p.a.data(), p.b.data(), p.slot.data(), p.swap.data(), p.a.size());
      plans.push_back(std::move(p));
    }
    return plans;
  }

  // A thread's buffers: the placed geometries of one run of one group, and
  // the min-per-frame scratch.  Byte storage, because the placed type changes
  // with the group; it only grows, so after the first call of a given model
  // the single-threaded path (the planner's) allocates nothing.
  struct Workspace {
    std::vector<std::max_align_t> placed_a, placed_b, soa_a, soa_b;
    std::vector<double> scratch;
    template <class T>
    static T* storage(std::vector<std::max_align_t>& bytes, std::size_t n) {
      static_assert(std::is_trivially_copyable_v<T> && alignof(T) <= alignof(std::max_align_t));
      const std::size_t words = (n * sizeof(T) + sizeof(std::max_align_t) - 1) / sizeof(std::max_align_t);
      if (bytes.size() < words) bytes.resize(words);
      return reinterpret_cast<T*>(bytes.data());
    }
  };

  // For every pair group and run of frames: places the group's geometries
  // at those frames and calls emit(plan, GroupRun, first frame of the run,
  // the thread's scratch); the run's slots are relative to its first frame.
  // Each frame belongs to one thread's range, so emits of different threads
  // never share an output slot.  One thread (the default, and the planner's
  // setting) runs here on the evaluator's own workspace; several threads each
  // get a fresh one (thread start-up allocates anyway).
  template <class Emit>
  void run(const std::vector<Pose<double>>& X_WB, int n_frames, const Emit& emit) {
    const Pose<S>* X = pose_data(X_WB);
    const auto chunk = [&](std::size_t f0, std::size_t f1, Workspace& ws) {
      const std::size_t n_bodies = tables_.n_bodies;
      for (const GroupPlan& plan : plans_) {
        const PairGroup& group = *plan.group;
        visit_pair_type<S>(group.type_a, group.type_b, [&](auto pa, auto pb) {
          using A = decltype(pa);
          using B = decltype(pb);
          const std::size_t n_a = group.geoms_a.size(), n_b = group.geoms_b.size();
          const std::size_t run_frames = std::min(plan.run_frames, f1 - f0);
          A* placed_a = Workspace::template storage<A>(ws.placed_a, run_frames * n_a);
          B* placed_b = Workspace::template storage<B>(ws.placed_b, run_frames * n_b);
          using SA = detail::scalar_t<A>;
          using SB = detail::scalar_t<B>;
          SA* soa_a = Workspace::template storage<SA>(ws.soa_a, detail::kSoaFields<A> * detail::soa_stride(run_frames * n_a));
          SB* soa_b = Workspace::template storage<SB>(ws.soa_b, detail::kSoaFields<B> * detail::soa_stride(run_frames * n_b));
          for (std::size_t r0 = f0; r0 < f1; r0 += run_frames) {
            const std::size_t frames = std::min(run_frames, f1 - r0);
            for (std::size_t f = 0; f < frames; ++f) {
              const Pose<S>* X_W = X + (r0 + f) * n_bodies;
              detail::place_geometries(plan.side_a(), X_W, placed_a + f * n_a);
              detail::place_geometries(plan.side_b(), X_W, placed_b + f * n_b);
            }
            const detail::GroupRun<A, B> g{placed_a,      placed_b,         frames * n_a,     frames * n_b,
                                           soa_a,         soa_b,            plan.a.data(),    plan.b.data(),
                                           plan.slot.data(), plan.swap.data(), plan.runs.data(),
                                           frames * group.pairs.size()};
            emit(plan, g, r0, ws.scratch);
          }
        });
      }
    };
    const std::size_t n = static_cast<std::size_t>(n_frames);
    if (threads_ == 1 || n <= 1) {
      chunk(0, n, workspace_);
      return;
    }
    parallel_for(n, threads_, [&](std::size_t f0, std::size_t f1) {
      Workspace ws;
      chunk(f0, f1, ws);
    });
  }

  const Pose<S>* pose_data(const std::vector<Pose<double>>& X_WB) {
    if constexpr (std::is_same_v<S, double>) {
      return X_WB.data();
    } else {
      poses_.resize(X_WB.size());
      for (std::size_t i = 0; i < X_WB.size(); ++i) poses_[i] = cast_pose<S>(X_WB[i]);
      return poses_.data();
    }
  }

  const ModelTables tables_;
  const std::vector<GroupPlan> plans_;
  const int threads_;
  std::vector<Pose<S>> poses_;  // float copies of the poses, reused across calls
  Workspace workspace_;         // the single-threaded path's buffers, reused across calls
};

}  // namespace

std::unique_ptr<BatchEvaluator> make_cpu_evaluator(const CollisionModel& model, Precision precision,
                                                   const EvaluatorOptions& options) {
  if (precision == Precision::kFloat) return std::make_unique<CpuEvaluator<float>>(model, options.cpu_threads);
  return std::make_unique<CpuEvaluator<double>>(model, options.cpu_threads);
}

}  // namespace trajlut::collision
