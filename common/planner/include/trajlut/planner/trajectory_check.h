#pragma once
// Independent re-check of a solved cell on a finer via-point grid.
//
// Rebuilds the trajectory from (T, coefficients) with its own spline
// evaluation, integrates the base on the fine grid (one RK4 step per fine
// interval), evaluates every pair of the collision matrix at every fine point
// with a fresh CPU batch evaluator, and measures joint limits and the
// terminal errors directly.  It shares the model library with the planner
// (FK, base twist, target motion, signed distance) but none of the planner's
// problem code, so a wrong gradient, row layout or exemption in the planner
// shows up here.
#include <string>
#include <vector>

#include "trajlut/common/cell_result.h"
#include "trajlut/common/scenario.h"

namespace trajlut::planner {

struct TrajectoryCheck {
  int n_points = 0;                  // fine grid size
  double min_distance_at_via = 0;    // over enforced pairs at the planner's via points [m]
  double min_distance_between = 0;   // over enforced pairs at fine points between via points [m]
  std::vector<double> pair_min_distance;  // per collision pair, over its enforced fine points
                                          // (via points included; +inf where never enforced) [m]
  std::string closest_pair;          // names of the pair at the overall minimum
  double closest_s = 0;              // its normalized time
  double position_limit_excess = 0;  // max(0, q - upper, lower - q) over the fine grid [rad | m]
  double velocity_limit_excess = 0;  // max(0, |qdot| - vmax) over the fine grid [rad/s | m/s]
  double terminal_position_error = 0;  // [m]
  double terminal_angle_error = 0;     // [rad]
  double terminal_velocity_error = 0;  // [m/s]
  double max_q_difference = 0;       // |q - CellResult.q_via| at the via points [rad | m]
};

// refine: fine points per via interval (10: "ten times finer").
TrajectoryCheck check_trajectory(const Scenario& scenario, const std::vector<double>& cell_params,
                                 const CellResult& result, int refine = 10);

}  // namespace trajlut::planner
