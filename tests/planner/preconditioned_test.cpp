// PreconditionedProblem: the map makes the cost's Hessian a multiple of the
// identity, its gradients match their finite-difference twins in y, x and y
// map back exactly, the control points' bounds hold as rows and after the
// clamp, and a cell solved through it passes the finer re-check.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>
#include <random>
#include <vector>

#include "planner_test_util.h"
#include "trajlut/gpu_collision/batch.h"
#include "trajlut/planner/cell_solver.h"
#include "trajlut/planner/initial_guess.h"
#include "trajlut/planner/preconditioned_problem.h"
#include "trajlut/planner/trajectory_check.h"
#include "trajlut/planner/trajectory_problem.h"

namespace trajlut::planner {
namespace {

struct Fixture {
  explicit Fixture(const std::string& file)
      : sc(test::load_example(file)),
        col(sc->collision()),
        evaluator(collision::make_evaluator(col.model, collision::Backend::kCpu, collision::Precision::kDouble)),
        problem(*sc, col, *evaluator, ProblemOptions{}),
        target(std::make_unique<TargetTrajectory>(test::target_at_fraction(*sc, 0.7))) {
    problem.set_target(target.get());
  }
  std::shared_ptr<const Scenario> sc;
  ScenarioCollision col;
  std::unique_ptr<collision::BatchEvaluator> evaluator;
  TrajectoryProblem problem;
  std::unique_ptr<TargetTrajectory> target;
};

// A^T G A = k I with det A = 1, G the free control points' acceleration Gram.
void expect_cost_hessian_shape_identity(const std::string& file) {
  Fixture f(file);
  PreconditionedProblem pre(f.problem);
  const int nc = f.problem.n_ctrl(), np = nc + 2;
  const auto& G = f.problem.basis().second_derivative_gram();
  Eigen::MatrixXd Gf(nc, nc);
  for (int a = 0; a < nc; ++a)
    for (int b = 0; b < nc; ++b) Gf(a, b) = G[(a + 2) * np + (b + 2)];
  const Eigen::MatrixXd& A = pre.block();
  const Eigen::MatrixXd H = A.transpose() * Gf * A;
  const double k = H(0, 0);
  ASSERT_GT(k, 0);
  // The Gram's own spread, for scale: what the identity start of plain SLSQP gets wrong.
  const Eigen::VectorXd ev = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(Gf).eigenvalues();
  std::printf("%s: Gram condition number %.3g; A^T G A = %.6g I\n", file.c_str(), ev.maxCoeff() / ev.minCoeff(), k);
  for (int a = 0; a < nc; ++a)
    for (int b = 0; b < nc; ++b) EXPECT_NEAR(H(a, b) / k, a == b ? 1.0 : 0.0, 1e-12) << a << "," << b;
  EXPECT_NEAR(A.determinant(), 1.0, 1e-12);
}
TEST(PreconditionedProblem, MakesTheCostHessianAMultipleOfTheIdentityCapture) {
  expect_cost_hessian_shape_identity("capture.yaml");
}
TEST(PreconditionedProblem, MakesTheCostHessianAMultipleOfTheIdentityCatch) {
  expect_cost_hessian_shape_identity("catch.yaml");
}

// Every row's gradient in y against central differences in y (the map is
// linear: the x-gradients' accuracy carries over; tolerances as in
// gradients_test.cpp), at points near the heuristic guesses.
void expect_gradients_match(const std::string& file) {
  Fixture f(file);
  PreconditionedProblem pre(f.problem);
  const int n = pre.n_x();
  std::mt19937 rng(20261222);
  Evaluation an = pre.make_evaluation(), fd = pre.make_evaluation();
  // In y the control points are unbounded: the differences are central also at a bound of x.
  for (const std::vector<double>& x : test::perturbed_guesses(*f.sc, *f.target, f.problem, 2, 0.15, rng)) {
    const std::vector<double> y = pre.to_y(x);
    pre.evaluate(y.data(), true, an);
    finite_difference_gradients(pre, y, 1e-6, fd);
    const auto worst = [](const double* a, const double* b, int m) {
      double w = 0;
      for (int i = 0; i < m; ++i) w = std::max(w, std::abs(a[i] - b[i]) / std::max(1.0, std::abs(b[i])));
      return w;
    };
    EXPECT_LT(worst(an.cost_grad.data(), fd.cost_grad.data(), n), 1e-6) << file << " cost";
    for (int r = 0; r < pre.n_ineq(); ++r) {
      EXPECT_LT(worst(&an.ineq_jac[size_t(r) * n], &fd.ineq_jac[size_t(r) * n], n), 1e-6) << file << " " << pre.ineq_name(r);
    }
    for (int r = 0; r < pre.n_eq(); ++r) {
      EXPECT_LT(worst(&an.eq_jac[size_t(r) * n], &fd.eq_jac[size_t(r) * n], n), 1e-6) << file << " " << pre.eq_name(r);
    }
  }
}
TEST(PreconditionedProblem, GradientsMatchFiniteDifferencesCapture) { expect_gradients_match("capture.yaml"); }
TEST(PreconditionedProblem, GradientsMatchFiniteDifferencesCatch) { expect_gradients_match("catch.yaml"); }

// y = M^-1 x maps back to x; the bound rows are the bounds' excess; a y beyond
// a bound is clamped onto it; T keeps its box.
TEST(PreconditionedProblem, MapsBackAndKeepsTheBounds) {
  Fixture f("capture.yaml");
  PreconditionedProblem pre(f.problem);
  const int n = pre.n_x(), nz = n - 1, m0 = f.problem.n_ineq();
  std::vector<double> x = heuristic_guesses(*f.sc, *f.target, f.problem, 1).at(0);
  const std::vector<double> back = pre.to_x_within_bounds(pre.to_y(x));
  for (int i = 0; i < n; ++i) EXPECT_NEAR(back[i], x[i], 1e-12 * std::max(1.0, std::abs(x[i]))) << i;
  EXPECT_EQ(pre.lower_bounds()[nz], f.problem.lower_bounds()[nz]);
  EXPECT_EQ(pre.upper_bounds()[nz], f.problem.upper_bounds()[nz]);
  EXPECT_TRUE(std::isinf(pre.lower_bounds()[0]) && std::isinf(pre.upper_bounds()[0]));
  ASSERT_EQ(pre.n_ineq(), m0 + 2 * nz);  // capture's joints all have finite limits
  // Control point 0 pushed 0.1 rad past its upper bound.
  x[0] = f.problem.upper_bounds()[0] + 0.1;
  const std::vector<double> y = pre.to_y(x);
  Evaluation e = pre.make_evaluation();
  pre.evaluate(y.data(), false, e);
  EXPECT_NEAR(e.ineq[m0 + 0], 0.1, 1e-12);                                    // x_0 - ub_0
  EXPECT_NEAR(e.ineq[m0 + 1], f.problem.lower_bounds()[0] - x[0], 1e-12);     // lb_0 - x_0
  EXPECT_EQ(pre.ineq_name(m0), "upper bound of control point 0");
  EXPECT_EQ(pre.to_x_within_bounds(y)[0], f.problem.upper_bounds()[0]);
}

// A capture cell solved through the map (CellSolver's default) converges and
// passes the re-check on a grid ten times finer; without it, too.
TEST(PreconditionedProblem, CellSolvedThroughItPassesTheFinerCheck) {
  const auto sc = test::load_example("capture.yaml");
  std::vector<double> params;
  for (const auto& a : sc->axes) params.push_back(0.5 * (a.lo + a.hi));
  for (const bool precondition : {true, false}) {
    SolverConfig config;
    config.use_seeds = false;
    config.precondition = precondition;
    CellSolver solver(sc, config);
    const CellResult r = solver.solve(params, {});
    ASSERT_EQ(r.status, CellStatus::kConverged) << r.reason;
    const TrajectoryCheck c = check_trajectory(*sc, params, r);
    std::printf("precondition %d: cost %.6g, T %.4f, %d iterations; fine grid: d at via %.4f m, between %.4f m\n",
                precondition, r.cost, r.T, r.iterations, c.min_distance_at_via, c.min_distance_between);
    // As PlannerCells (cells_test.cpp): collision rows to 1e-6 m, positions exact (the clamp), velocity
    // rows to vmax 1e-6 / T_min, the terminal errors within the scenario's tolerances.
    const Tolerances& tol = sc->tolerances;
    EXPECT_GE(c.min_distance_at_via, sc->safety_margin - 1e-6);
    EXPECT_GT(c.min_distance_between, 0.0) << c.closest_pair;
    EXPECT_LE(c.position_limit_excess, 1e-12);
    EXPECT_LE(c.velocity_limit_excess, 1e-5);
    EXPECT_LE(c.terminal_position_error, tol.position);
    EXPECT_LE(c.terminal_angle_error, tol.orientation);
    EXPECT_LE(c.terminal_velocity_error, tol.velocity);
  }
}

}  // namespace
}  // namespace trajlut::planner
