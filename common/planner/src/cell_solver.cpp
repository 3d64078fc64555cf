#include "trajlut/planner/cell_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>

#include "trajlut/planner/initial_guess.h"
#include "trajlut/planner/preconditioned_problem.h"
#include "trajlut/planner/slsqp.h"
#include "trajlut/planner/trajectory_check.h"
#include "trajlut/planner/trajectory_problem.h"

namespace trajlut::planner {
namespace {

using Clock = std::chrono::steady_clock;

// The re-check of a kept result samples the trajectory this many times finer
// than its via points (the scenario's margin must hold on the continuous path).
constexpr int kCheckRefine = 10;
// A distance this far below the margin still holds it: the collision rows'
// NLopt tolerance (TrajectoryProblem's ineq_tolerance, 1e-6 m), so a via point
// SLSQP accepts as feasible is accepted by the re-check too.
constexpr double kMarginTolerance = 1e-6;
// Re-solves of a result whose margin fails between via points, each with the
// failing pairs' margins raised by their deficits so far; a result still
// failing after them is stored infeasible.
constexpr int kRefineRounds = 3;
// Extra raise per round beyond a pair's deficit [m]: 0.1 mm, small against
// any margin and large against the 1e-6 m tolerance.
constexpr double kRaiseOvershoot = 1e-4;

std::string short_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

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
  bool stationary = false;  // NLopt stopped at a stationary point (not a cap)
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
  // SLSQP's settings for the solve() under way (the scenario's, within its SolveLimits;
  // run_starts sets max_time_s before each start when there is a deadline).
  SlsqpSettings settings;

  // The steps of solve(), in its order.
  int max_starts(bool seeded, const SolveLimits& limits) const;
  void add_seed_starts(const std::vector<Seed>& seeds, size_t max_seeds, std::vector<std::vector<double>>& starts,
                       CellResult& result);
  BestRun run_starts(const std::vector<std::vector<double>>& starts, size_t n_seeds, bool stop_at_converged_seed,
                     const SolveLimits& limits,
                     CellResult& result);
  void write_solution(const BestRun& best, CellResult& result);
  void hold_margin_between_via_points(const std::vector<double>& cell_params, BestRun best, CellResult& result);

  // One SLSQP run from x0 with `settings` (in the problem's current margins) and its judgement.
  SlsqpRun run_one(const std::vector<double>& x0, CellResult& result);
  bool judge(const SlsqpRun& run, double& violation);  // feasible?; evaluates run.x into eval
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

int CellSolver::Impl::max_starts(bool seeded, const SolveLimits& limits) const {
  const int configured = limits.max_starts > 0 ? limits.max_starts : config.max_starts;
  const int scenario_starts = configured > 0 ? configured : scenario->solver.starts;
  return seeded && config.max_seeded_starts > 0 ? std::min(scenario_starts, config.max_seeded_starts)
                                                : scenario_starts;
}

void CellSolver::Impl::add_seed_starts(const std::vector<Seed>& seeds, size_t max_seeds,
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
  for (size_t i = 0; i < ranked.size() && i < max_seeds; ++i) starts.push_back(std::move(ranked[i].x));
}

SlsqpRun CellSolver::Impl::run_one(const std::vector<double>& x0, CellResult& result) {
  SlsqpRun run;
  if (preconditioned) {
    run = run_slsqp(*preconditioned, preconditioned->to_y(x0), settings);
    run.x = preconditioned->to_x_within_bounds(run.x);
  } else {
    run = run_slsqp(*problem, x0, settings);
  }
  result.evaluations += run.evaluations;
  result.iterations += run.iterations;
  return run;
}

bool CellSolver::Impl::judge(const SlsqpRun& run, double& violation) {
  problem->evaluate(run.x.data(), false, eval);
  const Tolerances& tol = scenario->tolerances;
  violation = max_violation(*problem, run.x, eval);
  // Slack grasp tolerances end on |e| = tol, accepted by their rows to 1e-6 of |e|^2 / tol^2.
  const double accept = scenario->grasp.slack ? 1 + 1e-6 : 1;
  return is_feasible(*problem, run.x, eval) && std::isfinite(eval.cost) &&
         problem->terminal_position_error() <= tol.position * accept &&
         problem->terminal_angle_error() <= tol.orientation * accept &&
         problem->terminal_velocity_error() <= tol.velocity * accept;
}

BestRun CellSolver::Impl::run_starts(const std::vector<std::vector<double>>& starts, size_t n_seeds,
                                     bool stop_at_converged_seed, const SolveLimits& limits,
                                     CellResult& result) {
  settings = slsqp_settings(*scenario);
  settings.gradient_every_evaluation = config.gradient_every_evaluation;
  if (limits.max_evaluations > 0) settings.max_evaluations = limits.max_evaluations;
  const bool has_deadline = limits.deadline != Clock::time_point::max();
  // Ties keep the earlier start.
  BestRun best;
  size_t n_run = 0;
  bool seed_converged = false;
  for (size_t s = 0; s < starts.size(); ++s) {
    if (seed_converged && stop_at_converged_seed) break;
    if (has_deadline) {
      const double left = std::chrono::duration<double>(limits.deadline - Clock::now()).count();
      if (left <= 0) break;
      settings.max_time_s = left;
    }
    ++n_run;
    const SlsqpRun run = run_one(starts[s], result);
    if (run.solver_error) {
      ++best.n_errors;
      best.last_error = run.reason;
      continue;
    }
    double violation = 0;
    const bool feasible = judge(run, violation);
    const bool better = feasible ? (!best.feasible || eval.cost < best.cost)
                                 : (!best.feasible && violation < best.violation);
    if (better) {
      best.x = run.x;
      best.feasible = feasible;
      best.stationary = stopped_at_stationary_point(run.nlopt_code);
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
  result.status = !best.feasible  ? CellStatus::kInfeasible
                  : best.stationary ? CellStatus::kConverged
                                    : CellStatus::kFeasible;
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

void CellSolver::Impl::hold_margin_between_via_points(const std::vector<double>& cell_params, BestRun best,
                                                      CellResult& result) {
  const double margin = scenario->safety_margin;
  const std::vector<double> zero_raise(collision.model.pairs.size(), 0.0);
  std::vector<double> raise = zero_raise;
  for (int round = 0;; ++round) {
    const TrajectoryCheck check = check_trajectory(*scenario, cell_params, result, kCheckRefine);
    const double d_min = std::min(check.min_distance_at_via, check.min_distance_between);
    result.min_signed_distance = d_min;
    if (result.status == CellStatus::kInfeasible || d_min >= margin - kMarginTolerance) break;
    const std::string failure = check.closest_pair + " at t = " + short_text(check.closest_s * result.T) +
                                " s: " + short_text(d_min) + " m (margin " + short_text(margin) + " m)";
    if (round == kRefineRounds) {
      result.status = CellStatus::kInfeasible;
      result.reason = "margin fails between via points after " + std::to_string(round) +
                      " refinement(s): " + failure;
      break;
    }
    // Raised by the deficit and kRaiseOvershoot more, so a round does not
    // land a hair below the margin again.
    for (size_t p = 0; p < raise.size(); ++p) {
      if (check.pair_min_distance[p] < margin - kMarginTolerance) {
        raise[p] += margin - check.pair_min_distance[p] + kRaiseOvershoot;
      }
    }
    // The raised margins steer the re-solve only: its result is judged by
    // the scenario's own constraints here and by the fine grid next round.
    problem->set_margin_raise(raise);
    const SlsqpRun run = run_one(best.x, result);
    problem->set_margin_raise(zero_raise);
    double violation = 0;
    if (run.solver_error || !judge(run, violation)) {
      result.status = CellStatus::kInfeasible;
      result.reason = "margin fails between via points: " + failure + "; its refinement " +
                      (run.solver_error ? "failed in NLopt: " + run.reason
                                        : "is infeasible: " + run.reason + "; worst: " + worst_violation(*problem, eval));
      break;
    }
    best.x = run.x;
    best.stationary = stopped_at_stationary_point(run.nlopt_code);
    best.reason = run.reason + "; refined " + std::to_string(round + 1) + "x for " + failure;
    write_solution(best, result);
  }
}

CellResult CellSolver::solve(const std::vector<double>& cell_params, const std::vector<Seed>& seeds) {
  return solve(cell_params, seeds, StartPolicy::kConfigured, SolveLimits{});
}

CellResult CellSolver::solve(const std::vector<double>& cell_params, const std::vector<Seed>& seeds,
                             const SolveLimits& limits) {
  return solve(cell_params, seeds, StartPolicy::kConfigured, limits);
}

CellResult CellSolver::solve(const std::vector<double>& cell_params, const std::vector<Seed>& seeds,
                             StartPolicy policy) {
  return solve(cell_params, seeds, policy, SolveLimits{});
}

CellResult CellSolver::solve(const std::vector<double>& cell_params, const std::vector<Seed>& seeds,
                             StartPolicy policy, const SolveLimits& limits) {
  const Scenario& sc = *impl_->scenario;
  if (cell_params.size() != sc.axes.size()) {
    throw std::invalid_argument("CellSolver::solve: " + std::to_string(cell_params.size()) +
                                " parameters given, the scenario has " + std::to_string(sc.axes.size()) +
                                " axes");
  }
  const auto t_start = Clock::now();
  TrajectoryProblem& problem = *impl_->problem;
  problem.timers().reset();
  problem.set_margin_raise(std::vector<double>(impl_->collision.model.pairs.size(), 0.0));  // after a throw

  CellResult result;
  result.n_joints = problem.n_joints();
  result.n_ctrl = problem.n_ctrl();
  result.n_via = problem.n_via();
  try {
    const TargetTrajectory target(sc.target, sc.motion, sc.target_initial_state(cell_params), sc.T_max);
    problem.set_target(&target);

    // Initial guesses: seeds first (when allowed), then heuristics.
    const bool seeded = impl_->config.use_seeds && !seeds.empty();
    std::vector<std::vector<double>> starts;
    int n_heuristic = 0;
    bool stop_at_converged_seed = false;
    if (policy == StartPolicy::kConfigured) {
      const int max_starts = impl_->max_starts(seeded, limits);
      // One start of the budget stays heuristic (when the budget has more
      // than one): a cell whose seeds all fail (an infeasible region, a
      // neighbour in another basin) still gets a cold guess, as a cell
      // without neighbours would.
      if (seeded) impl_->add_seed_starts(seeds, static_cast<size_t>(std::max(1, max_starts - 1)), starts, result);
      n_heuristic = max_starts - static_cast<int>(starts.size());
      stop_at_converged_seed = impl_->config.stop_at_converged_seed;
    } else {
      if (seeded) impl_->add_seed_starts(seeds, seeds.size(), starts, result);
      // kAll: the cold solve's starts, whatever the seeds.
      if (policy == StartPolicy::kAll) n_heuristic = impl_->max_starts(false, limits);
    }
    const size_t n_seeds = starts.size();
    for (auto& x : heuristic_guesses(sc, target, problem, n_heuristic)) starts.push_back(std::move(x));

    const BestRun best = impl_->run_starts(starts, n_seeds, stop_at_converged_seed, limits, result);
    if (best.x.empty()) {
      result.status = CellStatus::kFailed;
      result.reason = starts.empty()        ? "no initial guess"
                      : result.starts == 0  ? "deadline"
                                            : "every start failed in NLopt: " + best.last_error;
    } else {
      impl_->write_solution(best, result);
      impl_->hold_margin_between_via_points(cell_params, best, result);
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
