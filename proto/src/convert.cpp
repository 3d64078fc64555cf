#include "trajlut/proto/convert.h"

#include <cmath>

namespace trajlut::proto {

namespace {

void copy_in(const std::vector<double>& in, google::protobuf::RepeatedField<double>* out) {
  out->Assign(in.begin(), in.end());
}
std::vector<double> copy_out(const google::protobuf::RepeatedField<double>& in) {
  return {in.begin(), in.end()};
}

bool all_finite(const google::protobuf::RepeatedField<double>& values) {
  for (const double v : values) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

}  // namespace

void to_proto(const trajlut::CellResult& in, CellResult* out) {
  out->set_status(static_cast<CellStatus>(static_cast<int>(in.status)));
  out->set_reason(in.reason);
  out->set_cost(in.cost);
  out->set_max_violation(in.max_violation);
  out->set_t(in.T);
  out->set_n_joints(in.n_joints);
  out->set_n_ctrl(in.n_ctrl);
  copy_in(in.coefficients, out->mutable_coefficients());
  out->set_n_via(in.n_via);
  copy_in(in.t_via, out->mutable_t_via());
  copy_in(in.q_via, out->mutable_q_via());
  copy_in(in.base_pose_via, out->mutable_base_pose_via());
  out->set_min_signed_distance(in.min_signed_distance);
  out->set_iterations(in.iterations);
  out->set_evaluations(in.evaluations);
  out->set_starts(in.starts);
  out->set_best_start(in.best_start);
  TimeSplit* t = out->mutable_time();
  t->set_wall_s(in.time.wall_s);
  t->set_collision_s(in.time.collision_s);
  t->set_gpu_wait_s(in.time.gpu_wait_s);
  t->set_dynamics_s(in.time.dynamics_s);
  t->set_solver_s(in.time.solver_s);
}

trajlut::CellResult from_proto(const CellResult& in) {
  trajlut::CellResult out;
  out.status = static_cast<trajlut::CellStatus>(static_cast<int>(in.status()));
  out.reason = in.reason();
  out.cost = in.cost();
  out.max_violation = in.max_violation();
  out.T = in.t();
  out.n_joints = in.n_joints();
  out.n_ctrl = in.n_ctrl();
  out.coefficients = copy_out(in.coefficients());
  out.n_via = in.n_via();
  out.t_via = copy_out(in.t_via());
  out.q_via = copy_out(in.q_via());
  out.base_pose_via = copy_out(in.base_pose_via());
  out.min_signed_distance = in.min_signed_distance();
  out.iterations = in.iterations();
  out.evaluations = in.evaluations();
  out.starts = in.starts();
  out.best_start = in.best_start();
  out.time.wall_s = in.time().wall_s();
  out.time.collision_s = in.time().collision_s();
  out.time.gpu_wait_s = in.time().gpu_wait_s();
  out.time.dynamics_s = in.time().dynamics_s();
  out.time.solver_s = in.time().solver_s();
  return out;
}

void to_proto(const trajlut::Seed& in, Seed* out) {
  out->set_t(in.T);
  copy_in(in.coefficients, out->mutable_coefficients());
}

trajlut::Seed from_proto(const Seed& in) {
  trajlut::Seed out;
  out.T = in.t();
  out.coefficients = copy_out(in.coefficients());
  return out;
}

void to_proto(const trajlut::ScenarioSource& in, ScenarioSource* out) {
  out->set_yaml(in.yaml);
  out->set_name(in.path);
  for (const auto& [path, content] : in.files) (*out->mutable_files())[path] = content;
}

trajlut::ScenarioSource from_proto(const ScenarioSource& in) {
  trajlut::ScenarioSource out;
  out.path = in.name();
  out.yaml = in.yaml();
  for (const auto& [path, content] : in.files()) out.files[path] = content;
  return out;
}

std::string validate(const CellResult& r) {
  if (!CellStatus_IsValid(r.status())) return "status: unknown value " + std::to_string(r.status());
  if (r.n_joints() < 0 || r.n_ctrl() < 0 || r.n_via() < 0) return "n_joints/n_ctrl/n_via: negative";
  const auto expect = [](const char* field, int have, long long want) -> std::string {
    if (have == want) return "";
    return std::string(field) + ": " + std::to_string(have) + " values, expected " +
           std::to_string(want);
  };
  const long long nj = r.n_joints();
  const long long nc = r.n_ctrl();
  const long long nv = r.n_via();
  for (const std::string& e :
       {expect("coefficients", r.coefficients_size(), nj * nc), expect("t_via", r.t_via_size(), nv),
        expect("q_via", r.q_via_size(), nv * nj)}) {
    if (!e.empty()) return e;
  }
  if (r.base_pose_via_size() != 0 && r.base_pose_via_size() != nv * 7) {
    return "base_pose_via: " + std::to_string(r.base_pose_via_size()) +
           " values, expected 0 or " + std::to_string(nv * 7);
  }
  if (!all_finite(r.coefficients()) || !all_finite(r.t_via()) || !all_finite(r.q_via()) ||
      !all_finite(r.base_pose_via())) {
    return "trajectory arrays: non-finite value";
  }
  // cost / T / violation of a failed solve may legitimately be anything the
  // solver left; they are stored as they are (SQLite keeps inf, NaN becomes NULL).
  return "";
}

const char* status_name(CellStatus status) {
  switch (status) {
    case CELL_CONVERGED: return "converged";
    case CELL_INFEASIBLE: return "infeasible";
    case CELL_FAILED: return "failed";
    case CELL_FEASIBLE: return "feasible";
    default: break;
  }
  return "failed";
}

}  // namespace trajlut::proto
