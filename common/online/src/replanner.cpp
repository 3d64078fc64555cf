#include "trajlut/online/replanner.h"

#include <chrono>
#include <limits>

namespace trajlut::online {
namespace {

using Clock = std::chrono::steady_clock;

std::shared_ptr<const Scenario> table_scenario(const lookup::OnlineTable& table) {
  ScenarioSource source;
  source.path = table.job().scenario_name;
  source.yaml = table.job().scenario_yaml;
  source.files = table.job_files();
  return std::make_shared<const Scenario>(parse_scenario(source));
}

// Seeds are exactly the same start when the query sits on a converged grid point.
bool same_start(const Seed& a, const Seed& b) {
  return a.T == b.T && a.coefficients == b.coefficients;
}

}  // namespace

Replanner::Replanner(std::shared_ptr<const lookup::OnlineTable> table,
                     const planner::SolverConfig& config)
    : table_(std::move(table)), scenario_(table_scenario(*table_)) {
  planner::SolverConfig c = config;
  c.use_seeds = true;
  solver_ = std::make_unique<planner::CellSolver>(scenario_, c);
  const std::size_t nz = static_cast<std::size_t>(table_->n_joints()) * table_->n_ctrl();
  for (std::vector<Seed>* seeds : {&interpolated_, &nearest_}) {
    seeds->resize(1);
    seeds->front().coefficients.reserve(nz);
  }
}

Replanner::~Replanner() = default;

Answer Replanner::replan(const std::vector<double>& params, const Budget& budget) {
  const auto t0 = Clock::now();
  planner::SolveLimits limits;
  if (budget.deadline_s > 0) {
    limits.deadline = t0 + std::chrono::duration_cast<Clock::duration>(
                               std::chrono::duration<double>(budget.deadline_s));
  }
  limits.max_evaluations = budget.max_evaluations;

  Answer best;
  best.result.reason = "deadline";
  double best_violation = std::numeric_limits<double>::infinity();
  // Keeps r when it is the first feasible answer, or the least violating so far.
  const auto consider = [&](CellResult r, lookup::StartKind kind) {
    best.starts_run += r.starts;
    if (r.status == CellStatus::kFailed) {
      if (best.result.status == CellStatus::kFailed && r.starts > 0) {
        best.result = std::move(r);
        best.start = kind;
      }
      return false;
    }
    const bool converged = r.status == CellStatus::kConverged;
    if (converged || r.max_violation < best_violation) {
      best_violation = r.max_violation;
      best.result = std::move(r);
      best.start = kind;
    }
    return converged;
  };

  const bool have_interpolated = table_->interpolated_start(params, interpolated_.front(), budget.interpolation);
  const bool have_nearest = table_->nearest_start(params, nearest_.front());
  planner::SolveLimits warm = limits;
  warm.max_starts = 1;
  bool done = false;
  if (have_interpolated) {
    done = consider(solver_->solve(params, interpolated_, warm), lookup::StartKind::kInterpolated);
  }
  if (!done && have_nearest &&
      !(have_interpolated && same_start(interpolated_.front(), nearest_.front()))) {
    done = consider(solver_->solve(params, nearest_, warm), lookup::StartKind::kNearest);
  }
  if (!done && Clock::now() < limits.deadline) {
    planner::SolveLimits cold = limits;
    cold.max_starts = budget.cold_starts;
    consider(solver_->solve(params, {}, cold), lookup::StartKind::kCold);
  }
  best.deadline_reached = Clock::now() >= limits.deadline;
  best.result.time.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  return best;
}

}  // namespace trajlut::online
