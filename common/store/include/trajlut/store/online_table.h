#pragma once
// The online phase's table: a finished (or growing) trajlut table opened into memory once,
// then queried without SQLite, JSON or a tree.
//
//   auto table = trajlut::lookup::OnlineTable::open("capture.sqlite");
//   std::vector<trajlut::lookup::Neighbor> near;
//   table->k_nearest(params, 4, near);             // by grid arithmetic (grid.h)
//   trajlut::Seed seed;
//   table->interpolated_start(params, seed);        // a warm start for planner::CellSolver
//
// Every query is const and touches only memory filled at open, so any number of threads
// may query one table at once.  Re-planning at the query point is trajlut::online's
// Replanner (trajlut/online/replanner.h), which links the planner; this library does not.
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "trajlut/common/cell_result.h"
#include "trajlut/store/grid.h"
#include "trajlut/store/lookup_table.h"

namespace trajlut::lookup {

// When interpolating between the enclosing box's corners is not a meaningful start: corners
// from different local optima (a different arm configuration, a much longer motion).
struct InterpolationLimits {
  double max_T_ratio = 1.5;            // largest corner T / smallest corner T
  double max_coefficient_spread = 1.5; // largest |c_i(corner) - c_i(heaviest corner)| [rad | m]
};

// How a warm start came about.
enum class StartKind {
  kInterpolated,  // multilinear over the enclosing grid box's converged corners
  kNearest,       // the nearest converged cell's solution
  kCold           // the planner's heuristic guesses (no table data)
};
const char* start_name(StartKind kind);

class OnlineTable {
 public:
  // Reads the job's axes, every stored cell's status, cost, T and coefficients, and the
  // scenario as submitted; closes the file.  Throws LookupError (as LookupTable::open).
  static std::shared_ptr<const OnlineTable> open(const std::string& db_path,
                                                 std::uint64_t job_id = 0);

  const JobInfo& job() const { return job_; }
  const Grid& grid() const { return grid_; }
  // The scenario's files as submitted (job_files), keyed by the path written in the YAML.
  const std::map<std::string, std::string>& job_files() const { return files_; }
  std::size_t n_stored() const { return n_stored_; }
  std::size_t n_converged() const { return n_converged_; }
  int n_joints() const { return n_joints_; }
  int n_ctrl() const { return n_ctrl_; }

  // Per cell id (< grid().n_cells()).
  bool stored(std::uint64_t cell_id) const { return state_[cell_id] != kNone; }
  bool converged(std::uint64_t cell_id) const { return state_[cell_id] == kConvergedCell; }
  double cost(std::uint64_t cell_id) const { return cost_[cell_id]; }
  double T(std::uint64_t cell_id) const { return T_[cell_id]; }
  // n_joints() * n_ctrl() values, joint-major; zeros for a cell without a result.
  const double* coefficients(std::uint64_t cell_id) const;

  // params: one value per axis, axis order; values outside an axis' range count as its
  // nearest end.  Throws LookupError kBadInput for a wrong count or a non-finite value.
  //
  // The k converged (converged_only) or stored cells nearest to params, nearest first,
  // ties to the lowest cell id (Grid::nearest_k).  With out.capacity() >= k, no allocation.
  void k_nearest(const std::vector<double>& params, std::size_t k, std::vector<Neighbor>& out,
                 bool converged_only = true) const;
  // The nearest converged cell; false when the table has none.
  bool nearest(const std::vector<double>& params, Neighbor& out) const;

  // T and coefficients interpolated multilinearly over the converged corners of the grid
  // box enclosing params (weights renormalised over the converged ones).  false (seed then
  // unspecified) when no corner converged or the corners fail `limits`.  With seed's
  // coefficients already of size n_joints() * n_ctrl(), no allocation.
  bool interpolated_start(const std::vector<double>& params, Seed& seed,
                          const InterpolationLimits& limits = {}) const;
  // The nearest converged cell's T and coefficients; false when there is none.
  bool nearest_start(const std::vector<double>& params, Seed& seed) const;

 private:
  OnlineTable() = default;
  void check(const std::vector<double>& params) const;

  static constexpr std::uint8_t kNone = 0, kStoredCell = 1, kConvergedCell = 2;
  JobInfo job_;
  Grid grid_;
  std::map<std::string, std::string> files_;
  std::size_t n_stored_ = 0, n_converged_ = 0;
  int n_joints_ = 0, n_ctrl_ = 0;
  std::vector<std::uint8_t> state_;
  std::vector<double> cost_, T_, coefficients_;  // coefficients_: n_cells * n_joints * n_ctrl
};

}  // namespace trajlut::lookup
