#pragma once
// A RESULT is checked against its job before it is stored: a peer's numbers never reach the
// table unless they have the shape the job's scenario gives every result (joints, control
// points, via points, a base pose per via point for a free-floating base) and the status's
// invariants hold.  Stored converged cells seed their neighbours' CELL messages, so this is
// also what bounds a CELL's size: max_seeds splines of n_joints * n_ctrl values each.
#include <optional>
#include <string>

#include "trajlut/proto/messages.pb.h"

namespace trajlut::coordinator {

struct ResultShape {
  int n_joints = 0;
  int n_ctrl = 0;
  int n_via = 0;
  bool base_pose = false;  // free-floating base: n_via * 7 base pose values
};

// The shape of every result of a job with this scenario; nullopt if it does not parse
// (a job stored by a build whose scenario format this one cannot read).
std::optional<ResultShape> result_shape(const proto::ScenarioSource& scenario);

// "" if `r` may be stored for a job of shape `shape`, else what is wrong, naming the field.
// Converged and infeasible results carry a full trajectory with finite T > 0, cost and
// max_violation >= 0; a failed one carries either a full trajectory or none.
std::string check_result(const proto::CellResult& r, const ResultShape& shape);

}  // namespace trajlut::coordinator
