// The NLP evaluation allocates nothing of its own (no allocation
// inside the NLopt callbacks): every heap allocation made during
// TrajectoryProblem::evaluate, with and without gradients, on both shipped
// examples, and none inside the collision batch call either: the batch
// evaluator is the real CPU one (one thread, the planner's setting), wrapped in
// a forwarding decorator that counts the allocations made inside its calls, so
// a failure says which side allocated.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <new>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "planner_test_util.h"
#include "trajlut/gpu_collision/batch.h"
#include "trajlut/planner/initial_guess.h"
#include "trajlut/planner/trajectory_problem.h"

#include "../alloc_counter.h"  // defines operator new: this file only

namespace trajlut::planner {
namespace {

// Forwards every call to the real evaluator and counts the allocations made
// while inside it.
class CountingEvaluator final : public collision::BatchEvaluator {
 public:
  explicit CountingEvaluator(std::unique_ptr<collision::BatchEvaluator> inner) : inner_(std::move(inner)) {}
  void evaluate(const std::vector<collision::Pose<double>>& X, int n_frames,
                std::vector<collision::DistanceResult<double>>& out) override {
    const long before = g_allocs;
    inner_->evaluate(X, n_frames, out);
    inside += g_allocs - before;
  }
  void evaluate_distances(const std::vector<collision::Pose<double>>& X, int n_frames,
                          std::vector<double>& out) override {
    const long before = g_allocs;
    inner_->evaluate_distances(X, n_frames, out);
    inside += g_allocs - before;
  }
  void evaluate_min_per_frame(const std::vector<collision::Pose<double>>& X, int n_frames,
                              std::vector<collision::FrameMinimum>& out) override {
    const long before = g_allocs;
    inner_->evaluate_min_per_frame(X, n_frames, out);
    inside += g_allocs - before;
  }
  int n_pairs() const override { return inner_->n_pairs(); }
  collision::Backend backend() const override { return inner_->backend(); }
  collision::Precision precision() const override { return inner_->precision(); }
  std::string device_name() const override { return inner_->device_name(); }
  long inside = 0;

 private:
  std::unique_ptr<collision::BatchEvaluator> inner_;
};

void check_example(const std::string& file) {
  const auto sc = test::load_example(file);
  const ScenarioCollision col = sc->collision();
  CountingEvaluator evaluator(
      collision::make_evaluator(col.model, collision::Backend::kCpu, collision::Precision::kDouble));
  TrajectoryProblem problem(*sc, col, evaluator, ProblemOptions{});
  const TargetTrajectory target(sc->target, sc->motion, sc->target_initial_state(sc->cell_params(0)), sc->T_max);
  problem.set_target(&target);
  const auto guesses = heuristic_guesses(*sc, target, problem, 2);
  Evaluation e = problem.make_evaluation();
  // First calls size the evaluator's output and the base-integration workspace.
  for (const auto& x : guesses) {
    problem.evaluate(x.data(), true, e);
    problem.evaluate(x.data(), false, e);
  }
  g_allocs = 0;
  evaluator.inside = 0;
  g_count_allocs = true;
  for (int repeat = 0; repeat < 3; ++repeat) {
    for (const auto& x : guesses) {
      problem.evaluate(x.data(), true, e);
      problem.evaluate(x.data(), false, e);
    }
  }
  g_count_allocs = false;
  std::printf("%s: %ld allocations in 12 evaluations, %ld of them inside the CPU batch evaluator\n", file.c_str(),
              g_allocs.load(), evaluator.inside);
  EXPECT_EQ(g_allocs.load() - evaluator.inside, 0) << file << ": the planner's own part of evaluate() allocated";
  EXPECT_EQ(evaluator.inside, 0) << file << ": the CPU batch evaluator allocated after its first calls";
  EXPECT_GT(problem.min_enforced_distance(), -1.0) << file;  // the evaluation ran (finite distances)
}

// The counter sees both kinds of allocation (else the test below could not fail).
TEST(PlannerNoAlloc, CounterSeesEigenAndContainerAllocations) {
  g_allocs = 0;
  g_count_allocs = true;
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(50, 50);  // Eigen: aligned malloc
  std::vector<double> v(50, 1.0);                      // operator new
  g_count_allocs = false;
  EXPECT_EQ(g_allocs.load(), 2) << m.sum() + v[0];
}

TEST(PlannerNoAlloc, EvaluationWithCpuCollisionAllocatesNothing) {
  check_example("capture.yaml");  // free-floating base: the sensitivity integration
  check_example("catch.yaml");    // fixed base, ballistic target
}

}  // namespace
}  // namespace trajlut::planner
