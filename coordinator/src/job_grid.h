#pragma once
// Turning a submitted JobSpec into a validated job (scenario parse, grid
// override, per-cell parameters, spec hash); the hash and the grid
// arithmetic are trajlut/coordinator/job_grid.h.
#include "store.h"
#include "trajlut/coordinator/job_grid.h"
#include "trajlut/proto/messages.pb.h"

namespace trajlut::coordinator {

// Throws std::invalid_argument with a message naming the field (scenario
// errors carry the parser's "<file>: <yaml.path>: ..." message).
NewJob build_job(const proto::JobSpec& spec);

}  // namespace trajlut::coordinator
