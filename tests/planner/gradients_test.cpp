// Every row of the cell's NLP (cost, velocity rows, collision rows in both
// layouts, terminal equalities) against its finite-difference twin, at
// fixed-seed random decision vectors near the heuristic guesses, on both
// shipped examples.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "planner_test_util.h"
#include "trajlut/gpu_collision/batch.h"
#include "trajlut/planner/initial_guess.h"
#include "trajlut/planner/trajectory_problem.h"

namespace trajlut::planner {
namespace {

struct Mismatch {
  double worst = 0;  // max |analytic - fd| / max(1, |fd|)
  std::string where;
};

void compare(const std::string& what, const double* a, const double* fd, int n, Mismatch& m) {
  for (int i = 0; i < n; ++i) {
    const double e = std::abs(a[i] - fd[i]) / std::max(1.0, std::abs(fd[i]));
    if (e > m.worst) {
      m.worst = e;
      m.where = what + " d/dx[" + std::to_string(i) + "]: analytic " + std::to_string(a[i]) + " fd " +
                std::to_string(fd[i]);
    }
  }
}

void check_example(const std::string& file, CollisionLayout layout, TerminalForm terminal,
                   const std::vector<double>& params_frac, GraspForm grasp = GraspForm::kFullPose) {
  auto edited = std::make_shared<Scenario>(*test::load_example(file));
  edited->grasp.form = grasp;
  const std::shared_ptr<const Scenario> sc = edited;
  const ScenarioCollision col = sc->collision();
  auto evaluator = collision::make_evaluator(col.model, collision::Backend::kCpu, collision::Precision::kDouble);
  ProblemOptions options;
  options.layout = layout;
  options.terminal = terminal;
  TrajectoryProblem problem(*sc, col, *evaluator, options);
  std::vector<double> params;
  for (size_t a = 0; a < sc->axes.size(); ++a) {
    params.push_back(sc->axes[a].lo + params_frac[a % params_frac.size()] * (sc->axes[a].hi - sc->axes[a].lo));
  }
  const TargetTrajectory target(sc->target, sc->motion, sc->target_initial_state(params), sc->T_max);
  problem.set_target(&target);
  const auto guesses = heuristic_guesses(*sc, target, problem, 3);
  std::mt19937 rng(20261214);
  std::uniform_real_distribution<double> U(-1, 1);
  Evaluation an = problem.make_evaluation(), fd = problem.make_evaluation();
  const int n = problem.n_x();
  for (int trial = 0; trial < 6; ++trial) {
    std::vector<double> x = guesses[trial % guesses.size()];
    // 0.15 rad around the guess: away from the guess's symmetric shape, still
    // mostly collision-free (penetrating configurations are valid inputs too).
    // 1e-3 inside the bounds: the finite difference stays central (a
    // one-sided one at a bound has an O(h) error).
    for (int i = 0; i + 1 < n; ++i) {
      x[i] = std::clamp(x[i] + 0.15 * U(rng), problem.lower_bounds()[i] + 1e-3, problem.upper_bounds()[i] - 1e-3);
    }
    x.back() = sc->T_min + (0.2 + 0.6 * (U(rng) + 1) / 2) * (sc->T_max - sc->T_min);
    problem.evaluate(x.data(), true, an);
    // Step 1e-6: central-difference truncation ~h^2 f''' and round-off
    // ~eps |f| / h balance near 1e-6 for O(1) functions of O(1) variables.
    finite_difference_gradients(problem, x, 1e-6, fd);
    Mismatch cost, vel, coll, term;
    compare("cost", an.cost_grad.data(), fd.cost_grad.data(), n, cost);
    for (int r = 0; r < problem.n_ineq(); ++r) {
      Mismatch& m = r < problem.n_velocity_rows()                          ? vel
                    : r >= problem.n_ineq() - problem.n_terminal_rows() ? term
                                                                        : coll;
      compare(problem.ineq_name(r), &an.ineq_jac[size_t(r) * n], &fd.ineq_jac[size_t(r) * n], n, m);
    }
    for (int r = 0; r < problem.n_eq(); ++r) {
      compare(problem.eq_name(r), &an.eq_jac[size_t(r) * n], &fd.eq_jac[size_t(r) * n], n, term);
    }
    std::printf("%s trial %d: worst relative mismatch cost %.2e, velocity %.2e, collision %.2e, terminal %.2e\n",
                file.c_str(), trial, cost.worst, vel.worst, coll.worst, term.worst);
    // Tolerances (observed worst: ~1e-9 for velocity and collision rows and
    // the terminal errors themselves, up to ~2e-7 for the cost).  The cost
    // (~1e3 at T ~ 0.5 s on catch) carries the finite difference's round-off
    // eps |f| / h ~ 1e-7: 1e-6.  Velocity rows are linear: 1e-7.  Collision
    // rows and terminal equalities go through the base integration, whose
    // d/dq the model takes by central differences (~1e-9), and the witness
    // points: 1e-6.  Norm-form terminal rows |e|^2 / tol^2 multiply e's
    // gradient error by 2 |e| / tol^2 (~1e4 for |e| = 0.1 m, tol = 5 mm): 1e-4.
    // A wrong term (a missing chain-rule factor, a wrong sign) shows up at
    // 1e-2 or more.
    const double term_tol = terminal == TerminalForm::kEquality ? 1e-6 : 1e-4;
    EXPECT_LT(cost.worst, 1e-6) << cost.where;
    EXPECT_LT(vel.worst, 1e-7) << vel.where;
    EXPECT_LT(coll.worst, 1e-6) << coll.where;
    EXPECT_LT(term.worst, term_tol) << term.where;
  }
}

// Free-floating base (base sensitivities in every row) and fixed base
// (ballistic target), each collision layout and terminal form once.
TEST(PlannerGradients, CaptureSoftMinNormTerminal) {
  check_example("capture.yaml", CollisionLayout::kSoftMinPerPair, TerminalForm::kNormInequality, {0.1, 0.9, 0.3});
}
TEST(PlannerGradients, CapturePerViaPointEqualityTerminal) {
  check_example("capture.yaml", CollisionLayout::kPerViaPoint, TerminalForm::kEquality, {0.8, 0.2});
}
TEST(PlannerGradients, CatchSoftMinEqualityTerminal) {
  check_example("catch.yaml", CollisionLayout::kSoftMinPerPair, TerminalForm::kEquality, {0.0, 1.0, 0.5});
}
TEST(PlannerGradients, CatchApproachAxisEqualityTerminal) {
  check_example("catch.yaml", CollisionLayout::kSoftMinPerPair, TerminalForm::kEquality, {0.3, 0.6}, GraspForm::kApproachAxis);
}
TEST(PlannerGradients, CaptureApproachAxisNormTerminal) {
  check_example("capture.yaml", CollisionLayout::kSoftMinPerPair, TerminalForm::kNormInequality, {0.4, 0.7},
                GraspForm::kApproachAxis);
}
TEST(PlannerGradients, CapturePositionOnlyEqualityTerminal) {
  check_example("capture.yaml", CollisionLayout::kSoftMinPerPair, TerminalForm::kEquality, {0.2, 0.5},
                GraspForm::kPosition);
}
TEST(PlannerGradients, CatchPerViaPointNormTerminal) {
  check_example("catch.yaml", CollisionLayout::kPerViaPoint, TerminalForm::kNormInequality, {0.7, 0.3});
}

}  // namespace
}  // namespace trajlut::planner
