#include "trajlut/planner/cell_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>

#include "trajlut/planner/initial_guess.h"
#include "trajlut/planner/preconditioned_problem.h"
#include "trajlut/planner/slsqp.h"
#include "trajlut/planner/trajectory_problem.h"

namespace trajlut::planner {
namespace {

using Clock = std::chrono::steady_clock;

// The worst violated row, for the infeasible reason.  Rows of different
// families have different units (collision rows in m, joint velocity rows in
// s, terminal rows in m, sin(rad) or m/s), so no raw excess is compared
// across families: a violated collision row ranks first (a colliding
// trajectory is unusable whatever else holds), then the row of largest
// excess relative to its tolerance.  The other violated families follow by name.
std::string worst_violation(const TrajectoryProblem& problem, const Evaluation& e) {
  struct Worst {
    double rank = 0;
    std::string text;
  };
  std::map<std::string, Worst> by_family;
  auto consider = [&by_family](const std::string& name, double value, double excess, double tol) {
    if (!(excess > 0)) return;
    const std::string family = name.rfind("collision", 0) == 0  ? "collision"
                               : name.rfind("velocity", 0) == 0 ? "joint velocity"
                                                                : name.substr(0, name.find(' ', 9));
    const double rank = (family == "collision" ? 1e300 : 0) + excess / std::max(tol, 1e-12);
    Worst& w = by_family[family];
    if (rank > w.rank) w = {rank, name + " = " + std::to_string(value)};
  };
  for (int r = 0; r < problem.n_ineq(); ++r)
    consider(problem.ineq_name(r), e.ineq[r], e.ineq[r] - problem.ineq_tolerance()[r], problem.ineq_tolerance()[r]);
  for (int r = 0; r < problem.n_eq(); ++r)
    consider(problem.eq_name(r), e.eq[r], std::abs(e.eq[r]) - problem.eq_tolerance()[r], problem.eq_tolerance()[r]);
  if (by_family.empty()) return "bounds";
  const auto worst = std::max_element(by_family.begin(), by_family.end(),
                                      [](const auto& a, const auto& b) { return a.second.rank < b.second.rank; });
  std::string text = worst->second.text;
  std::string others;
  for (const auto& [family, w] : by_family)
    if (family != worst->first) others += (others.empty() ? "" : ", ") + family;
  if (!others.empty()) text += " (also violated: " + others + ")";
  return text;
}

// The start that solve() keeps: the feasible run of lowest cost; without any,
// the run of smallest violation (reported infeasible).
struct BestRun {
  std::vector<double> x;  // empty: no start ran to an answer
  bool feasible = false;
  double cost = std::numeric_limits<double>::infinity();
  double violation = std::numeric_limits<double>::infinity();
  std::string reason;
  int n_errors = 0;  // starts that failed in NLopt
  std::string last_error;
};

}  // namespace

SlsqpSettings slsqp_settings(const Scenario& scenario) {
  SlsqpSettings settings;
  settings.max_evaluations = scenario.solver.max_evaluations;
  settings.ftol_rel = scenario.solver.ftol_rel;
  settings.xtol_rel = scenario.solver.xtol_rel;
  return settings;
}

struct CellSolver::Impl {
  std::shared_ptr<const Scenario> scenario;
  SolverConfig config;
  ScenarioCollision collision;
  std::unique_ptr<collision::BatchEvaluator> evaluator;
  std::unique_ptr<TrajectoryProblem> problem;
  std::unique_ptr<PreconditionedProblem> preconditioned;  // when config.precondition
  Evaluation eval;

  // The steps of solve(), in its order.
  int max_starts(bool seeded) const;
  void add_seed_starts(const std::vector<Seed>& seeds, int max_starts, std::vector<std::vector<double>>& starts,
                       CellResult& result);
  BestRun run_starts(const std::vector<std::vector<double>>& starts, size_t n_seeds, CellResult& result);
  void write_solution(const BestRun& best, CellResult& result);
};

CellSolver::CellSolver(std::shared_ptr<const Scenario> scenario, const SolverConfig& config)
    : CellSolver(std::move(scenario), config, ProblemOptions{}) {}

CellSolver::CellSolver(std::shared_ptr<const Scenario> scenario, const SolverConfig& config,
                       const ProblemOptions& options)
    : impl_(std::make_unique<Impl>()) {
  if (!scenario) throw std::invalid_argument("CellSolver: null scenario");
  impl_->scenario = std::move(scenario);
  impl_->config = config;
  impl_->collision = impl_->scenario->collision();
  impl_->evaluator = collision::make_evaluator(impl_->collision.model, config.backend, config.precision);
  impl_->problem = std::make_unique<TrajectoryProblem>(*impl_->scenario, impl_->collision,
                                                       *impl_->evaluator, options);
  if (config.precondition) impl_->preconditioned = std::make_unique<PreconditionedProblem>(*impl_->problem);
  impl_->eval = impl_->problem->make_evaluation();
}

CellSolver::~CellSolver() = default;

TrajectoryProblem& CellSolver::problem() { return *impl_->problem; }
const ScenarioCollision& CellSolver::collision_model() const { return impl_->collision; }

int CellSolver::Impl::max_starts(bool seeded) const {
  const int scenario_starts = config.max_starts > 0 ? config.max_starts : scenario->solver.starts;
  return seeded && config.max_seeded_starts > 0 ? std::min(scenario_starts, config.max_seeded_starts)
                                                : scenario_starts;
}

void CellSolver::Impl::add_seed_starts(const std::vector<Seed>& seeds, int max_starts,
                                       std::vector<std::vector<double>>& starts, CellResult& result) {
  // Best seed first, judged at this cell: every seed is evaluated once
  // (no gradient) and they run in order of raw constraint violation,
  // then cost.  All axis neighbours are one grid step away, so distance
  // cannot rank them; the seed that already nearly satisfies this cell's
  // terminal and collision rows is the one that converges in the fewest
  // iterations.  Ties keep the caller's order.
  struct Ranked {
    double violation, cost;
    size_t index;
    std::vector<double> x;
  };
  const int n_z = problem->n_joints() * problem->n_ctrl();
  std::vector<Ranked> ranked;
  const auto& lb = problem->lower_bounds();
  const auto& ub = problem->upper_bounds();
  for (size_t i = 0; i < seeds.size(); ++i) {
    const Seed& s = seeds[i];
    if (static_cast<int>(s.coefficients.size()) != n_z) {
      throw std::invalid_argument("CellSolver::solve: seed has " + std::to_string(s.coefficients.size()) +
                                  " coefficients, expected " + std::to_string(n_z));
    }
    std::vector<double> x = s.coefficients;
    x.push_back(s.T);
    for (size_t k = 0; k < x.size(); ++k) x[k] = std::clamp(x[k], lb[k], ub[k]);  // as run_slsqp does
    problem->evaluate(x.data(), false, eval);
    ++result.evaluations;
    const double v = max_violation(*problem, x, eval);
    // A non-finite row or cost ranks last (NaN would break the ordering).
    const double inf = std::numeric_limits<double>::infinity();
    ranked.push_back({std::isfinite(v) ? v : inf, std::isfinite(eval.cost) ? eval.cost : inf, i, std::move(x)});
  }
  std::stable_sort(ranked.begin(), ranked.end(), [](const Ranked& a, const Ranked& b) {
    return a.violation != b.violation ? a.violation < b.violation : a.cost < b.cost;
  });
  // One start of the budget stays heuristic (when the budget has more
  // than one): a cell whose seeds all fail (an infeasible region, a
  // neighbour in another basin) still gets a cold guess, as a cell
  // without neighbours would.
  const size_t max_seeds = static_cast<size_t>(std::max(1, max_starts - 1));
  for (size_t i = 0; i < ranked.size() && i < max_seeds; ++i) starts.push_back(std::move(ranked[i].x));
}

BestRun CellSolver::Impl::run_starts(const std::vector<std::vector<double>>& starts, size_t n_seeds,
                                     CellResult& result) {
  const Scenario& sc = *scenario;
  SlsqpSettings settings = slsqp_settings(sc);
  settings.gradient_every_evaluation = config.gradient_every_evaluation;
  // Ties keep the earlier start.
  BestRun best;
  size_t n_run = 0;
  bool seed_converged = false;
  for (size_t s = 0; s < starts.size(); ++s) {
    if (seed_converged && config.stop_at_converged_seed) break;
    ++n_run;
    SlsqpRun run;
    if (preconditioned) {
      run = run_slsqp(*preconditioned, preconditioned->to_y(starts[s]), settings);
      run.x = preconditioned->to_x_within_bounds(run.x);
    } else {
      run = run_slsqp(*problem, starts[s], settings);
    }
    result.evaluations += run.evaluations;
    result.iterations += run.iterations;
    if (run.solver_error) {
      ++best.n_errors;
      best.last_error = run.reason;
      continue;
    }
    problem->evaluate(run.x.data(), false, eval);
    const Tolerances& tol = sc.tolerances;
    // Slack grasp tolerances end on |e| = tol, accepted by their rows to 1e-6 of |e|^2 / tol^2.
    const double accept = sc.grasp.slack ? 1 + 1e-6 : 1;
    const bool feasible = is_feasible(*problem, run.x, eval) && std::isfinite(eval.cost) &&
                          problem->terminal_position_error() <= tol.position * accept &&
                          problem->terminal_angle_error() <= tol.orientation * accept &&
                          problem->terminal_velocity_error() <= tol.velocity * accept;
    const double violation = max_violation(*problem, run.x, eval);
    const bool better = feasible ? (!best.feasible || eval.cost < best.cost)
                                 : (!best.feasible && violation < best.violation);
    if (better) {
      best.x = run.x;
      best.feasible = feasible;
      best.cost = eval.cost;
      best.violation = violation;
      best.reason = feasible ? run.reason : run.reason + "; worst: " + worst_violation(*problem, eval);
      result.best_start = static_cast<int>(s);
    }
    if (feasible && s < n_seeds) seed_converged = true;
  }
  result.starts = static_cast<int>(n_run);
  return best;
}

void CellSolver::Impl::write_solution(const BestRun& best, CellResult& result) {
  TrajectoryProblem& pr = *problem;
  pr.evaluate(best.x.data(), false, eval);
  result.status = best.feasible ? CellStatus::kConverged : CellStatus::kInfeasible;
  result.reason = best.reason;
  if (best.n_errors > 0) result.reason += "; " + std::to_string(best.n_errors) + " start(s) failed in NLopt";
  result.cost = eval.cost;
  result.max_violation = std::max(0.0, max_violation(pr, best.x, eval));
  result.T = best.x.back();
  result.coefficients.assign(best.x.begin(), best.x.end() - 1);
  result.t_via.resize(pr.n_via());
  result.q_via.resize(static_cast<size_t>(pr.n_via()) * pr.n_joints());
  const bool free_base = scenario->robot.base_type() == BaseType::kFreeFloating;
  if (free_base) result.base_pose_via.resize(static_cast<size_t>(pr.n_via()) * 7);
  for (int k = 0; k < pr.n_via(); ++k) {
    result.t_via[k] = pr.s_via()[k] * result.T;
    for (int j = 0; j < pr.n_joints(); ++j) {
      result.q_via[static_cast<size_t>(k) * pr.n_joints() + j] = pr.q_via()[k][j];
    }
    if (free_base) {
      const BasePose& b = pr.base_via()[k];
      double* o = &result.base_pose_via[static_cast<size_t>(k) * 7];
      o[0] = b.p_W.x();
      o[1] = b.p_W.y();
      o[2] = b.p_W.z();
      o[3] = b.q_WBase.w();
      o[4] = b.q_WBase.x();
      o[5] = b.q_WBase.y();
      o[6] = b.q_WBase.z();
    }
  }
  result.min_signed_distance = pr.min_enforced_distance();
}

CellResult CellSolver::solve(const std::vector<double>& cell_params, const std::vector<Seed>& seeds) {
  const Scenario& sc = *impl_->scenario;
  if (cell_params.size() != sc.axes.size()) {
    throw std::invalid_argument("CellSolver::solve: " + std::to_string(cell_params.size()) +
                                " parameters given, the scenario has " + std::to_string(sc.axes.size()) +
                                " axes");
  }
  const auto t_start = Clock::now();
  TrajectoryProblem& problem = *impl_->problem;
  problem.timers().reset();

  CellResult result;
  result.n_joints = problem.n_joints();
  result.n_ctrl = problem.n_ctrl();
  result.n_via = problem.n_via();
  try {
    const TargetTrajectory target(sc.target, sc.motion, sc.target_initial_state(cell_params), sc.T_max);
    problem.set_target(&target);

    // Initial guesses: seeds first (when allowed), then heuristics.
    const bool seeded = impl_->config.use_seeds && !seeds.empty();
    const int max_starts = impl_->max_starts(seeded);
    std::vector<std::vector<double>> starts;
    if (seeded) impl_->add_seed_starts(seeds, max_starts, starts, result);
    const size_t n_seeds = starts.size();
    const int n_heuristic = max_starts - static_cast<int>(n_seeds);
    for (auto& x : heuristic_guesses(sc, target, problem, n_heuristic)) starts.push_back(std::move(x));

    const BestRun best = impl_->run_starts(starts, n_seeds, result);
    if (best.x.empty()) {
      result.status = CellStatus::kFailed;
      result.reason = starts.empty() ? "no initial guess" : "every start failed in NLopt: " + best.last_error;
    } else {
      impl_->write_solution(best, result);
    }
  } catch (const std::invalid_argument&) {
    throw;  // caller's error (parameters, seeds): not a solver result
  } catch (const std::exception& e) {
    result.status = CellStatus::kFailed;
    result.reason = std::string("exception: ") + e.what();
  }
  problem.set_target(nullptr);
  const ProblemTimers& tm = problem.timers();
  result.time.wall_s = std::chrono::duration<double>(Clock::now() - t_start).count();
  result.time.collision_s = tm.collision_s;
  result.time.gpu_wait_s = tm.gpu_wait_s;
  result.time.dynamics_s = tm.dynamics_s;
  result.time.solver_s = std::max(0.0, result.time.wall_s - tm.collision_s - tm.dynamics_s);
  return result;
}

}  // namespace trajlut::planner
