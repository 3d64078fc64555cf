#include "result_check.h"

#include <cmath>

#include "trajlut/common/scenario.h"
#include "trajlut/proto/convert.h"

namespace trajlut::coordinator {

namespace {

bool finite(double v) { return std::isfinite(v); }

std::string count(const char* field, int have, long long want) {
  if (have == want) return "";
  return std::string(field) + ": " + std::to_string(have) + " values, the job's results have " +
         std::to_string(want);
}

}  // namespace

std::optional<ResultShape> result_shape(const proto::ScenarioSource& scenario) {
  try {
    const trajlut::Scenario s = trajlut::parse_scenario(proto::from_proto(scenario));
    return ResultShape{s.robot.n_joints(), s.n_ctrl, s.n_via,
                       s.robot.base_type() == BaseType::kFreeFloating};
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

std::string check_result(const proto::CellResult& r, const ResultShape& shape) {
  if (!proto::CellStatus_IsValid(r.status())) {
    return "status: unknown value " + std::to_string(r.status());
  }
  const auto dims = [](const char* field, int have, int want) -> std::string {
    if (have == want) return "";
    return std::string(field) + ": " + std::to_string(have) + ", the job's is " + std::to_string(want);
  };
  for (const std::string& e : {dims("n_joints", r.n_joints(), shape.n_joints),
                               dims("n_ctrl", r.n_ctrl(), shape.n_ctrl),
                               dims("n_via", r.n_via(), shape.n_via)}) {
    if (!e.empty()) return e;
  }
  const long long nj = shape.n_joints, nc = shape.n_ctrl, nv = shape.n_via;
  const bool no_trajectory = r.coefficients_size() == 0 && r.t_via_size() == 0 &&
                             r.q_via_size() == 0 && r.base_pose_via_size() == 0;
  if (r.status() == proto::CELL_FAILED && no_trajectory) return "";
  for (const std::string& e :
       {count("coefficients", r.coefficients_size(), nj * nc), count("t_via", r.t_via_size(), nv),
        count("q_via", r.q_via_size(), nv * nj),
        count("base_pose_via", r.base_pose_via_size(), shape.base_pose ? nv * 7 : 0)}) {
    if (!e.empty()) return e;
  }
  for (const auto* array : {&r.coefficients(), &r.t_via(), &r.q_via(), &r.base_pose_via()}) {
    for (const double v : *array) {
      if (!finite(v)) return "trajectory arrays: non-finite value";
    }
  }
  if (r.status() == proto::CELL_FAILED) return "";
  // A converged or infeasible result is a solution the solver evaluated: its numbers exist.
  if (!finite(r.t()) || r.t() <= 0) return "T: " + std::to_string(r.t()) + " is not a duration";
  if (!finite(r.cost())) return "cost: not finite";
  if (!finite(r.max_violation()) || r.max_violation() < 0) {
    return "max_violation: " + std::to_string(r.max_violation()) + " is not >= 0";
  }
  for (int k = 0; k < r.t_via_size(); ++k) {
    const double t = r.t_via(k);
    if (t < 0 || t > r.t() * (1 + 1e-12) || (k > 0 && t < r.t_via(k - 1))) {
      return "t_via: not increasing within [0, T]";
    }
  }
  return "";
}

}  // namespace trajlut::coordinator
