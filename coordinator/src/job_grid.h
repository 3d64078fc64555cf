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
// With enumerate false, cell_params stays empty (cell_params_of gives them batch by batch).
NewJob build_job(const proto::JobSpec& spec, bool enumerate = true);
// Cells [first, first + count) of a grid with these axes, as build_job enumerates them.
std::vector<std::vector<double>> cell_params_of(const std::vector<AxisRow>& axes, std::int64_t first,
                                                std::int64_t count);
std::int64_t n_cells_of(const std::vector<AxisRow>& axes);

}  // namespace trajlut::coordinator
