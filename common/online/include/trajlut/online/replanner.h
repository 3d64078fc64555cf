#pragma once
// Re-planning at the query point, warm-started from the table: the online phase's answer.
//
//   auto table = trajlut::lookup::OnlineTable::open("capture.sqlite");   // once
//   trajlut::online::Replanner replanner(table);                         // once per thread
//   trajlut::online::Budget budget;
//   budget.deadline_s = 0.05;
//   const trajlut::online::Answer a = replanner.replan(params, budget);
//   // a.result.status, .T, .coefficients; a.start: which start produced it
//
// Starts, in order, each corrected by the planner's SLSQP, until one converges or the
// budget ends: the multilinear interpolation of the enclosing grid box's converged corners
// (OnlineTable::interpolated_start), the nearest converged cell's solution, then the
// planner's cold heuristic guesses.  The answer is the first converged start's, or, if
// none converged, the start of smallest constraint violation (status infeasible).
//
// One Replanner per thread: it owns a planner::CellSolver (created here, once), which is
// not thread-safe; the table it reads may be shared by any number of Replanners.
#include <memory>
#include <vector>

#include "trajlut/common/cell_result.h"
#include "trajlut/common/scenario.h"
#include "trajlut/planner/cell_solver.h"
#include "trajlut/store/online_table.h"

namespace trajlut::online {

struct Budget {
  double deadline_s = 0;    // wall time from the call [s]; 0: none
  int max_evaluations = 0;  // per start; 0: the scenario's solver.max_evaluations
  int cold_starts = -1;     // heuristic guesses after the warm starts; -1: solver.starts
  lookup::InterpolationLimits interpolation;  // when the interpolated start is skipped
};

struct Answer {
  CellResult result;        // kFailed with reason "deadline" when no start could run
  lookup::StartKind start = lookup::StartKind::kCold;  // the start result came from
  int starts_run = 0;       // starts that ran, warm and cold
  bool deadline_reached = false;  // the deadline ended the search (result: the best so far)
};

class Replanner {
 public:
  // The scenario comes from the table (the YAML and files as submitted).  Throws
  // ScenarioError for a scenario this build cannot read, std::runtime_error when the
  // collision backend cannot be created.
  explicit Replanner(std::shared_ptr<const lookup::OnlineTable> table,
                     const planner::SolverConfig& config = {});
  ~Replanner();
  Replanner(const Replanner&) = delete;
  Replanner& operator=(const Replanner&) = delete;

  const lookup::OnlineTable& table() const { return *table_; }
  const std::shared_ptr<const Scenario>& scenario() const { return scenario_; }

  // params: one value per axis, in axis order.  Throws lookup::LookupError kBadInput for a
  // wrong count or a non-finite value.
  Answer replan(const std::vector<double>& params, const Budget& budget = {});

 private:
  std::shared_ptr<const lookup::OnlineTable> table_;
  std::shared_ptr<const Scenario> scenario_;
  std::unique_ptr<planner::CellSolver> solver_;
  // The warm starts, one per solve() call; their storage is reused across calls.
  std::vector<Seed> interpolated_, nearest_;
};

}  // namespace trajlut::online
