// The two-phase batch call (BatchEvaluator::begin_evaluate / finish, batch.h)
// on the CPU evaluator: the same bytes as evaluate() / evaluate_distances()
// of an independent evaluator (tolerance 0: the contract is "same bits", the
// planner's GPU and CPU runs rely on it), on the capture and catch models and
// a random all-pair-type model, in float and double, over call sequences
// that mix sizes, modes and synchronous calls; the misuse errors and that a
// refused call changes nothing; and that an evaluator overriding only the
// synchronous calls (a decorator, like the planner tests' counting one) gets
// a working two-phase call from the base class.
// The CUDA evaluator's begin/finish run only on a GPU (trajlut-bench-gpu-call
// checks their bits there).
#include <gtest/gtest.h>

#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "trajlut/test_support/random_scene.h"
#include "trajlut/test_support/scenario_frames.h"
#include "trajlut/common/scenario.h"
#include "trajlut/gpu_collision/batch.h"

namespace trajlut::collision {
namespace {

using testing::RandomScene;

template <class T>
bool same_bytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

// Garbage of another size in `out` before a finish: finish must size and
// overwrite every element.
void poison(std::vector<DistanceResult<double>>& out, std::size_t n) {
  out.assign(n, DistanceResult<double>{});
  std::memset(static_cast<void*>(out.data()), 0xff, n * sizeof(DistanceResult<double>));
}
void poison(std::vector<double>& out, std::size_t n) {
  out.assign(n, 0.0);
  std::memset(static_cast<void*>(out.data()), 0xff, n * sizeof(double));
}

struct Case {
  std::string name;
  CollisionModel model;
  std::vector<Pose<double>> X;  // max_frames frames
  int max_frames;
};

std::vector<Case> cases() {
  std::vector<Case> out;
  for (const char* file : {"/capture.yaml", "/catch.yaml"}) {
    const Scenario sc = load_scenario(std::string(TRAJLUT_EXAMPLES_DIR) + file);
    const ScenarioCollision col = sc.collision();
    const int frames = 40;  // the planner's via-point counts are 30-40
    out.push_back({file, col.model, testing::scenario_frames(sc, col, frames), frames});
  }
  RandomScene scene(20261215);
  CollisionModel model = scene.model(6, 24);  // every pair type, ~200 pairs, a third reversed
  const int frames = 9;
  std::vector<Pose<double>> X = scene.frames(frames, model.n_bodies);
  out.push_back({"random", std::move(model), std::move(X), frames});
  return out;
}

// The first n frames' poses.
std::vector<Pose<double>> prefix(const Case& c, int n) {
  return {c.X.begin(), c.X.begin() + static_cast<std::ptrdiff_t>(n) * c.model.n_bodies};
}

// A sequence of two-phase calls (varying frame counts, both modes, with
// synchronous calls between them) on one evaluator, each compared with a
// fresh evaluator's evaluate() / evaluate_distances() on the same poses.
void check_sequence(const Case& c, Precision precision, int threads) {
  SCOPED_TRACE(c.name + (precision == Precision::kFloat ? " float" : " double") + ", " + std::to_string(threads) +
               " threads");
  auto two_phase = make_evaluator(c.model, Backend::kCpu, precision, EvaluatorOptions{threads});
  const std::size_t n_pairs = c.model.pairs.size();
  const int counts[] = {c.max_frames, 1, c.max_frames / 2, 0, c.max_frames};
  std::vector<DistanceResult<double>> full, ref_full;
  std::vector<double> dist, ref_dist;
  for (const int n : counts) {
    SCOPED_TRACE("frames " + std::to_string(n));
    const std::vector<Pose<double>> X = prefix(c, n);
    auto reference = make_evaluator(c.model, Backend::kCpu, precision);
    reference->evaluate(X, n, ref_full);
    reference->evaluate_distances(X, n, ref_dist);
    ASSERT_EQ(ref_full.size(), static_cast<std::size_t>(n) * n_pairs);

    poison(full, ref_full.size() + 3);
    two_phase->begin_evaluate(X, n, ResultMode::kFull);
    EXPECT_TRUE(two_phase->pending());
    two_phase->finish(full);
    EXPECT_FALSE(two_phase->pending());
    EXPECT_TRUE(same_bytes(full, ref_full));

    poison(dist, 1);
    two_phase->begin_evaluate(X, n, ResultMode::kDistances);
    two_phase->finish(dist);
    EXPECT_TRUE(same_bytes(dist, ref_dist));

    // evaluate() / evaluate_distances() between two-phase calls: same bytes too.
    poison(full, 2);
    two_phase->evaluate(X, n, full);
    EXPECT_TRUE(same_bytes(full, ref_full));
    poison(dist, 2);
    two_phase->evaluate_distances(X, n, dist);
    EXPECT_TRUE(same_bytes(dist, ref_dist));
  }
}

TEST(BatchTwoPhase, BitIdenticalToEvaluateOnCaptureCatchAndRandomModels) {
  for (const Case& c : cases()) {
    check_sequence(c, Precision::kDouble, 1);
    check_sequence(c, Precision::kFloat, 1);
  }
}

TEST(BatchTwoPhase, BitIdenticalWithThreads) {
  for (const Case& c : cases()) check_sequence(c, Precision::kDouble, 2);
}

// Every misuse of one evaluator in turn; after each, the evaluator's state
// is what the header promises (pending or not) and its next call is right.
TEST(BatchTwoPhase, MisuseThrowsAndChangesNothing) {
  const Case c = cases().back();  // the random model
  auto e = make_evaluator(c.model, Backend::kCpu, Precision::kDouble);
  const int n = c.max_frames;
  const std::vector<Pose<double>> X = c.X;
  const std::vector<Pose<double>> X_other = prefix(c, 2);
  std::vector<DistanceResult<double>> ref_full, full;
  std::vector<double> ref_dist, dist;
  make_evaluator(c.model, Backend::kCpu, Precision::kDouble)->evaluate(X, n, ref_full);
  make_evaluator(c.model, Backend::kCpu, Precision::kDouble)->evaluate_distances(X, n, ref_dist);
  const auto expect_message = [](const std::exception& err, const char* part) {
    EXPECT_NE(std::string(err.what()).find(part), std::string::npos) << err.what();
  };

  // finish with nothing pending.
  try {
    e->finish(full);
    ADD_FAILURE() << "finish without begin_evaluate did not throw";
  } catch (const std::logic_error& err) {
    expect_message(err, "no call pending");
  }
  EXPECT_THROW(e->finish(dist), std::logic_error);

  // A second begin while one is pending: refused, the first call still
  // finishes with its own poses' results.
  e->begin_evaluate(X, n, ResultMode::kFull);
  try {
    e->begin_evaluate(X_other, 2, ResultMode::kDistances);
    ADD_FAILURE() << "a second begin_evaluate did not throw";
  } catch (const std::logic_error& err) {
    expect_message(err, "begin_evaluate: a two-phase call (begin_evaluate, ResultMode::kFull) is pending");
  }
  EXPECT_TRUE(e->pending());

  // The other mode's vector: refused, still pending.
  try {
    e->finish(dist);
    ADD_FAILURE() << "finishing a kFull call into distances did not throw";
  } catch (const std::logic_error& err) {
    expect_message(err, "is ResultMode::kFull");
  }
  EXPECT_TRUE(e->pending());

  // Synchronous calls while pending: refused, still pending.
  std::vector<FrameMinimum> minima;
  EXPECT_THROW(e->evaluate(X, n, full), std::logic_error);
  EXPECT_THROW(e->evaluate_distances(X, n, dist), std::logic_error);
  EXPECT_THROW(e->evaluate_min_per_frame(X, n, minima), std::logic_error);
  EXPECT_TRUE(e->pending());
  e->finish(full);
  EXPECT_FALSE(e->pending());
  EXPECT_TRUE(same_bytes(full, ref_full));

  // The reverse mode mismatch.
  e->begin_evaluate(X, n, ResultMode::kDistances);
  try {
    e->finish(full);
    ADD_FAILURE() << "finishing a kDistances call into DistanceResults did not throw";
  } catch (const std::logic_error& err) {
    expect_message(err, "is ResultMode::kDistances");
  }
  e->finish(dist);
  EXPECT_TRUE(same_bytes(dist, ref_dist));

  // Wrong pose counts are refused by begin_evaluate itself: nothing pending.
  try {
    e->begin_evaluate(X, n + 1, ResultMode::kFull);
    ADD_FAILURE() << "a wrong pose count did not throw";
  } catch (const std::invalid_argument& err) {
    expect_message(err, "body poses, expected n_frames");
  }
  EXPECT_FALSE(e->pending());
  EXPECT_THROW(e->finish(full), std::logic_error);
  EXPECT_THROW(e->begin_evaluate(X, -1, ResultMode::kDistances), std::invalid_argument);
  EXPECT_FALSE(e->pending());

  // After all that, a plain call is still right.
  e->begin_evaluate(X, n, ResultMode::kFull);
  e->finish(full);
  EXPECT_TRUE(same_bytes(full, ref_full));
}

// An evaluator that implements only the synchronous calls (here a forwarding
// decorator counting them) gets begin_evaluate / finish from the base class:
// finish runs its evaluate*() on the recorded poses.
class ForwardingEvaluator final : public BatchEvaluator {
 public:
  explicit ForwardingEvaluator(std::unique_ptr<BatchEvaluator> inner) : inner_(std::move(inner)) {}
  void evaluate(const std::vector<Pose<double>>& X, int n_frames, std::vector<DistanceResult<double>>& out) override {
    ++full_calls;
    inner_->evaluate(X, n_frames, out);
  }
  void evaluate_distances(const std::vector<Pose<double>>& X, int n_frames, std::vector<double>& out) override {
    ++distance_calls;
    inner_->evaluate_distances(X, n_frames, out);
  }
  void evaluate_min_per_frame(const std::vector<Pose<double>>& X, int n_frames,
                              std::vector<FrameMinimum>& out) override {
    inner_->evaluate_min_per_frame(X, n_frames, out);
  }
  int n_pairs() const override { return inner_->n_pairs(); }
  Backend backend() const override { return inner_->backend(); }
  Precision precision() const override { return inner_->precision(); }
  std::string device_name() const override { return inner_->device_name(); }
  int full_calls = 0, distance_calls = 0;

 private:
  std::unique_ptr<BatchEvaluator> inner_;
};

TEST(BatchTwoPhase, SynchronousOnlyEvaluatorGetsTheBaseTwoPhaseCall) {
  const Case c = cases().front();  // capture
  ForwardingEvaluator e(make_evaluator(c.model, Backend::kCpu, Precision::kDouble));
  std::vector<DistanceResult<double>> ref_full, full;
  std::vector<double> ref_dist, dist;
  make_evaluator(c.model, Backend::kCpu, Precision::kDouble)->evaluate(c.X, c.max_frames, ref_full);
  make_evaluator(c.model, Backend::kCpu, Precision::kDouble)->evaluate_distances(c.X, c.max_frames, ref_dist);

  e.begin_evaluate(c.X, c.max_frames, ResultMode::kFull);
  EXPECT_EQ(e.full_calls, 0);  // the base records in begin, computes in finish
  e.finish(full);
  EXPECT_EQ(e.full_calls, 1);
  EXPECT_TRUE(same_bytes(full, ref_full));
  e.begin_evaluate(c.X, c.max_frames, ResultMode::kDistances);
  e.finish(dist);
  EXPECT_EQ(e.distance_calls, 1);
  EXPECT_TRUE(same_bytes(dist, ref_dist));
  // The base's state checks hold for it too (begin twice).
  e.begin_evaluate(c.X, c.max_frames, ResultMode::kFull);
  EXPECT_THROW(e.begin_evaluate(c.X, c.max_frames, ResultMode::kFull), std::logic_error);
  e.finish(full);
  EXPECT_TRUE(same_bytes(full, ref_full));
}

}  // namespace
}  // namespace trajlut::collision
