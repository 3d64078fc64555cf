// Solved cells of the shipped examples, re-checked independently on a
// via-point grid ten times finer; determinism; seeds; input errors.
// (The full 20+ cells per example run in `trajlut-bench-planner cells`,
// docs/performance.md; too slow for ctest.)
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "planner_test_util.h"
#include "trajlut/planner/cell_solver.h"
#include "trajlut/planner/trajectory_check.h"

namespace trajlut::planner {
namespace {

// Every converged cell must pass the independent re-check; every infeasible
// one must fail it somewhere (so "infeasible" is never a lost success and
// "converged" never hides a violation).
void solve_and_recheck(const std::string& file, const std::vector<std::int64_t>& cells, int min_converged) {
  const auto sc = test::load_example(file);
  CellSolver solver(sc, SolverConfig{});
  int converged = 0;
  for (const auto id : cells) {
    const auto params = sc->cell_params(id);
    const CellResult r = solver.solve(params, {});
    ASSERT_NE(r.status, CellStatus::kFailed) << file << " cell " << id << ": " << r.reason;
    const TrajectoryCheck c = check_trajectory(*sc, params, r);
    std::printf("%s cell %lld: %s cost %.5g T %.3f | fine grid: d at via %.4f m, between via %.4f m (%s), "
                "|dp| %.2e angle %.2e |dv| %.2e, limit excess q %.1e qdot %.1e\n",
                file.c_str(), static_cast<long long>(id), to_string(r.status), r.cost, r.T, c.min_distance_at_via,
                c.min_distance_between, c.closest_pair.c_str(), c.terminal_position_error, c.terminal_angle_error,
                c.terminal_velocity_error, c.position_limit_excess, c.velocity_limit_excess);
    // The re-evaluated spline reproduces the reported via points: same
    // arithmetic on the same numbers up to summation order, 1e-12 rad.
    EXPECT_LT(c.max_q_difference, 1e-12);
    const Tolerances& tol = sc->tolerances;
    // Collision rows are satisfied to 1e-6 m (their NLopt tolerance); the
    // soft-min rows are conservative, so the via points themselves keep it.
    const bool collision_ok = c.min_distance_at_via >= sc->safety_margin - 1e-6;
    // Velocity rows allow |V| / vmax - T <= 1e-6 s: qdot over its limit by at
    // most vmax * 1e-6 / T_min (< 1e-5 rad/s here); positions are bounds (exact).
    const bool limits_ok = c.position_limit_excess <= 1e-12 && c.velocity_limit_excess <= 1e-5;
    const bool terminal_ok = c.terminal_position_error <= tol.position && c.terminal_angle_error <= tol.orientation &&
                             c.terminal_velocity_error <= tol.velocity;
    if (r.status == CellStatus::kConverged || r.status == CellStatus::kFeasible) {
      ++converged;
      EXPECT_TRUE(collision_ok) << "cell " << id << " d at via " << c.min_distance_at_via;
      EXPECT_TRUE(limits_ok) << "cell " << id;
      EXPECT_TRUE(terminal_ok) << "cell " << id;
      // The planner re-checks the same fine grid: the margin holds between via points too.
      EXPECT_GE(c.min_distance_between, sc->safety_margin - 1e-6) << "cell " << id << " " << c.closest_pair;
      EXPECT_LE(r.max_violation, std::max({tol.position, tol.orientation, tol.velocity}));
      EXPECT_NEAR(r.min_signed_distance, std::min(c.min_distance_at_via, c.min_distance_between), 1e-12)
          << "cell " << id;
    } else {
      EXPECT_FALSE(collision_ok && limits_ok && terminal_ok)
          << "cell " << id << " reported infeasible but passes the re-check: " << r.reason;
    }
    EXPECT_GT(r.starts, 0);
    EXPECT_GE(r.best_start, 0);
    EXPECT_GT(r.time.wall_s, 0);
    EXPECT_GE(r.time.wall_s + 1e-9, r.time.collision_s + r.time.dynamics_s);
    EXPECT_EQ(static_cast<int>(r.q_via.size()), r.n_via * r.n_joints);
    EXPECT_EQ(static_cast<int>(r.coefficients.size()), r.n_joints * r.n_ctrl);
  }
  EXPECT_GE(converged, min_converged) << file;
}

// Spread over the grid: corners, edges and the centre (27 cells: ids 0..26).
TEST(PlannerCells, CatchConvergedCellsPassTheFineRecheck) {
  solve_and_recheck("catch.yaml", {0, 4, 8, 13, 17, 22, 26}, 4);
}

// capture: the centre (no tumbling, no initial attitude) and two other cells.
TEST(PlannerCells, CaptureConvergedCellsPassTheFineRecheck) {
  const auto sc = test::load_example("capture.yaml");
  solve_and_recheck("capture.yaml", {sc->n_cells() / 2, 121, 607}, 1);
}

bool bit_identical(const CellResult& a, const CellResult& b) {
  auto same = [](const std::vector<double>& x, const std::vector<double>& y) {
    return x.size() == y.size() && (x.empty() || std::memcmp(x.data(), y.data(), x.size() * sizeof(double)) == 0);
  };
  return a.status == b.status && std::memcmp(&a.cost, &b.cost, sizeof(double)) == 0 &&
         std::memcmp(&a.T, &b.T, sizeof(double)) == 0 && same(a.coefficients, b.coefficients) &&
         same(a.q_via, b.q_via) && same(a.base_pose_via, b.base_pose_via) && a.iterations == b.iterations &&
         a.evaluations == b.evaluations && a.best_start == b.best_start;
}

TEST(PlannerCells, SameCellTwiceIsBitIdentical) {
  for (const std::string file : {"catch.yaml", "capture.yaml"}) {
    const auto sc = test::load_example(file);
    const auto params = sc->cell_params(file == "catch.yaml" ? 13 : 607);
    CellSolver one(sc, SolverConfig{}), other(sc, SolverConfig{});
    const CellResult a = one.solve(params, {});
    const CellResult b = one.solve(params, {});    // same solver, reused scratch
    const CellResult c = other.solve(params, {});  // a fresh solver
    EXPECT_TRUE(bit_identical(a, b)) << file;
    EXPECT_TRUE(bit_identical(a, c)) << file;
  }
}

TEST(PlannerCells, AnOptimalSeedIsKept) {
  const auto sc = test::load_example("catch.yaml");
  const auto params = sc->cell_params(13);
  CellSolver solver(sc, SolverConfig{});
  const CellResult cold = solver.solve(params, {});
  ASSERT_EQ(cold.status, CellStatus::kConverged) << cold.reason;
  // Default config: seeds first, and the heuristic starts are skipped once
  // the seed converged (stop_at_converged_seed).
  CellSolver seeded_solver(sc, SolverConfig{});
  const CellResult seeded = seeded_solver.solve(params, {Seed{cold.T, cold.coefficients}});
  EXPECT_EQ(seeded.status, CellStatus::kConverged);
  EXPECT_EQ(seeded.starts, 1);
  EXPECT_EQ(seeded.best_start, 0);
  // Started at a converged point, SLSQP keeps it feasible and can only lower
  // the cost (the cold run stopped on ftol_rel, not at the exact optimum), in
  // fewer evaluations than the cold solve's four starts.  1e-12 relative:
  // rounding of the same cost.
  EXPECT_LE(seeded.cost, cold.cost * (1 + 1e-12));
  EXPECT_GT(seeded.cost, 0.9 * cold.cost);  // the same local optimum, not another one
  EXPECT_LT(seeded.evaluations, cold.evaluations);
  // Cold starts all run (the scenario's solver.starts).
  EXPECT_EQ(cold.starts, sc->solver.starts);

  // Baseline (use_seeds = false) ignores the seed: the same result as cold.
  SolverConfig baseline;
  baseline.use_seeds = false;
  CellSolver baseline_solver(sc, baseline);
  EXPECT_TRUE(bit_identical(baseline_solver.solve(params, {Seed{cold.T, cold.coefficients}}), cold));
}

TEST(PlannerCells, SeedsAreRankedAtTheCellBestFirst) {
  const auto sc = test::load_example("catch.yaml");
  const auto params = sc->cell_params(13);
  CellSolver solver(sc, SolverConfig{});
  const CellResult cold = solver.solve(params, {});
  ASSERT_EQ(cold.status, CellStatus::kConverged) << cold.reason;
  // A poor seed handed in first: the optimum with every joint's control
  // points moved by 0.3 rad, so its terminal rows are violated by far more
  // than the optimum's (which is feasible).  Ranked at the cell, the optimal
  // seed runs first, converges, and the poor one is never run: one start,
  // the same optimum as from the optimal seed alone (AnOptimalSeedIsKept).
  Seed poor{cold.T, cold.coefficients};
  for (double& c : poor.coefficients) c += 0.3;
  const CellResult seeded = solver.solve(params, {poor, Seed{cold.T, cold.coefficients}});
  EXPECT_EQ(seeded.status, CellStatus::kConverged);
  EXPECT_EQ(seeded.starts, 1);
  EXPECT_EQ(seeded.best_start, 0);
  // 1e-12 relative: rounding of the same cost; 0.9: the same local optimum.
  EXPECT_LE(seeded.cost, cold.cost * (1 + 1e-12));
  EXPECT_GT(seeded.cost, 0.9 * cold.cost);
  // The same run as with the optimal seed alone, bit for bit, plus the one
  // ranking evaluation of the poor seed.
  const CellResult alone = solver.solve(params, {Seed{cold.T, cold.coefficients}});
  EXPECT_EQ(seeded.cost, alone.cost);
  EXPECT_EQ(seeded.coefficients, alone.coefficients);
  EXPECT_EQ(seeded.iterations, alone.iterations);
  EXPECT_EQ(seeded.evaluations, alone.evaluations + 1);
}

TEST(PlannerCells, SeededStartsBoundTheStartsOfASeededCellOnly) {
  const auto sc = test::load_example("catch.yaml");
  const auto params = sc->cell_params(13);
  ASSERT_EQ(sc->solver.starts, 4);
  // Every start runs (no stop at the converged seed), so the counts show the budget.
  SolverConfig every_start;
  every_start.stop_at_converged_seed = false;
  CellSolver solver(sc, every_start);
  const CellResult cold = solver.solve(params, {});
  ASSERT_EQ(cold.status, CellStatus::kConverged) << cold.reason;
  Seed s0{cold.T, cold.coefficients}, s1 = s0, s2 = s0;
  for (double& c : s1.coefficients) c += 0.1;
  for (double& c : s2.coefficients) c -= 0.1;
  // Default: three seeds (starts - 1) and one heuristic guess.
  EXPECT_EQ(solver.solve(params, {s0, s1, s2}).starts, 4);
  SolverConfig two = every_start;
  two.max_seeded_starts = 2;
  CellSolver bounded(sc, two);
  // Two starts: the best-ranked seed, then one heuristic guess; its first start
  // is the default's first start, bit for bit (the same seed, ranked the same).
  const CellResult r = bounded.solve(params, {s0, s1, s2});
  EXPECT_EQ(r.starts, 2);
  EXPECT_EQ(r.status, CellStatus::kConverged);
  SolverConfig one_start = every_start;
  one_start.max_starts = 1;
  CellSolver first_only(sc, one_start);
  const CellResult first = first_only.solve(params, {s0, s1, s2});
  EXPECT_EQ(first.starts, 1);
  EXPECT_LE(r.cost, first.cost);  // the best of two starts, one of them the same run
  // A cell without seeds keeps every start of the scenario.
  const CellResult unseeded = bounded.solve(params, {});
  EXPECT_EQ(unseeded.starts, 4);
  EXPECT_TRUE(bit_identical(unseeded, cold));
}

TEST(PlannerCells, BadInputIsAClearError) {
  const auto sc = test::load_example("catch.yaml");
  CellSolver solver(sc, SolverConfig{});
  EXPECT_THROW(solver.solve({0.0}, {}), std::invalid_argument);  // 3 axes
  EXPECT_THROW(solver.solve(sc->cell_params(0), {Seed{0.5, {1.0, 2.0}}}), std::invalid_argument);
  SolverConfig gpu;
  gpu.backend = collision::Backend::kCuda;
  if (!collision::cuda_available()) {
    EXPECT_THROW(CellSolver(sc, gpu), std::runtime_error);
  }
}

}  // namespace
}  // namespace trajlut::planner
