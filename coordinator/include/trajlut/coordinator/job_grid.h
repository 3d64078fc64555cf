#pragma once
// A job's identity and grid arithmetic: the spec hash that `trajlut run` and
// `submit --resume` match a running job by, and cell id <-> indices
// (row-major, last axis fastest, the numbering of trajlut::Scenario), the
// corner-BFS rank and axis neighbours the scheduler hands cells out by.
#include <cstdint>
#include <string>
#include <vector>

#include "trajlut/common/cell_result.h"
#include "trajlut/proto/messages.pb.h"

namespace trajlut::coordinator {

// What `trajlut run` and `submit --resume` match a running job by (FNV-1a
// 64 of trajlut/store/fnv.h, hex): the scenario text, its files, the grid, and the planner version
// that computes the cells (trajlut::kPlannerVersion), so that a resumed
// table never mixes two planners' results.  Versions below 2 give the hash
// of the builds before planner versions entered it (they hashed none; 0: a
// worker or job that names no version).
std::string spec_hash(const proto::JobSpec& spec, int planner_version = kPlannerVersion);

class Grid {
 public:
  explicit Grid(std::vector<int> points);
  std::int64_t n_cells() const { return n_cells_; }
  std::vector<int> indices(std::int64_t cell) const;
  // Manhattan distance from cell 0 in index space: handing cells out in
  // increasing rank is a breadth-first sweep from the corner, so every cell but
  // the first has grid neighbours issued before it.
  std::int64_t rank(std::int64_t cell) const;
  // Axis neighbours (+-1 along each axis), axis order, -1 before +1.
  std::vector<std::int64_t> neighbours(std::int64_t cell) const;
  // Per axis and direction (axis order, -1 before +1) where the neighbour
  // exists: the neighbour (one step) and the cell two steps away along the
  // same axis (-1 when that is off the grid).
  struct AxisRay {
    std::int64_t near, far;
  };
  std::vector<AxisRay> rays(std::int64_t cell) const;

 private:
  std::vector<int> points_;
  std::vector<std::int64_t> stride_;
  std::int64_t n_cells_ = 1;
};

}  // namespace trajlut::coordinator
