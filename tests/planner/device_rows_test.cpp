// Soft-min rows computed by the evaluator (softmin_rows.h; the CUDA backend
// in double, ProblemOptions::softmin_rows_on_device):
//  - softmin_exp, the rows' exp on host and device, within 2 ulp of std::exp
//    on the soft-min's range and sane outside it;
//  - a backend without device rows refuses them with a clear error and
//    changes nothing; rows set since by another problem are refused too;
//  - on a GPU (skipped without one): every output of a gradient evaluation
//    with the device rows is bit-identical to the CPU rows on catch (a fixed
//    base: the device rows run) and capture (a free base: the CPU keeps the
//    rows), and value-only evaluations are untouched; the rows call's graph
//    is captured once, relaunched, and captured again for new rows.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "planner_test_util.h"
#include "trajlut/gpu_collision/batch.h"
#if defined(TRAJLUT_HAVE_CUDA)
#include "trajlut/gpu_collision/batch_cuda.h"
#endif
#include "trajlut/gpu_collision/softmin_rows.h"
#include "trajlut/planner/initial_guess.h"
#include "trajlut/planner/trajectory_problem.h"

namespace trajlut::planner {
namespace {

using test::bit_differences;
using test::same_bits;

// Distance in units in the last place between two positive finite doubles.
std::int64_t ulps(double a, double b) {
  std::int64_t ia, ib;
  std::memcpy(&ia, &a, sizeof a);
  std::memcpy(&ib, &b, sizeof b);
  return ia > ib ? ia - ib : ib - ia;
}

TEST(SoftminExp, WithinTwoUlpOfExpOnTheRowsRange) {
  std::int64_t worst = 0;
  double worst_x = 0;
  const auto check = [&](double x) {
    const std::int64_t u = ulps(collision::softmin_exp(x), std::exp(x));
    if (u > worst) worst = u, worst_x = x;
  };
  // The rows ask for x = -beta (d_k - m) in [-37, 0]: a uniform grid, random
  // points, and the reduction's boundaries (k ln2 +- half a step).
  for (int i = 0; i <= 1000000; ++i) check(-37.0 * i / 1000000.0);
  std::mt19937_64 rng(20261222);
  std::uniform_real_distribution<double> U(-37.0, 0.0), W(-708.0, 709.0);
  for (int i = 0; i < 200000; ++i) check(U(rng));
  for (int k = -53; k <= 0; ++k) {
    for (const double h : {-0.5, 0.5}) check(std::max(-37.0, std::min(0.0, (k + h) * std::log(2.0))));
  }
  EXPECT_LE(worst, 2) << "at x = " << worst_x;
  // Outside the rows' range too (not used there, but it is a general exp).
  std::int64_t worst_wide = 0;
  for (int i = 0; i < 200000; ++i) {
    const double x = W(rng);
    worst_wide = std::max(worst_wide, ulps(collision::softmin_exp(x), std::exp(x)));
  }
  EXPECT_LE(worst_wide, 2);
  EXPECT_EQ(collision::softmin_exp(0.0), 1.0);
  EXPECT_EQ(collision::softmin_exp(-1000.0), 0.0);
  EXPECT_EQ(collision::softmin_exp(-std::numeric_limits<double>::infinity()), 0.0);
  EXPECT_EQ(collision::softmin_exp(1000.0), std::numeric_limits<double>::infinity());
  EXPECT_TRUE(std::isnan(collision::softmin_exp(std::numeric_limits<double>::quiet_NaN())));
}

TEST(DeviceRows, TheCpuBackendRefusesThemClearly) {
  const auto sc = test::load_example("catch.yaml");
  const ScenarioCollision col = sc->collision();
  const auto cpu = collision::make_evaluator(col.model, collision::Backend::kCpu, collision::Precision::kDouble);
  EXPECT_FALSE(cpu->supports_softmin_rows());
  collision::SoftminRowSpec spec;
  try {
    cpu->set_softmin_rows(spec);
    ADD_FAILURE() << "set_softmin_rows on the CPU backend did not throw";
  } catch (const std::logic_error& e) {
    EXPECT_NE(std::string(e.what()).find("supports_softmin_rows"), std::string::npos) << e.what();
  }
  std::vector<collision::Pose<double>> poses(static_cast<size_t>(col.model.n_bodies) * 2);
  EXPECT_THROW(cpu->begin_softmin_rows(poses, 2, {}), std::logic_error);
  EXPECT_FALSE(cpu->pending());
  // begin_evaluate does not take the rows' mode either.
  EXPECT_THROW(cpu->begin_evaluate(poses, 2, collision::ResultMode::kSoftminRows), std::logic_error);
  EXPECT_FALSE(cpu->pending());
  // A problem on the CPU backend chains the rows itself (nothing to refuse).
  const TrajectoryProblem problem(*sc, col, *cpu, ProblemOptions{});
  EXPECT_FALSE(problem.rows_on_device());
}

// A backend that keeps soft-min rows, for BatchEvaluator's bookkeeping of
// row ids without a GPU: the CPU evaluator underneath for every other call;
// its rows are zeros of the right size (only the protocol is under test).
class KeepsRows final : public test::ForwardingEvaluator {
 public:
  using ForwardingEvaluator::ForwardingEvaluator;
  bool supports_softmin_rows() const override { return true; }

 protected:
  void keep_softmin_rows(const collision::SoftminRowSpec& spec) override { spec_ = spec; }
  void complete_softmin_rows(const PendingCall&, collision::SoftminRows& out) override {
    out.data.assign(collision::softmin_rows_size(spec_), 0.0);
  }

 private:
  collision::SoftminRowSpec spec_;
};

TEST(DeviceRows, RowsSetSinceByAnotherProblemAreRefused) {
  const auto sc = test::load_example("catch.yaml");
  const ScenarioCollision col = sc->collision();
  const auto cpu = collision::make_evaluator(col.model, collision::Backend::kCpu, collision::Precision::kDouble);
  KeepsRows keeps(*cpu);
  std::vector<collision::Pose<double>> poses(static_cast<size_t>(col.model.n_bodies) * 2);
  EXPECT_THROW(keeps.begin_softmin_rows(poses, 2, {}), std::logic_error) << "no rows set yet";
  collision::SoftminRowSpec spec;
  spec.row_pair = {0};
  spec.njp = 8;
  spec.n_points = 4;
  const int first = keeps.set_softmin_rows(spec), second = keeps.set_softmin_rows(spec);
  EXPECT_GT(first, 0);
  EXPECT_NE(first, second);
  EXPECT_THROW(keeps.begin_softmin_rows(poses, 2, {nullptr, nullptr, nullptr, first}), std::logic_error);
  EXPECT_FALSE(keeps.pending());
  keeps.begin_softmin_rows(poses, 2, {nullptr, nullptr, nullptr, second});
  EXPECT_TRUE(keeps.pending());
  std::vector<double> distances;
  EXPECT_THROW(keeps.finish(distances), std::logic_error) << "a rows call finished into distances";
  EXPECT_TRUE(keeps.pending());
  collision::SoftminRows rows;
  keeps.finish(rows);
  EXPECT_EQ(rows.data.size(), collision::softmin_rows_size(spec));
  EXPECT_FALSE(keeps.pending());

  // Two problems with device rows on one evaluator: the first one's gradient
  // evaluations are refused (its rows are no longer the ones held), not
  // computed with the second's description.
  TrajectoryProblem one(*sc, col, keeps, ProblemOptions{});
  TrajectoryProblem two(*sc, col, keeps, ProblemOptions{});
  ASSERT_TRUE(one.rows_on_device());
  const TargetTrajectory target = test::target_at_fraction(*sc, 0.5);
  one.set_target(&target);
  two.set_target(&target);
  const std::vector<double> x = heuristic_guesses(*sc, target, one, 1).front();
  Evaluation e = one.make_evaluation();
  EXPECT_THROW(one.evaluate(x.data(), true, e), std::logic_error);
  EXPECT_FALSE(keeps.pending());
  EXPECT_NO_THROW(one.evaluate(x.data(), false, e)) << "value-only evaluations do not use the device rows";
  EXPECT_NO_THROW(two.evaluate(x.data(), true, e));
}

void check_same_as_cpu(const std::string& file) {
  if (!collision::cuda_available()) GTEST_SKIP() << "no usable CUDA device";
  const auto sc = test::load_example(file);
  const ScenarioCollision col = sc->collision();
  const auto cpu = collision::make_evaluator(col.model, collision::Backend::kCpu, collision::Precision::kDouble);
  const auto gpu = collision::make_evaluator(col.model, collision::Backend::kCuda, collision::Precision::kDouble);
  ASSERT_TRUE(gpu->supports_softmin_rows());
  ProblemOptions options;
  TrajectoryProblem on_cpu(*sc, col, *cpu, options);
  TrajectoryProblem on_gpu(*sc, col, *gpu, options);
  options.softmin_rows_on_device = false;
  TrajectoryProblem gpu_cpu_rows(*sc, col, *gpu, options);
  EXPECT_FALSE(on_cpu.rows_on_device());
  EXPECT_EQ(on_gpu.rows_on_device(), file == "catch.yaml") << "device rows run for a fixed base only";
  EXPECT_FALSE(gpu_cpu_rows.rows_on_device());

  std::mt19937 rng(20261222);
  int compared = 0;
  for (const double f : {0.2, 0.7}) {
    const TargetTrajectory target = test::target_at_fraction(*sc, f);
    for (TrajectoryProblem* p : {&on_cpu, &on_gpu, &gpu_cpu_rows}) p->set_target(&target);
    const auto trials = test::perturbed_guesses(*sc, target, on_cpu, 6, 0.2, rng);
    for (int trial = 0; trial < 6; ++trial) {
      const std::vector<double>& x = trials[trial];
      for (const bool grad : {true, false}) {
        const std::string what = file + " f " + std::to_string(f) + " trial " + std::to_string(trial) +
                                 (grad ? " gradient" : " value only");
        Evaluation a = on_cpu.make_evaluation(), b = on_gpu.make_evaluation(), c = gpu_cpu_rows.make_evaluation();
        const long long terms0[2] = {on_cpu.timers().distance_gradients, on_gpu.timers().distance_gradients};
        on_cpu.evaluate(x.data(), grad, a);
        on_gpu.evaluate(x.data(), grad, b);
        gpu_cpu_rows.evaluate(x.data(), grad, c);
        for (const Evaluation* e : {&b, &c}) {
          const std::string who = what + (e == &b ? " (device rows)" : " (GPU batch, CPU rows)");
          EXPECT_TRUE(same_bits(a.cost, e->cost)) << who;
          EXPECT_EQ(bit_differences(a.ineq, e->ineq), 0) << who << ": inequalities";
          EXPECT_EQ(bit_differences(a.ineq_jac, e->ineq_jac), 0) << who << ": inequality Jacobian";
          EXPECT_EQ(bit_differences(a.eq, e->eq), 0) << who << ": equalities";
          EXPECT_EQ(bit_differences(a.eq_jac, e->eq_jac), 0) << who << ": equality Jacobian";
        }
        EXPECT_TRUE(same_bits(on_cpu.min_enforced_distance(), on_gpu.min_enforced_distance())) << what;
        EXPECT_EQ(on_cpu.timers().distance_gradients - terms0[0], on_gpu.timers().distance_gradients - terms0[1])
            << what << ": terms chained";
        ++compared;
      }
    }
    for (TrajectoryProblem* p : {&on_cpu, &on_gpu, &gpu_cpu_rows}) p->set_target(nullptr);
  }
  EXPECT_EQ(compared, 24);
  EXPECT_FALSE(gpu->pending());
}

TEST(DeviceRows, CatchSameBitsAsTheCpuRows) { check_same_as_cpu("catch.yaml"); }
TEST(DeviceRows, CaptureSameBitsAsTheCpuRows) { check_same_as_cpu("capture.yaml"); }

#if defined(TRAJLUT_HAVE_CUDA)
// The rows call's kernels as one captured graph (CallLaunch::kAuto, the
// default): captured at the first call, relaunched while the arguments stay
// (new poses and inputs in the same buffers), captured again for rows set
// by another problem; every call the same bits as the CPU rows and as the
// kernels launched on the stream (CallLaunch::kStream).
TEST(DeviceRows, TheGraphIsCapturedOnceAndAgainForNewRows) {
  if (!collision::cuda_available()) GTEST_SKIP() << "no usable CUDA device";
  namespace cu = collision::cuda;
  const auto sc = test::load_example("catch.yaml");
  const ScenarioCollision col = sc->collision();
  const auto cpu = collision::make_evaluator(col.model, collision::Backend::kCpu, collision::Precision::kDouble);
  cu::CudaEvaluator<double> graph(col.model, cu::CallPlan{});
  cu::CudaEvaluator<double> stream(col.model, cu::CallPlan{cu::CallKernels::kAuto, cu::CallIo::kAuto, cu::CallLaunch::kStream});
  TrajectoryProblem on_cpu(*sc, col, *cpu, ProblemOptions{});
  auto on_graph = std::make_unique<TrajectoryProblem>(*sc, col, graph, ProblemOptions{});
  TrajectoryProblem on_stream(*sc, col, stream, ProblemOptions{});
  ASSERT_TRUE(on_graph->rows_on_device());
  ASSERT_TRUE(on_stream.rows_on_device());
  const TargetTrajectory target = test::target_at_fraction(*sc, 0.4);
  for (TrajectoryProblem* p : {&on_cpu, on_graph.get(), &on_stream}) p->set_target(&target);
  std::mt19937 rng(20261223);
  const auto trials = test::perturbed_guesses(*sc, target, on_cpu, 5, 0.2, rng);
  const auto same_as_cpu = [&](TrajectoryProblem& p, const std::vector<double>& x, const std::string& who) {
    Evaluation a = on_cpu.make_evaluation(), b = p.make_evaluation();
    on_cpu.evaluate(x.data(), true, a);
    p.evaluate(x.data(), true, b);
    EXPECT_TRUE(same_bits(a.cost, b.cost)) << who;
    EXPECT_EQ(bit_differences(a.ineq, b.ineq), 0) << who << ": inequalities";
    EXPECT_EQ(bit_differences(a.ineq_jac, b.ineq_jac), 0) << who << ": inequality Jacobian";
  };
  for (int t = 0; t < 5; ++t) {
    const std::string what = "trial " + std::to_string(t);
    same_as_cpu(*on_graph, trials[t], what + " (graph)");
    EXPECT_TRUE(graph.last_profile().graph) << what;
    EXPECT_EQ(graph.last_profile().captured, t == 0) << what << ": captured at the first call only";
    same_as_cpu(on_stream, trials[t], what + " (stream)");
    EXPECT_FALSE(stream.last_profile().graph) << what;
  }
  // Rows set by another problem on the same evaluator: captured again, once.
  on_graph.reset();
  TrajectoryProblem again(*sc, col, graph, ProblemOptions{});
  again.set_target(&target);
  for (int t = 0; t < 2; ++t) {
    same_as_cpu(again, trials[t], "new rows, trial " + std::to_string(t));
    EXPECT_EQ(graph.last_profile().captured, t == 0);
  }
  // A full-results call in between leaves the graph as it was.
  std::vector<collision::DistanceResult<double>> full;
  std::vector<collision::Pose<double>> poses(static_cast<size_t>(col.model.n_bodies) * again.n_via());
  for (auto& X : poses) X = collision::Pose<double>::identity();
  graph.evaluate(poses, again.n_via(), full);
  EXPECT_FALSE(graph.last_profile().graph);
  same_as_cpu(again, trials[2], "after a full-results call");
  EXPECT_FALSE(graph.last_profile().captured);
  for (TrajectoryProblem* p : {&on_cpu, &on_stream, &again}) p->set_target(nullptr);
}
#endif

}  // namespace
}  // namespace trajlut::planner
