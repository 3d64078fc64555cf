#include "trajlut/planner/result_io.h"

#include <cstdio>
#include <sstream>

#include "trajlut/common/json.h"

namespace trajlut::planner {
namespace {

std::string short_num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}
}  // namespace

std::string cell_result_json(const Scenario& sc, const std::vector<double>& params, const CellResult& r,
                             const TrajectoryCheck* check) {
  Json cell_params = Json::object();
  for (size_t i = 0; i < sc.axes.size() && i < params.size(); ++i) cell_params[sc.axes[i].name] = params[i];
  Json o;
  o["scenario"] = sc.name;
  o["params"] = std::move(cell_params);
  o["status"] = to_string(r.status);
  o["reason"] = r.reason;
  o["cost"] = r.cost;
  o["max_violation"] = r.max_violation;
  o["T"] = r.T;
  o["n_joints"] = r.n_joints;
  o["n_ctrl"] = r.n_ctrl;
  o["coefficients"] = r.coefficients;
  o["n_via"] = r.n_via;
  o["t_via"] = r.t_via;
  o["q_via"] = r.q_via;
  o["base_pose_via"] = r.base_pose_via;
  o["min_signed_distance"] = r.min_signed_distance;
  o["iterations"] = r.iterations;
  o["evaluations"] = r.evaluations;
  o["starts"] = r.starts;
  o["best_start"] = r.best_start;
  Json& time = o["time"];
  time["wall_s"] = r.time.wall_s;
  time["collision_s"] = r.time.collision_s;
  time["gpu_wait_s"] = r.time.gpu_wait_s;
  time["dynamics_s"] = r.time.dynamics_s;
  time["solver_s"] = r.time.solver_s;
  if (check) {
    Json& c = o["check"];
    c["n_points"] = check->n_points;
    c["min_distance_at_via"] = check->min_distance_at_via;
    c["min_distance_between"] = check->min_distance_between;
    c["closest_pair"] = check->closest_pair;
    c["closest_s"] = check->closest_s;
    c["position_limit_excess"] = check->position_limit_excess;
    c["velocity_limit_excess"] = check->velocity_limit_excess;
    c["terminal_position_error"] = check->terminal_position_error;
    c["terminal_angle_error"] = check->terminal_angle_error;
    c["terminal_velocity_error"] = check->terminal_velocity_error;
  }
  return o.dump();
}

std::string cell_result_text(const Scenario& sc, const std::vector<double>& params, const CellResult& r,
                             const TrajectoryCheck* check) {
  std::ostringstream o;
  o << "scenario   " << sc.name << "\ncell      ";
  for (size_t i = 0; i < sc.axes.size() && i < params.size(); ++i) {
    o << " " << sc.axes[i].name << "=" << short_num(params[i]);
  }
  o << "\nstatus     " << to_string(r.status) << " (" << r.reason << ")\n"
    << "cost       " << short_num(r.cost) << "\nT          " << short_num(r.T) << " s\n"
    << "violation  " << short_num(r.max_violation) << "\nmin dist   " << short_num(r.min_signed_distance)
    << " m (margin " << short_num(sc.safety_margin) << " m)\n"
    << "starts     " << r.starts << " (kept " << r.best_start << "), " << r.iterations << " iterations, "
    << r.evaluations << " evaluations\n"
    << "time       " << short_num(r.time.wall_s) << " s: collision " << short_num(r.time.collision_s)
    << " (gpu wait " << short_num(r.time.gpu_wait_s) << "), dynamics " << short_num(r.time.dynamics_s)
    << ", solver " << short_num(r.time.solver_s) << "\n";
  if (check) {
    o << "check      " << check->n_points << " points: min distance at via " << short_num(check->min_distance_at_via)
      << " m, between via " << short_num(check->min_distance_between) << " m (" << check->closest_pair
      << " at s=" << short_num(check->closest_s) << ")\n"
      << "           limits excess q " << short_num(check->position_limit_excess) << ", qdot "
      << short_num(check->velocity_limit_excess) << "; terminal |dp| " << short_num(check->terminal_position_error)
      << " m, angle " << short_num(check->terminal_angle_error) << " rad, |dv| "
      << short_num(check->terminal_velocity_error) << " m/s\n";
  }
  return o.str();
}

void write_trajectory_csv(std::ostream& os, const Scenario& sc, const CellResult& r) {
  const auto& joints = sc.robot.joints();
  os << "t";
  for (const auto& j : joints) os << ",q_" << j.name;
  const bool base = !r.base_pose_via.empty();
  if (base) os << ",base_x,base_y,base_z,base_qw,base_qx,base_qy,base_qz";
  os << "\n";
  for (int k = 0; k < r.n_via; ++k) {
    os << number_text(r.t_via[k]);
    for (int j = 0; j < r.n_joints; ++j) os << "," << number_text(r.q_via[static_cast<size_t>(k) * r.n_joints + j]);
    if (base) {
      for (int c = 0; c < 7; ++c) os << "," << number_text(r.base_pose_via[static_cast<size_t>(k) * 7 + c]);
    }
    os << "\n";
  }
}

}  // namespace trajlut::planner
