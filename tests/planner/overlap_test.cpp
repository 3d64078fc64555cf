// TrajectoryProblem::evaluate overlaps the collision call with CPU work:
// begin_evaluate as soon as the poses are known, finish after the base
// sensitivity layout, cost, velocity and terminal rows and the joints' lanes
// (ProblemOptions::overlap_collision).  Checked here, tolerance 0 (the reorder
// moves computations, it changes none, so any differing bit is a bug):
//  - against the sequential reference (overlap_collision = false: finish right
//    after begin, everything else after it) on both shipped examples, both
//    collision layouts, with and without gradient, every output of evaluate();
//  - against an evaluator that reads the poses at begin_evaluate, as a GPU does
//    (the CPU evaluator reads them in finish): nothing between begin and
//    finish may change them;
//  - the timers: overlap_s is the CPU work between begin and finish (0 without
//    overlap), and a CPU evaluator never counts as GPU wait.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "planner_test_util.h"
#include "trajlut/gpu_collision/batch.h"
#include "trajlut/planner/initial_guess.h"
#include "trajlut/planner/trajectory_problem.h"

namespace trajlut::planner {
namespace {

using test::bit_differences;
using test::same_bits;

// Computes the whole call in begin_evaluate from the poses as they are then
// (what a GPU reads: the CUDA evaluator copies them into its pinned buffer in
// begin_evaluate) and hands the stored results out in finish.
class ReadsPosesAtBegin final : public test::ForwardingEvaluator {
 public:
  using ForwardingEvaluator::ForwardingEvaluator;

 protected:
  void start(const PendingCall& call) override {
    if (call.mode == collision::ResultMode::kFull) {
      inner_.evaluate(*call.X_WB, call.n_frames, full_);
    } else {
      inner_.evaluate_distances(*call.X_WB, call.n_frames, distances_);
    }
  }
  void complete_full(const PendingCall&, std::vector<collision::DistanceResult<double>>& out) override { out = full_; }
  void complete_distances(const PendingCall&, std::vector<double>& out) override { out = distances_; }

 private:
  std::vector<collision::DistanceResult<double>> full_;
  std::vector<double> distances_;
};

struct Outputs {
  Evaluation e;
  std::vector<double> q, base, extra;  // q_via, base poses, min distance and terminal errors
};

Outputs evaluate_at(TrajectoryProblem& problem, const std::vector<double>& x, bool with_gradient) {
  Outputs o{problem.make_evaluation(), {}, {}, {}};
  problem.evaluate(x.data(), with_gradient, o.e);
  for (const auto& q : problem.q_via()) o.q.insert(o.q.end(), q.data(), q.data() + q.size());
  for (const BasePose& b : problem.base_via()) {
    o.base.insert(o.base.end(), {b.p_W.x(), b.p_W.y(), b.p_W.z(), b.q_WBase.w(), b.q_WBase.x(), b.q_WBase.y(),
                                 b.q_WBase.z()});
  }
  o.extra = {problem.min_enforced_distance(), problem.terminal_position_error(), problem.terminal_angle_error(),
             problem.terminal_velocity_error()};
  return o;
}

void expect_same(const Outputs& a, const Outputs& b, const std::string& what) {
  EXPECT_TRUE(same_bits(a.e.cost, b.e.cost)) << what << ": cost";
  EXPECT_EQ(bit_differences(a.e.cost_grad, b.e.cost_grad), 0) << what << ": cost gradient";
  EXPECT_EQ(bit_differences(a.e.ineq, b.e.ineq), 0) << what << ": inequalities";
  EXPECT_EQ(bit_differences(a.e.ineq_jac, b.e.ineq_jac), 0) << what << ": inequality Jacobian";
  EXPECT_EQ(bit_differences(a.e.eq, b.e.eq), 0) << what << ": equalities";
  EXPECT_EQ(bit_differences(a.e.eq_jac, b.e.eq_jac), 0) << what << ": equality Jacobian";
  EXPECT_EQ(bit_differences(a.q, b.q), 0) << what << ": q at the via points";
  EXPECT_EQ(bit_differences(a.base, b.base), 0) << what << ": base poses";
  EXPECT_EQ(bit_differences(a.extra, b.extra), 0) << what << ": min distance, terminal errors";
}

void check_overlap(const std::string& file, CollisionLayout layout, TerminalForm terminal) {
  const auto sc = test::load_example(file);
  const ScenarioCollision col = sc->collision();
  const auto cpu = collision::make_evaluator(col.model, collision::Backend::kCpu, collision::Precision::kDouble);
  ReadsPosesAtBegin eager(*cpu);
  ProblemOptions options;
  options.layout = layout;
  options.terminal = terminal;
  options.overlap_collision = true;
  TrajectoryProblem overlapped(*sc, col, *cpu, options);
  TrajectoryProblem at_begin(*sc, col, eager, options);
  options.overlap_collision = false;
  TrajectoryProblem sequential(*sc, col, *cpu, options);

  std::mt19937 rng(20261215);
  int compared = 0;
  // Two cells (target motions), perturbed heuristic guesses, T across its range;
  // the three problems interleaved so that stale state of an earlier x would show.
  for (const double f : {0.3, 0.8}) {
    const TargetTrajectory target = test::target_at_fraction(*sc, f);
    for (TrajectoryProblem* p : {&overlapped, &at_begin, &sequential}) p->set_target(&target);
    const auto trials = test::perturbed_guesses(*sc, target, overlapped, 4, 0.15, rng);
    for (int trial = 0; trial < 4; ++trial) {
      const std::vector<double>& x = trials[trial];
      for (const bool grad : {true, false}) {
        const std::string what = file + " f " + std::to_string(f) + " trial " + std::to_string(trial) +
                                 (grad ? " gradient" : " value only");
        const Outputs ref = evaluate_at(sequential, x, grad);
        expect_same(evaluate_at(overlapped, x, grad), ref, what + " (overlapped vs sequential)");
        expect_same(evaluate_at(at_begin, x, grad), ref, what + " (poses read at begin vs sequential)");
        ++compared;
      }
    }
    for (TrajectoryProblem* p : {&overlapped, &at_begin, &sequential}) p->set_target(nullptr);
  }
  EXPECT_EQ(compared, 16);
  // overlap_s: the work between begin and finish (> 0 when it runs, 0 when the
  // call is finished at once); the CPU evaluator computes in finish, which is
  // collision work, never GPU wait.
  EXPECT_GT(overlapped.timers().overlap_s, 0.0);
  EXPECT_EQ(sequential.timers().overlap_s, 0.0);
  EXPECT_EQ(overlapped.timers().gpu_wait_s, 0.0);
  EXPECT_GT(overlapped.timers().batch_s, 0.0);
  EXPECT_GE(overlapped.timers().collision_s, overlapped.timers().batch_s);
  EXPECT_FALSE(cpu->pending());
}

TEST(PlannerOverlap, CaptureSameBitsAsTheSequentialCall) {
  check_overlap("capture.yaml", CollisionLayout::kSoftMinPerPair, TerminalForm::kEquality);
  check_overlap("capture.yaml", CollisionLayout::kPerViaPoint, TerminalForm::kNormInequality);
}
TEST(PlannerOverlap, CatchSameBitsAsTheSequentialCall) {
  check_overlap("catch.yaml", CollisionLayout::kSoftMinPerPair, TerminalForm::kNormInequality);
  check_overlap("catch.yaml", CollisionLayout::kPerViaPoint, TerminalForm::kEquality);
}

}  // namespace
}  // namespace trajlut::planner
