#pragma once
// Solving one table cell.
//
// CONTRACT between the planner (owner: common/planner) and the worker/CLI.
// The worker creates one CellSolver per solver thread and calls solve() for
// each cell it is handed; the CLI's `trajlut solve` does the same once.
#include <chrono>
#include <memory>
#include <vector>

#include "trajlut/common/cell_result.h"
#include "trajlut/common/scenario.h"
#include "trajlut/gpu_collision/batch.h"
#include "trajlut/planner/slsqp.h"
#include "trajlut/planner/trajectory_problem.h"

namespace trajlut::planner {

struct SolverConfig {
  collision::Backend backend = collision::Backend::kCpu;
  collision::Precision precision = collision::Precision::kDouble;
  bool use_seeds = true;     // false: cold starts only (the thesis's serial baseline)
  int max_starts = -1;       // -1: the scenario's setting
  // Starts of a cell that has seeds (seeds and heuristics together), when
  // fewer than max_starts: at most max(1, this - 1) seeds, then heuristics
  // (1: the best seed alone).  -1: max_starts.
  int max_seeded_starts = -1;
  // Warm starts: once a seed converges, the remaining starts (further seeds,
  // heuristics) are skipped (a solved neighbour is the thesis's warm start;
  // the heuristics exist for cells without one).  Cold starts always run
  // all.  false: every start runs.
  bool stop_at_converged_seed = true;
  // Gradients at every evaluation (SlsqpSettings::gradient_every_evaluation):
  // the same iterates, fewer evaluations.
  bool gradient_every_evaluation = true;
  // SLSQP runs in the preconditioned variables of PreconditionedProblem (its
  // first Hessian estimate shaped like the cost's); false: in x itself.
  bool precondition = true;
};

// Limits of one solve() call, for the online phase's re-plan within a deadline.
struct SolveLimits {
  // No start begins after it, and a running start stops at it (NLopt's maxtime) and keeps
  // its last iterate, which is judged like any other.
  std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max();
  int max_evaluations = 0;  // per start; 0: the scenario's solver.max_evaluations
  int max_starts = -1;      // -1: SolverConfig::max_starts
};

// Which starts solve() runs.
enum class StartPolicy {
  // SolverConfig's budget: max_starts in all, seeds first (capped by
  // max_seeded_starts), stopping at the first converged seed when
  // stop_at_converged_seed (the single-pass table).
  kConfigured,
  // Every seed and all the scenario's heuristic starts (SolverConfig::max_starts
  // of them), each run to completion: the cell is never worse than its cold
  // solve, nor than any seed's (a cell of a neighbour-consistent table).
  kAll,
  // The seeds alone, each run to completion (a refinement from one
  // neighbour's solution).
  kSeedsOnly,
};

// SLSQP's settings from the scenario's solver block: what CellSolver runs every start with
// (before SolverConfig::gradient_every_evaluation).
SlsqpSettings slsqp_settings(const Scenario& scenario);

class CellSolver {
 public:
  // Throws std::runtime_error (clear message) if the backend cannot be created.
  CellSolver(std::shared_ptr<const Scenario> scenario, const SolverConfig& config);
  // The same with explicit problem options (collision layout, soft-min
  // sharpness, base integration steps), for tests and benchmarks.
  CellSolver(std::shared_ptr<const Scenario> scenario, const SolverConfig& config,
             const ProblemOptions& options);
  ~CellSolver();
  CellSolver(const CellSolver&) = delete;
  CellSolver& operator=(const CellSolver&) = delete;

  // cell_params: one value per scenario axis, in axis order.
  // Never throws for a solver failure: that is a CellResult with kFailed and a reason.
  // Throws std::invalid_argument for a wrong number of parameters.
  //
  // Starts: the seeds (when config.use_seeds), then heuristic guesses, max_starts
  // in all; each runs to completion and the feasible one of lowest cost is
  // kept (ties: the earlier start).  Seeds are ranked at this cell first (one
  // evaluation each: smallest constraint violation, then lowest cost) and at
  // most max_starts - 1 of them run (at least one when max_starts is 1), so a
  // cell whose seeds all fail still gets a heuristic guess.  With
  // stop_at_converged_seed, the starts after the first converged seed are
  // skipped.  CellResult.starts counts the starts run; iterations /
  // evaluations are summed over them (evaluations include the ranking's and
  // the refinement's).
  //
  // The kept result is re-checked on a grid 10x finer than the via points
  // (check_trajectory); where the margin fails between via points it is
  // solved again from itself with the failing pairs' margins raised, at most
  // 3 rounds, and stored infeasible if it still fails (docs/planner.md).
  // min_signed_distance is the fine grid's minimum.  A feasible run that
  // NLopt stopped before a stationary point is kFeasible, not kConverged.
  CellResult solve(const std::vector<double>& cell_params, const std::vector<Seed>& seeds);
  // The same within limits.  A deadline that passes before any start has run gives
  // kFailed with reason "deadline".
  CellResult solve(const std::vector<double>& cell_params, const std::vector<Seed>& seeds,
                   const SolveLimits& limits);
  // `policy` chooses the starts (StartPolicy); kConfigured is the above.
  CellResult solve(const std::vector<double>& cell_params, const std::vector<Seed>& seeds,
                   StartPolicy policy);
  CellResult solve(const std::vector<double>& cell_params, const std::vector<Seed>& seeds,
                   StartPolicy policy, const SolveLimits& limits);

  // The problem and collision model behind solve() (for tests and benches).
  TrajectoryProblem& problem();
  const ScenarioCollision& collision_model() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace trajlut::planner
