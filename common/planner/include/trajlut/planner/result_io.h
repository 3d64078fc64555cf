#pragma once
// Text forms of a solved cell: a JSON object (every CellResult field, plus
// the cell's parameters and optional fine-grid check), a human summary, and
// the sampled trajectory as CSV for plotting.  Numbers follow the JSON number
// policy of trajlut/common/json.h (text that parses back to the same bits).
#include <ostream>
#include <string>
#include <vector>

#include "trajlut/common/cell_result.h"
#include "trajlut/common/scenario.h"
#include "trajlut/planner/trajectory_check.h"

namespace trajlut::planner {

std::string cell_result_json(const Scenario& scenario, const std::vector<double>& params,
                             const CellResult& result, const TrajectoryCheck* check);
std::string cell_result_text(const Scenario& scenario, const std::vector<double>& params,
                             const CellResult& result, const TrajectoryCheck* check);
// Columns: t, q_<joint>..., and for a free-floating base x y z qw qx qy qz.
// One row per via point.
void write_trajectory_csv(std::ostream& os, const Scenario& scenario, const CellResult& result);

}  // namespace trajlut::planner
