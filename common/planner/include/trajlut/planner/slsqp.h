#pragma once
// NLopt LD_SLSQP on a SmoothProblem.
//
// NLopt asks for f, g and h in separate callbacks at the same x; the problem
// is evaluated once per distinct x (cached, keyed by the exact bits of x) so
// one collision batch serves all three.  Nothing allocates inside the
// callbacks, and no exception crosses NLopt's C boundary: the callback
// stores it, calls force_stop, and run_slsqp rethrows after optimize().
#include <string>
#include <vector>

#include "trajlut/planner/smooth_problem.h"

namespace trajlut::planner {

struct SlsqpSettings {
  int max_evaluations = 200;
  double ftol_rel = 1e-8;
  double xtol_rel = 1e-8;
  double max_time_s = 0;  // 0: no limit
  // NLopt's SLSQP evaluates a line-search trial point without gradients and,
  // once it accepts the point, asks for the same point again with them.  With
  // this set, every evaluation computes the gradients too, so the second ask is
  // a cache hit: one evaluation per accepted point instead of two, at the price
  // of gradients wasted on rejected trial points.  The iterates are the same
  // bits either way (the values do not depend on whether gradients were
  // computed).  Faster per cell on both examples (docs/decisions.md);
  // false: gradients only when asked.
  bool gradient_every_evaluation = true;
};

struct SlsqpRun {
  std::vector<double> x;     // final point
  int nlopt_code = 0;        // nlopt::result
  std::string reason;        // text of the code (or of NLopt's exception)
  bool solver_error = false; // NLopt failed (bad input, roundoff-limited, ...), not just "stopped"
  int evaluations = 0;       // distinct points evaluated
  int iterations = 0;        // distinct points NLopt asked gradients for (SLSQP's iterations)
  int gradient_evaluations = 0;  // evaluations that computed gradients
  double callback_s = 0;     // time inside the problem's evaluate()
};

// Whether NLopt's return code says the run ended at a stationary point (success,
// ftol or xtol reached) rather than being cut short (evaluation or time cap,
// forced stop, no progress in the line search, an error).
bool stopped_at_stationary_point(int nlopt_code);

// Runs SLSQP from x0 (clipped into the bounds).  Exceptions thrown by the
// problem are rethrown here.
SlsqpRun run_slsqp(SmoothProblem& problem, const std::vector<double>& x0,
                   const SlsqpSettings& settings);

}  // namespace trajlut::planner
