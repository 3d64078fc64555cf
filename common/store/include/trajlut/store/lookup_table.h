#pragma once
// A trajlut table read through SQLite: its jobs, rows, and the stored trajectory nearest to a
// task-space point (what `trajlut query`, `export` and `run` use).  The online phase proper,
// a table held in memory and queried without SQLite, is online_table.h.
//
//   auto table = trajlut::lookup::LookupTable::open("capture.sqlite");
//   auto params = table.params_from_assignments({"wx=0.02", "wy=-0.01", ...});
//   trajlut::lookup::Match m = table.nearest(params);
//   // m.cell.result.coefficients / .T: a Seed for planner::CellSolver
//
// Reads the SQLite schema of trajlut/store/schema.h (docs/schema.md); never
// writes: the file is opened with SQLITE_OPEN_READONLY, so a lookup cannot change a table,
// even while the coordinator is still filling it (WAL readers see the last commit).  Where
// the file or its directory is not writable and no -wal file is pending, it is opened
// immutable (a table deployed read-only; docs/cli.md#online-phase).
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "trajlut/common/cell_result.h"

namespace trajlut::lookup {

enum class ErrorKind {
  kNotFound,     // no such file / job / cell, or no stored cell to return
  kBadDatabase,  // not SQLite, not a trajlut table, other schema version, corrupt row
  kBadInput      // bad query: unknown axis, missing axis, not a number, out of range
};

class LookupError : public std::runtime_error {
 public:
  LookupError(ErrorKind kind, const std::string& what) : std::runtime_error(what), kind_(kind) {}
  ErrorKind kind() const { return kind_; }

 private:
  ErrorKind kind_;
};

struct Axis {
  std::string name;
  double min = 0, max = 0;
  int points = 1;
};

struct JobInfo {
  std::uint64_t job_id = 0;
  std::string name;
  std::string state;  // running, done, cancelled
  std::string scenario_name;
  std::string scenario_yaml;
  std::uint64_t n_cells = 0;
  double created_at = 0;
  std::optional<double> finished_at;
  std::vector<Axis> axes;
};

// One row of `cells`.  has_result: state 'done' (the solver's result, any status) or
// 'failed' (abandoned after repeated worker losses: status failed, reason says so); the
// result fields are defaults for 'pending' and 'leased' rows.
struct StoredCell {
  std::uint64_t job_id = 0;
  std::uint64_t cell_id = 0;
  std::vector<double> params;  // one per axis
  std::string state;           // pending, leased, done, failed
  bool has_result = false;
  int attempts = 0;
  int losses = 0;
  CellResult result;
  std::string worker, backend, gpu_name;
  int attempt = 0;
  int n_seeds = 0;
  double stored_at = 0;
};

struct Match {
  StoredCell cell;
  // Euclidean distance in grid steps: each axis is scaled by its grid spacing
  // (max - min) / (points - 1), so axes in different units (rad, rad/s, m) weigh alike and
  // 1.0 is one grid step.  Axes with a single point contribute 0.
  double distance = 0;
};

struct NearestOptions {
  // true: only converged cells (a warm start from an infeasible trajectory is a poor
  // seed); false: any stored result, including infeasible and failed ones.
  bool converged_only = true;
};

// The jobs in a table file, by job_id.  Throws LookupError.
std::vector<JobInfo> list_jobs(const std::string& db_path);

// What a path holds, found without modifying it.
enum class TableFile {
  kMissing,  // no such file: a coordinator would create it
  kEmpty,    // SQLite (or a 0-byte file) with no tables and user_version 0: would be initialised
  kCurrent,  // a trajlut table of this build's schema version
  kOlder     // a trajlut table of an older schema version: the coordinator migrates it
};
// Throws LookupError kBadDatabase for anything else: not SQLite, a foreign SQLite
// database (tables but not trajlut's), a newer schema version.
TableFile inspect_table_file(const std::string& db_path);

// Checks that db_path is a trajlut table this build can read (SQLite, the schema's
// tables, PRAGMA user_version == kSchemaVersion) without modifying it.  Throws
// LookupError (kNotFound when the file does not exist, kBadDatabase otherwise).
void check_table_file(const std::string& db_path);

class LookupTable {
 public:
  // job_id 0: the table's only job (LookupError kBadInput naming the job ids if it has
  // several).  Loads the job's axes and each cell's status (one byte per grid cell); the
  // nearest cell is then found by grid arithmetic (trajlut/store/grid.h).
  static LookupTable open(const std::string& db_path, std::uint64_t job_id = 0);
  ~LookupTable();
  LookupTable(LookupTable&&) noexcept;
  LookupTable& operator=(LookupTable&&) noexcept;

  const JobInfo& job() const;
  std::size_t n_stored() const;     // cells with a result
  std::size_t n_converged() const;

  // `name=value` per axis, any order, each axis once; an axis with a single grid point
  // may be left out (it has one value).  Values outside [min, max] are rejected: the
  // table has no trajectory there to warm-start from.  Throws LookupError kBadInput.
  std::vector<double> params_from_assignments(const std::vector<std::string>& assignments) const;

  // The stored cell nearest to params (one value per axis, axis order).  Tie-break: among
  // cells at the same distance (within 1e-9 grid steps) the lowest cell_id.  Throws
  // LookupError: kBadInput for a wrong count or a non-finite value, kNotFound when no cell
  // qualifies yet.
  Match nearest(const std::vector<double>& params, const NearestOptions& options = {}) const;

  // One cell's row (LookupError kNotFound for a cell id outside the job).
  StoredCell cell(std::uint64_t cell_id) const;

  // The job's scenario as submitted: the YAML text and the files it refers to (job_files),
  // keyed by the path as written in the YAML.  What `trajlut query --reoptimize` rebuilds
  // the problem from, so the table file alone is enough to re-plan.
  std::map<std::string, std::string> job_files() const;

  // Every row of the job in cell_id order (what `trajlut export` writes).
  void for_each_cell(const std::function<void(const StoredCell&)>& visit) const;

  // The solution of every stored cell of the job, without the derived arrays (what
  // OnlineTable::open loads).  The pointer is valid during the call only.
  struct Solution {
    std::uint64_t cell_id = 0;
    CellStatus status = CellStatus::kFailed;
    double cost = 0, T = 0;
    int n_joints = 0, n_ctrl = 0;
    const std::vector<double>* coefficients = nullptr;
  };
  void for_each_solution(const std::function<void(const Solution&)>& visit) const;

 private:
  struct Impl;
  explicit LookupTable(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// The store's text for a status: "converged", "feasible", "infeasible", "failed".
const char* status_name(CellStatus status);

}  // namespace trajlut::lookup
