#include "trajlut/planner/slsqp.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <exception>
#include <nlopt.hpp>

namespace trajlut::planner {
namespace {

const char* result_text(nlopt::result r) {
  switch (r) {
    case nlopt::FAILURE: return "NLOPT_FAILURE";
    case nlopt::INVALID_ARGS: return "NLOPT_INVALID_ARGS";
    case nlopt::OUT_OF_MEMORY: return "NLOPT_OUT_OF_MEMORY";
    case nlopt::ROUNDOFF_LIMITED: return "NLOPT_ROUNDOFF_LIMITED";
    case nlopt::FORCED_STOP: return "NLOPT_FORCED_STOP";
    case nlopt::SUCCESS: return "NLOPT_SUCCESS";
    case nlopt::STOPVAL_REACHED: return "NLOPT_STOPVAL_REACHED";
    case nlopt::FTOL_REACHED: return "NLOPT_FTOL_REACHED";
    case nlopt::XTOL_REACHED: return "NLOPT_XTOL_REACHED";
    case nlopt::MAXEVAL_REACHED: return "NLOPT_MAXEVAL_REACHED";
    case nlopt::MAXTIME_REACHED: return "NLOPT_MAXTIME_REACHED";
    default: return "NLOPT_UNKNOWN";
  }
}

// Callback state: the cache of the last evaluated point.
struct Context {
  SmoothProblem* problem;
  nlopt::opt* opt;
  bool gradient_every_evaluation;
  Evaluation eval;
  std::vector<double> x_cached;
  bool have_value = false;
  bool have_gradient = false;
  bool counted_iteration = false;  // NLopt asked for the cached point's gradients
  int evaluations = 0;
  int iterations = 0;
  int gradient_evaluations = 0;
  double callback_s = 0;
  std::exception_ptr error;

  // Makes eval hold the values (and gradients if asked) at x.
  bool ensure(const double* x, bool with_gradient) {
    const size_t n = x_cached.size();
    const bool same = have_value && std::memcmp(x, x_cached.data(), n * sizeof(double)) == 0;
    if (!same) counted_iteration = false;
    if (with_gradient && !counted_iteration) {
      ++iterations;
      counted_iteration = true;
    }
    if (same && (!with_gradient || have_gradient)) return true;
    if (error) return false;
    const bool compute_gradient = with_gradient || gradient_every_evaluation;
    try {
      const auto t0 = std::chrono::steady_clock::now();
      problem->evaluate(x, compute_gradient, eval);
      callback_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::memcpy(x_cached.data(), x, n * sizeof(double));
      have_value = true;
      have_gradient = compute_gradient;
      if (!same) ++evaluations;
      if (compute_gradient) ++gradient_evaluations;
      return true;
    } catch (...) {
      error = std::current_exception();
      have_value = false;
      opt->force_stop();
      return false;
    }
  }
};

double objective(unsigned n, const double* x, double* grad, void* data) {
  auto* c = static_cast<Context*>(data);
  if (!c->ensure(x, grad != nullptr)) return 0.0;
  if (grad) std::copy(c->eval.cost_grad.begin(), c->eval.cost_grad.begin() + n, grad);
  return c->eval.cost;
}

void inequalities(unsigned m, double* result, unsigned n, const double* x, double* grad, void* data) {
  auto* c = static_cast<Context*>(data);
  if (!c->ensure(x, grad != nullptr)) {
    std::fill(result, result + m, 0.0);
    return;
  }
  std::copy(c->eval.ineq.begin(), c->eval.ineq.begin() + m, result);
  if (grad) std::copy(c->eval.ineq_jac.begin(), c->eval.ineq_jac.begin() + size_t(m) * n, grad);
}

void equalities(unsigned m, double* result, unsigned n, const double* x, double* grad, void* data) {
  auto* c = static_cast<Context*>(data);
  if (!c->ensure(x, grad != nullptr)) {
    std::fill(result, result + m, 0.0);
    return;
  }
  std::copy(c->eval.eq.begin(), c->eval.eq.begin() + m, result);
  if (grad) std::copy(c->eval.eq_jac.begin(), c->eval.eq_jac.begin() + size_t(m) * n, grad);
}

}  // namespace

bool stopped_at_stationary_point(int nlopt_code) {
  return nlopt_code == nlopt::SUCCESS || nlopt_code == nlopt::FTOL_REACHED || nlopt_code == nlopt::XTOL_REACHED;
}

SlsqpRun run_slsqp(SmoothProblem& problem, const std::vector<double>& x0,
                   const SlsqpSettings& settings) {
  const int n = problem.n_x();
  if (static_cast<int>(x0.size()) != n) {
    throw std::invalid_argument("run_slsqp: x0 has " + std::to_string(x0.size()) +
                                " entries, the problem has " + std::to_string(n));
  }
  nlopt::opt opt(nlopt::LD_SLSQP, n);
  Context ctx{&problem, &opt, settings.gradient_every_evaluation, problem.make_evaluation(), std::vector<double>(n),
              false, false, false, 0, 0, 0, 0.0, nullptr};
  opt.set_lower_bounds(problem.lower_bounds());
  opt.set_upper_bounds(problem.upper_bounds());
  opt.set_min_objective(objective, &ctx);
  if (problem.n_ineq() > 0) opt.add_inequality_mconstraint(inequalities, &ctx, problem.ineq_tolerance());
  if (problem.n_eq() > 0) opt.add_equality_mconstraint(equalities, &ctx, problem.eq_tolerance());
  opt.set_maxeval(settings.max_evaluations);
  opt.set_ftol_rel(settings.ftol_rel);
  opt.set_xtol_rel(settings.xtol_rel);
  if (settings.max_time_s > 0) opt.set_maxtime(settings.max_time_s);

  SlsqpRun run;
  run.x = x0;
  const auto& lb = problem.lower_bounds();
  const auto& ub = problem.upper_bounds();
  for (int i = 0; i < n; ++i) run.x[i] = std::clamp(run.x[i], lb[i], ub[i]);
  double f = 0.0;
  try {
    const nlopt::result r = opt.optimize(run.x, f);
    run.nlopt_code = r;
    run.reason = result_text(r);
  } catch (const nlopt::forced_stop&) {
    run.nlopt_code = nlopt::FORCED_STOP;
    run.reason = result_text(nlopt::FORCED_STOP);
  } catch (const nlopt::roundoff_limited&) {
    // SLSQP reports "more than 3 line-search steps without progress" this way;
    // x still holds the last iterate, which the caller re-checks.
    run.nlopt_code = nlopt::ROUNDOFF_LIMITED;
    run.reason = result_text(nlopt::ROUNDOFF_LIMITED);
  } catch (const std::exception& e) {
    run.nlopt_code = nlopt::FAILURE;
    run.reason = std::string("NLopt error: ") + e.what();
    run.solver_error = true;
  }
  if (ctx.error) std::rethrow_exception(ctx.error);
  run.evaluations = ctx.evaluations;
  run.iterations = ctx.iterations;
  run.gradient_evaluations = ctx.gradient_evaluations;
  run.callback_s = ctx.callback_s;
  return run;
}

}  // namespace trajlut::planner
