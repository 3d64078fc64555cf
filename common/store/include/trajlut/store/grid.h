#pragma once
// A table's regular grid: cell ids <-> grid indices <-> task-space points, and the nearest
// cells to a point found by arithmetic (no tree, nothing built at open).
//
// Cell ids are row-major over the axes (the last axis varies fastest), as the coordinator
// numbers them (Scenario::cell_id).  Distances are Euclidean in grid steps: each axis is
// scaled by its spacing (max - min) / (points - 1), so axes in different units weigh alike
// and 1.0 is one grid step; an axis with a single point contributes 0.
#include <cstdint>
#include <functional>
#include <vector>

namespace trajlut::lookup {

struct Axis;

struct Neighbor {
  std::uint64_t cell_id = 0;
  double distance = 0;  // grid steps
};

class Grid {
 public:
  Grid() = default;
  explicit Grid(const std::vector<Axis>& axes);

  std::size_t dim() const { return points_.size(); }
  std::uint64_t n_cells() const { return n_cells_; }
  int points(std::size_t axis) const { return points_[axis]; }

  // The point's coordinates in grid steps from each axis' min, clamped into the grid
  // (out[k] in [0, points - 1]).  out has dim() entries.
  void to_steps(const double* params, double* out) const;
  // The grid point of cell_id, in grid steps (integers), and its task-space values.
  void cell_steps(std::uint64_t cell_id, double* out) const;
  void cell_params(std::uint64_t cell_id, double* out) const;

  // The cell whose grid point is nearest to params (ties: lowest cell id).
  std::uint64_t nearest_cell(const double* params) const;

  // The k cells nearest to params among those `accept` admits, nearest first (ties within
  // 1e-9 grid steps: lowest cell id first); fewer when fewer qualify.  Searches outward
  // from the nearest grid point shell by shell (Chebyshev rings) and stops once no farther
  // ring can hold a closer cell, so the work depends on how far the qualifying cells are,
  // not on the table's size.  out is cleared first; with out.capacity() >= k it does not
  // allocate.
  void nearest_k(const double* params, std::size_t k,
                 const std::function<bool(std::uint64_t)>& accept,
                 std::vector<Neighbor>& out) const;

 private:
  std::vector<double> min_, step_;  // step 0 for single-point axes
  std::vector<int> points_;
  std::vector<std::uint64_t> stride_;
  std::uint64_t n_cells_ = 0;
};

}  // namespace trajlut::lookup
