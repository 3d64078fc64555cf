#pragma once
// Which solutions seed a cell: per axis and direction (axis order, -1 first),
// the linear extrapolation 2 x(near) - x(far) along the axis when the
// neighbour and the cell beyond it are both converged, then the neighbour
// itself.  Along an attitude axis the extrapolation starts much closer to the
// cell's optimum than the neighbour does; across a change of local optimum it
// is worse than the neighbour, so both go: the worker evaluates every seed
// once at the cell and runs the least violating first (CellSolver::solve).  trajlut-bench-planner seeds measures both kinds.
#include <cstdint>
#include <vector>

#include "job_grid.h"
#include "job_grid.h"
#include "trajlut/proto/messages.pb.h"

namespace trajlut::coordinator {

class SeedPolicy {
 public:
  // At most max_seeds per cell (0: none); extrapolated = false: neighbours only.
  SeedPolicy(int max_seeds, bool extrapolated) : max_seeds_(max_seeds), extrapolated_(extrapolated) {}

  // Adds the seeds of `cell_id` of job `job_id` (grid `grid`, cells `cells`,
  // index = cell id) to `msg`, reading the converged splines from `store`.
  // Returns how many it added; `neighbours` (if given) receives the cells
  // whose own solution went as a seed.
  int add_seeds(Store& store, std::int64_t job_id, const Grid& grid, const std::vector<CellRow>& cells,
                std::int64_t cell_id, proto::Cell* msg, std::vector<std::int64_t>* neighbours = nullptr) const;

 private:
  int max_seeds_;
  bool extrapolated_;
};

}  // namespace trajlut::coordinator
