// What a stored status promises, on the continuous trajectory: every
// converged (or feasible) cell keeps the safety margin on a grid 10x finer
// than its via points, its min_signed_distance is that grid's minimum, a
// result that dips below the margin between via points is refined or stored
// infeasible, and a run cut off by the evaluation cap is not "converged".
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <regex>

#include "planner_test_util.h"
#include "trajlut/planner/cell_solver.h"
#include "trajlut/planner/trajectory_check.h"

namespace trajlut::planner {
namespace {

// The example's scenario with YAML edits (each a regex replaced once).
std::shared_ptr<const Scenario> edited_example(const std::string& file,
                                               const std::vector<std::pair<std::string, std::string>>& edits) {
  ScenarioSource src = read_scenario_source(test::example_path(file));
  for (const auto& [pattern, replacement] : edits) {
    const std::string before = src.yaml;
    src.yaml = std::regex_replace(before, std::regex(pattern), replacement, std::regex_constants::format_first_only);
    if (src.yaml == before) throw std::runtime_error("edit '" + pattern + "' matched nothing in " + file);
  }
  return std::make_shared<const Scenario>(parse_scenario(src));
}

// The margin's tolerance: the collision rows' NLopt tolerance (1e-6 m).
constexpr double kTol = 1e-6;

struct TableCheck {
  int usable = 0;     // converged or feasible
  int violating = 0;  // of those, below the margin on the fine grid
};

// A table's summary line: what the refinement did and what the re-check costs.
struct TableLog {
  int cells = 0, converged = 0, feasible = 0, refined = 0, reported = 0;
  double solve_s = 0, check_s = 0;
  void add(const CellResult& r, double check_seconds) {
    ++cells;
    converged += r.status == CellStatus::kConverged;
    feasible += r.status == CellStatus::kFeasible;
    refined += r.reason.find("refined") != std::string::npos;
    reported += r.reason.find("between via points") != std::string::npos && r.status == CellStatus::kInfeasible;
    solve_s += r.time.wall_s;
    check_s += check_seconds;
  }
  void print(const std::string& name) const {
    std::printf("%s: %d cells: %d converged, %d feasible, %d refined, %d infeasible between via points; "
                "mean solve %.3f s, mean fine re-check %.2f ms\n",
                name.c_str(), cells, converged, feasible, refined, reported, solve_s / cells, 1e3 * check_s / cells);
  }
};

// Solves the given cells cold and checks every usable result on the 10x grid.
TableCheck check_cells(const std::shared_ptr<const Scenario>& sc, const std::vector<std::int64_t>& cells) {
  CellSolver solver(sc, SolverConfig{});
  TableCheck t;
  TableLog log;
  for (const auto id : cells) {
    const auto params = sc->cell_params(id);
    const CellResult r = solver.solve(params, {});
    if (r.status == CellStatus::kFailed) {
      ADD_FAILURE() << sc->name << " cell " << id << ": " << r.reason;
      continue;
    }
    const auto t0 = std::chrono::steady_clock::now();
    const TrajectoryCheck c = check_trajectory(*sc, params, r, 10);
    log.add(r, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    if (r.status != CellStatus::kConverged && r.status != CellStatus::kFeasible) continue;
    ++t.usable;
    const double d = std::min(c.min_distance_at_via, c.min_distance_between);
    std::printf("%s cell %lld: %s cost %.5g, fine-grid min %.5f m (%s at s %.3f), wall %.3f s\n", sc->name.c_str(),
                static_cast<long long>(id), to_string(r.status), r.cost, d, c.closest_pair.c_str(), c.closest_s,
                r.time.wall_s);
    if (d < sc->safety_margin - kTol) ++t.violating;
    EXPECT_GE(d, sc->safety_margin - kTol) << "cell " << id << ": " << c.closest_pair << " at s " << c.closest_s;
    EXPECT_NEAR(r.min_signed_distance, d, 1e-12) << "cell " << id;
  }
  log.print(sc->name);
  return t;
}

TEST(PlannerTruth, WholeCatchTableHoldsTheMarginBetweenViaPoints) {
  const auto sc = test::load_example("catch.yaml");
  std::vector<std::int64_t> all;
  for (std::int64_t c = 0; c < sc->n_cells(); ++c) all.push_back(c);
  const TableCheck t = check_cells(sc, all);
  EXPECT_GE(t.usable, sc->n_cells() / 2);
  EXPECT_EQ(t.violating, 0);
}

// A capture sub-grid: ry and rz at their centre, rx and the three tumbling
// axes over their three points (81 cells, the scenario's 4 cold starts).
TEST(PlannerTruth, CaptureSubGridHoldsTheMarginBetweenViaPoints) {
  const auto sc = test::load_example("capture.yaml");
  std::vector<std::int64_t> cells;
  for (std::int64_t c = 0; c < sc->n_cells(); ++c) {
    const auto p = sc->cell_params(c);
    if (p[1] == 0 && p[2] == 0) cells.push_back(c);
  }
  ASSERT_EQ(cells.size(), 81u);
  const TableCheck t = check_cells(sc, cells);
  EXPECT_GE(t.usable, 40);
  EXPECT_EQ(t.violating, 0);
}

// The 6-DOF arm on a free-floating base capturing a tumbling box: its whole table.
TEST(PlannerTruth, WholeCaptureBoxTableHoldsTheMarginBetweenViaPoints) {
  const auto sc = test::load_example("capture_box.yaml");
  std::vector<std::int64_t> all;
  for (std::int64_t c = 0; c < sc->n_cells(); ++c) all.push_back(c);
  const TableCheck t = check_cells(sc, all);
  EXPECT_GE(t.usable, 1);
  EXPECT_EQ(t.violating, 0);
}

// capture_box at 12 via points: the forearm's via-point solution passes the
// bus closer than the margin between via points (the fine grid sees it;
// before the refinement such cells were stored converged with the via
// points' clearance).  After solve() each cell either holds the margin on the
// fine grid or says it does not.
TEST(PlannerTruth, ACollisionBetweenViaPointsIsRefinedOrReported) {
  const auto sc = edited_example("capture_box.yaml", {{"via_points: 30", "via_points: 12"}});
  CellSolver solver(sc, SolverConfig{});
  int refined = 0, reported = 0;
  for (std::int64_t id = 0; id < sc->n_cells(); ++id) {
    const auto params = sc->cell_params(id);
    const CellResult r = solver.solve(params, {});
    ASSERT_NE(r.status, CellStatus::kFailed) << "cell " << id << ": " << r.reason;
    const TrajectoryCheck c = check_trajectory(*sc, params, r, 10);
    const double d = std::min(c.min_distance_at_via, c.min_distance_between);
    EXPECT_NEAR(r.min_signed_distance, d, 1e-12) << "cell " << id;
    if (r.status == CellStatus::kConverged || r.status == CellStatus::kFeasible) {
      EXPECT_GE(d, sc->safety_margin - kTol) << "cell " << id;
      if (r.reason.find("refined") != std::string::npos) ++refined;
    } else if (r.reason.find("between via points") != std::string::npos) {
      ++reported;
      EXPECT_LT(d, sc->safety_margin - kTol) << "cell " << id;
      EXPECT_NE(r.reason.find(" at t = "), std::string::npos) << r.reason;
    }
  }
  std::printf("capture_box at 12 via points: %d cells refined, %d reported infeasible between via points\n", refined,
              reported);
  EXPECT_GE(refined + reported, 1);  // the constructed case does arise
}

// An evaluation cap far below what SLSQP needs: the run stops early, and a
// feasible answer at that point is "feasible", never "converged".
TEST(PlannerTruth, AnEvaluationCapIsNotConverged) {
  const auto sc = edited_example("catch.yaml", {{"max_evaluations: 300", "max_evaluations: 15"}});
  CellSolver solver(sc, SolverConfig{});
  int feasible = 0;
  for (const std::int64_t id : {0, 13, 26}) {
    const CellResult r = solver.solve(sc->cell_params(id), {});
    EXPECT_NE(r.status, CellStatus::kConverged) << "cell " << id << ": " << r.reason;
    if (r.status == CellStatus::kFeasible) {
      ++feasible;
      EXPECT_NE(r.reason.find("MAXEVAL"), std::string::npos) << r.reason;
      EXPECT_GE(r.min_signed_distance, sc->safety_margin - kTol);
    }
  }
  EXPECT_GE(feasible, 1);  // a capped run does reach a feasible point here (the case that was "converged")
}

}  // namespace
}  // namespace trajlut::planner
