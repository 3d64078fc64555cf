#pragma once
// Turning a submitted JobSpec into a validated job (scenario parse, grid
// override, per-cell parameters, spec hash); the hash and the grid
// arithmetic are trajlut/coordinator/job_grid.h.
#include "trajlut/coordinator/job_grid.h"
#include "trajlut/proto/messages.pb.h"
#include "trajlut/store/store.h"

namespace trajlut::coordinator {

// The coordinator's names for the store's rows (trajlut/store/store.h).
using store::AxisRow;
using store::CellRow;
using store::CellState;
using store::JobRow;
using store::NewJob;
using store::ResultMeta;
using store::Store;

// Throws std::invalid_argument with a message naming the field (scenario
// errors carry the parser's "<file>: <yaml.path>: ..." message).
NewJob build_job(const proto::JobSpec& spec);

}  // namespace trajlut::coordinator
