#include "trajlut/planner/result_io.h"

#include <cstdio>
#include <sstream>

#include "trajlut/common/json_text.h"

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
  std::ostringstream o;
  o << "{\"scenario\":" << json_string(sc.name) << ",\"params\":{";
  for (size_t i = 0; i < sc.axes.size() && i < params.size(); ++i) {
    o << (i ? "," : "") << json_string(sc.axes[i].name) << ":" << number_text(params[i]);
  }
  o << "},\"status\":" << json_string(to_string(r.status)) << ",\"reason\":" << json_string(r.reason)
    << ",\"cost\":" << number_text(r.cost) << ",\"max_violation\":" << number_text(r.max_violation) << ",\"T\":" << number_text(r.T)
    << ",\"n_joints\":" << r.n_joints << ",\"n_ctrl\":" << r.n_ctrl << ",\"coefficients\":" << json_array(r.coefficients)
    << ",\"n_via\":" << r.n_via << ",\"t_via\":" << json_array(r.t_via) << ",\"q_via\":" << json_array(r.q_via)
    << ",\"base_pose_via\":" << json_array(r.base_pose_via) << ",\"min_signed_distance\":" << number_text(r.min_signed_distance)
    << ",\"iterations\":" << r.iterations << ",\"evaluations\":" << r.evaluations << ",\"starts\":" << r.starts
    << ",\"best_start\":" << r.best_start << ",\"time\":{\"wall_s\":" << number_text(r.time.wall_s)
    << ",\"collision_s\":" << number_text(r.time.collision_s) << ",\"gpu_wait_s\":" << number_text(r.time.gpu_wait_s)
    << ",\"dynamics_s\":" << number_text(r.time.dynamics_s) << ",\"solver_s\":" << number_text(r.time.solver_s) << "}";
  if (check) {
    o << ",\"check\":{\"n_points\":" << check->n_points << ",\"min_distance_at_via\":" << number_text(check->min_distance_at_via)
      << ",\"min_distance_between\":" << number_text(check->min_distance_between)
      << ",\"closest_pair\":" << json_string(check->closest_pair) << ",\"closest_s\":" << number_text(check->closest_s)
      << ",\"position_limit_excess\":" << number_text(check->position_limit_excess)
      << ",\"velocity_limit_excess\":" << number_text(check->velocity_limit_excess)
      << ",\"terminal_position_error\":" << number_text(check->terminal_position_error)
      << ",\"terminal_angle_error\":" << number_text(check->terminal_angle_error)
      << ",\"terminal_velocity_error\":" << number_text(check->terminal_velocity_error) << "}";
  }
  o << "}";
  return o.str();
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
