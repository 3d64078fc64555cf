#include "trajlut/store/lookup_table.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include <unistd.h>

#include "trajlut/common/json.h"
#include "trajlut/store/grid.h"
#include "trajlut/store/schema.h"
#include "trajlut/store/sqlite.h"

namespace trajlut::lookup {
namespace {

using store::Database;
using store::SqliteError;
using store::Statement;
using store::kSchemaVersion;

// ---- SQLite, read-only ----------------------------------------------------------------

[[noreturn]] void throw_db(const std::string& path, const std::string& what) {
  throw LookupError(ErrorKind::kBadDatabase, path + ": " + what);
}

// Runs body; an SQLite error becomes LookupError kBadDatabase naming the file.
template <class Body>
auto reading(const std::string& path, Body&& body) -> decltype(body()) {
  try {
    return body();
  } catch (const SqliteError& e) {
    // SQLITE_NOTADB surfaces at the first statement for a file that is not SQLite.
    if (e.code() == SQLITE_NOTADB) throw_db(path, "not an SQLite database (not a trajlut table)");
    throw_db(path, "read failed: " + e.message());
  }
}

// A table that this process cannot write and that no WAL writer has open: a WAL reader
// needs the -shm file, which SQLite cannot create in a read-only directory.  Without a
// non-empty -wal file no coordinator is connected (it keeps one while it is) and the
// table's whole content is in the main file, so SQLite may read it as immutable (no locks,
// no sidecar files).  With one, the ordinary open stays: the table may still change.
bool deployed_read_only(const std::string& path) {
  const std::filesystem::path file(path);
  const std::filesystem::path dir = file.has_parent_path() ? file.parent_path() : ".";
  const bool writable = ::access(path.c_str(), W_OK) == 0 && ::access(dir.c_str(), W_OK) == 0;
  std::error_code ec;
  const std::uintmax_t wal_bytes = std::filesystem::file_size(path + "-wal", ec);
  return !writable && (ec || wal_bytes == 0);
}

// file: URI of path with immutable=1; '%', '?' and '#' percent-encoded (RFC 3986).
std::string immutable_uri(const std::string& path) {
  std::string uri = "file:";
  for (const char c : path) {
    if (c == '%') uri += "%25";
    else if (c == '?') uri += "%3f";
    else if (c == '#') uri += "%23";
    else uri += c;
  }
  return uri + "?immutable=1";
}

Database open_read_only(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    throw LookupError(ErrorKind::kNotFound, path + ": no such database file");
  }
  if (std::filesystem::is_directory(path, ec)) {
    throw LookupError(ErrorKind::kBadDatabase, path + ": is a directory, not a database file");
  }
  try {
    if (deployed_read_only(path)) {
      return Database(immutable_uri(path), SQLITE_OPEN_READONLY | SQLITE_OPEN_URI);
    }
    // READONLY: a query or export never changes a table, whatever it is asked.  The
    // coordinator may be committing right now: the busy timeout waits for its lock.
    return Database(path, SQLITE_OPEN_READONLY);
  } catch (const SqliteError& e) {
    throw_db(path, "cannot open: " + e.message());
  }
}

struct SchemaInfo {
  int user_version = 0;
  std::set<std::string> tables;
};

SchemaInfo read_schema_info(const Database& db, const std::string& path) {
  return reading(path, [&] {
    SchemaInfo info;
    Statement version(db, "PRAGMA user_version");
    if (!version.step()) throw_db(path, "cannot read PRAGMA user_version");
    info.user_version = version.int32(0);
    Statement tables(db, "SELECT name FROM sqlite_master WHERE type = 'table'");
    while (tables.step()) info.tables.insert(tables.text(0));
    return info;
  });
}

constexpr const char* kRequiredTables[] = {"jobs", "job_files", "axes", "cells"};

void check_schema(const Database& db, const std::string& path) {
  const SchemaInfo info = read_schema_info(db, path);
  const int user_version = info.user_version;
  const std::set<std::string>& names = info.tables;
  for (const char* required : kRequiredTables) {
    if (names.count(required) == 0) {
      throw_db(path, std::string("not a trajlut table (no '") + required +
                         "' table; schema version " + std::to_string(user_version) + ")");
    }
  }
  if (user_version != kSchemaVersion) {
    throw_db(path, "schema version " + std::to_string(user_version) + ", this trajlut reads " +
                       std::to_string(kSchemaVersion) +
                       (user_version > kSchemaVersion
                            ? " (written by a newer trajlut)"
                            : " (start the coordinator once to migrate it)"));
  }
}

std::vector<double> json_column(const Statement& s, int i, const std::string& path,
                                const char* column, std::uint64_t cell_id) {
  if (s.is_null(i)) return {};
  try {
    return trajlut::parse_json_numbers(s.text(i));
  } catch (const std::invalid_argument& e) {
    throw_db(path, std::string("cells.") + column + " of cell " + std::to_string(cell_id) +
                       ": " + e.what());
  }
}

CellStatus status_from_text(const std::string& text, const std::string& path,
                            std::uint64_t cell_id) {
  if (text == "converged") return CellStatus::kConverged;
  if (text == "feasible") return CellStatus::kFeasible;
  if (text == "infeasible") return CellStatus::kInfeasible;
  if (text == "failed") return CellStatus::kFailed;
  throw_db(path, "cells.status of cell " + std::to_string(cell_id) + " is '" + text + "'");
}

// Column order of kCellColumns, read by read_cell().
constexpr const char* kCellColumns =
    "cell_id, params, state, attempts, losses, status, reason, cost, max_violation, T, "
    "n_joints, n_ctrl, coefficients, n_via, t_via, q_via, base_pose_via, "
    "min_signed_distance, iterations, evaluations, starts, best_start, wall_s, collision_s, "
    "gpu_wait_s, dynamics_s, solver_s, worker, backend, gpu_name, attempt, n_seeds, stored_at";

StoredCell read_cell(const Statement& s, std::uint64_t job_id, std::size_t n_axes,
                     const std::string& path) {
  StoredCell c;
  c.job_id = job_id;
  c.cell_id = static_cast<std::uint64_t>(s.int64(0));
  c.params = json_column(s, 1, path, "params", c.cell_id);
  if (c.params.size() != n_axes) {
    throw_db(path, "cells.params of cell " + std::to_string(c.cell_id) + " has " +
                       std::to_string(c.params.size()) + " values for " +
                       std::to_string(n_axes) + " axes");
  }
  c.state = s.text(2);
  c.attempts = s.int32(3);
  c.losses = s.int32(4);
  c.has_result = !s.is_null(5);
  if (!c.has_result) return c;
  CellResult& r = c.result;
  r.status = status_from_text(s.text(5), path, c.cell_id);
  r.reason = s.text(6);
  r.cost = s.real_or(7, 0);
  r.max_violation = s.real_or(8, 0);
  r.T = s.real_or(9, 0);
  r.n_joints = s.int32(10);
  r.n_ctrl = s.int32(11);
  r.coefficients = json_column(s, 12, path, "coefficients", c.cell_id);
  r.n_via = s.int32(13);
  r.t_via = json_column(s, 14, path, "t_via", c.cell_id);
  r.q_via = json_column(s, 15, path, "q_via", c.cell_id);
  r.base_pose_via = json_column(s, 16, path, "base_pose_via", c.cell_id);
  r.min_signed_distance = s.real_or(17, 0);
  r.iterations = s.int32(18);
  r.evaluations = s.int32(19);
  r.starts = s.int32(20);
  r.best_start = s.is_null(21) ? -1 : s.int32(21);
  r.time.wall_s = s.real_or(22, 0);
  r.time.collision_s = s.real_or(23, 0);
  r.time.gpu_wait_s = s.real_or(24, 0);
  r.time.dynamics_s = s.real_or(25, 0);
  r.time.solver_s = s.real_or(26, 0);
  c.worker = s.text(27);
  c.backend = s.text(28);
  c.gpu_name = s.text(29);
  c.attempt = s.int32(30);
  c.n_seeds = s.int32(31);
  c.stored_at = s.real_or(32, 0);
  // A converged result must carry a usable spline: the online phase seeds from it.
  if (r.coefficients.size() != static_cast<std::size_t>(r.n_joints) * r.n_ctrl) {
    throw_db(path, "cell " + std::to_string(c.cell_id) + " has " +
                       std::to_string(r.coefficients.size()) + " coefficients for n_joints " +
                       std::to_string(r.n_joints) + " x n_ctrl " + std::to_string(r.n_ctrl));
  }
  return c;
}

std::vector<JobInfo> read_jobs(const Database& db, const std::string& path) {
  return reading(path, [&] {
  std::vector<JobInfo> jobs;
  Statement s(db,
                      "SELECT job_id, name, state, scenario_name, scenario_yaml, n_cells, "
                      "created_at, finished_at FROM jobs ORDER BY job_id");
  while (s.step()) {
    JobInfo job;
    job.job_id = static_cast<std::uint64_t>(s.int64(0));
    job.name = s.text(1);
    job.state = s.text(2);
    job.scenario_name = s.text(3);
    job.scenario_yaml = s.text(4);
    job.n_cells = static_cast<std::uint64_t>(s.int64(5));
    job.created_at = s.real(6);
    if (!s.is_null(7)) {
      job.finished_at = s.real(7);
    }
    jobs.push_back(std::move(job));
  }
  Statement a(db,
                      "SELECT job_id, axis_index, name, min, max, points FROM axes "
                      "ORDER BY job_id, axis_index");
  while (a.step()) {
    const auto job_id = static_cast<std::uint64_t>(a.int64(0));
    const auto it = std::find_if(jobs.begin(), jobs.end(),
                                 [&](const JobInfo& j) { return j.job_id == job_id; });
    if (it == jobs.end()) throw_db(path, "axes row for missing job " + std::to_string(job_id));
    const int index = a.int32(1);
    if (index != static_cast<int>(it->axes.size())) {
      throw_db(path, "axes of job " + std::to_string(job_id) + " are not numbered 0, 1, ...");
    }
    Axis axis;
    axis.name = a.text(2);
    axis.min = a.real(3);
    axis.max = a.real(4);
    axis.points = a.int32(5);
    if (axis.points < 1 || !(axis.min <= axis.max)) {
      throw_db(path, "axis '" + axis.name + "' of job " + std::to_string(job_id) +
                         " has an invalid range or point count");
    }
    it->axes.push_back(std::move(axis));
  }
  return jobs;
  });
}

}  // namespace

const char* status_name(CellStatus status) {
  switch (status) {
    case CellStatus::kConverged: return "converged";
    case CellStatus::kInfeasible: return "infeasible";
    case CellStatus::kFailed: return "failed";
    case CellStatus::kFeasible: return "feasible";
  }
  return "failed";
}

TableFile inspect_table_file(const std::string& db_path) {
  std::error_code ec;
  if (!std::filesystem::exists(db_path, ec)) return TableFile::kMissing;
  const Database db = open_read_only(db_path);
  const SchemaInfo info = read_schema_info(db, db_path);
  if (info.tables.empty() && info.user_version == 0) return TableFile::kEmpty;
  for (const char* required : kRequiredTables) {
    if (info.tables.count(required) == 0) {
      throw_db(db_path, std::string("not a trajlut table (no '") + required + "' table)");
    }
  }
  if (info.user_version > kSchemaVersion) {
    throw_db(db_path, "schema version " + std::to_string(info.user_version) +
                          ", newer than this trajlut's " +
                          std::to_string(kSchemaVersion));
  }
  // user_version 0 with trajlut's tables is not something any release wrote.
  if (info.user_version < 1) throw_db(db_path, "trajlut tables without a schema version");
  return info.user_version == kSchemaVersion ? TableFile::kCurrent
                                                          : TableFile::kOlder;
}

void check_table_file(const std::string& db_path) {
  const Database db = open_read_only(db_path);
  check_schema(db, db_path);
}

std::vector<JobInfo> list_jobs(const std::string& db_path) {
  const Database db = open_read_only(db_path);
  check_schema(db, db_path);
  return read_jobs(db, db_path);
}

struct LookupTable::Impl {
  Impl(const std::string& db_path) : path(db_path), db(open_read_only(db_path)) {}
  std::string path;
  Database db;
  JobInfo job;
  Grid grid;
  // Per cell id: 0 no result, kStored a result, kStored | kConverged a converged one.
  static constexpr std::uint8_t kStored = 1, kConverged = 2;
  std::vector<std::uint8_t> flags;
  std::size_t n_stored = 0, n_converged = 0;
};

LookupTable::LookupTable(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
LookupTable::~LookupTable() = default;
LookupTable::LookupTable(LookupTable&&) noexcept = default;
LookupTable& LookupTable::operator=(LookupTable&&) noexcept = default;

LookupTable LookupTable::open(const std::string& db_path, std::uint64_t job_id) {
  auto impl = std::make_unique<Impl>(db_path);
  check_schema(impl->db, db_path);
  std::vector<JobInfo> jobs = read_jobs(impl->db, db_path);
  if (jobs.empty()) throw LookupError(ErrorKind::kNotFound, db_path + ": the table has no jobs");
  if (job_id == 0) {
    if (jobs.size() > 1) {
      std::ostringstream ids;
      for (const JobInfo& j : jobs) ids << ' ' << j.job_id << " (" << j.name << ")";
      throw LookupError(ErrorKind::kBadInput,
                        db_path + " holds several jobs, choose one with --job:" + ids.str());
    }
    impl->job = std::move(jobs.front());
  } else {
    const auto it = std::find_if(jobs.begin(), jobs.end(),
                                 [&](const JobInfo& j) { return j.job_id == job_id; });
    if (it == jobs.end()) {
      throw LookupError(ErrorKind::kNotFound,
                        db_path + ": no job " + std::to_string(job_id) + " in the table");
    }
    impl->job = std::move(*it);
  }

  impl->grid = Grid(impl->job.axes);
  impl->flags.assign(impl->grid.n_cells(), 0);
  reading(db_path, [&] {
    Statement s(impl->db, "SELECT cell_id, status FROM cells WHERE job_id = ?1 AND "
                          "status IS NOT NULL");
    s.bind(1, static_cast<std::int64_t>(impl->job.job_id));
    while (s.step()) {
      const std::int64_t cell_id = s.int64(0);
      if (cell_id < 0 || static_cast<std::uint64_t>(cell_id) >= impl->grid.n_cells()) {
        throw_db(db_path, "cell " + std::to_string(cell_id) + " outside the job's grid of " +
                              std::to_string(impl->grid.n_cells()) + " cells");
      }
      const bool converged = s.text(1) == "converged";
      impl->flags[static_cast<std::size_t>(cell_id)] =
          converged ? Impl::kStored | Impl::kConverged : Impl::kStored;
      ++impl->n_stored;
      if (converged) ++impl->n_converged;
    }
  });
  return LookupTable(std::move(impl));
}

const JobInfo& LookupTable::job() const { return impl_->job; }
std::size_t LookupTable::n_stored() const { return impl_->n_stored; }
std::size_t LookupTable::n_converged() const { return impl_->n_converged; }

std::vector<double> LookupTable::params_from_assignments(
    const std::vector<std::string>& assignments) const {
  const std::vector<Axis>& axes = impl_->job.axes;
  std::string names;
  for (const Axis& a : axes) names += (names.empty() ? "" : ", ") + a.name;
  std::vector<std::optional<double>> values(axes.size());
  for (const std::string& assignment : assignments) {
    const std::size_t eq = assignment.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw LookupError(ErrorKind::kBadInput,
                        "--param '" + assignment + "' is not of the form name=value");
    }
    const std::string name = assignment.substr(0, eq);
    const std::string text = assignment.substr(eq + 1);
    const auto it = std::find_if(axes.begin(), axes.end(),
                                 [&](const Axis& a) { return a.name == name; });
    if (it == axes.end()) {
      throw LookupError(ErrorKind::kBadInput,
                        "--param " + name + ": unknown axis (this table's axes: " + names + ")");
    }
    const std::size_t k = static_cast<std::size_t>(it - axes.begin());
    if (values[k]) {
      throw LookupError(ErrorKind::kBadInput, "--param " + name + " is given twice");
    }
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(text.c_str(), &end);
    if (text.empty() || *end != '\0' || errno == ERANGE || !std::isfinite(v)) {
      throw LookupError(ErrorKind::kBadInput,
                        "--param " + name + "=" + text + ": '" + text + "' is not a finite number");
    }
    // The stored bounds went through text (17 digits); allow a rounding of their size.
    const double slack = 1e-9 * std::max(1.0, std::abs(it->max - it->min));
    if (v < it->min - slack || v > it->max + slack) {
      std::ostringstream msg;
      msg.precision(17);
      msg << "--param " << name << "=" << text << " is outside the table's range [" << it->min
          << ", " << it->max << "] for axis " << name;
      throw LookupError(ErrorKind::kBadInput, msg.str());
    }
    values[k] = v;
  }
  std::vector<double> params;
  for (std::size_t k = 0; k < axes.size(); ++k) {
    if (!values[k]) {
      if (axes[k].points != 1) {
        throw LookupError(ErrorKind::kBadInput,
                          "missing --param " + axes[k].name + "=VALUE (this table's axes: " +
                              names + ")");
      }
      values[k] = axes[k].min;  // a single-point axis has exactly one value
    }
    params.push_back(*values[k]);
  }
  return params;
}

Match LookupTable::nearest(const std::vector<double>& params,
                           const NearestOptions& options) const {
  const std::size_t dim = impl_->job.axes.size();
  if (params.size() != dim) {
    throw LookupError(ErrorKind::kBadInput, "nearest(): " + std::to_string(params.size()) +
                                                " parameters for " + std::to_string(dim) +
                                                " axes");
  }
  for (double v : params) {
    if (!std::isfinite(v)) throw LookupError(ErrorKind::kBadInput, "nearest(): non-finite parameter");
  }
  const std::uint8_t wanted = options.converged_only ? Impl::kConverged : Impl::kStored;
  if ((options.converged_only ? impl_->n_converged : impl_->n_stored) == 0) {
    throw LookupError(ErrorKind::kNotFound,
                      impl_->path + ": job " + std::to_string(impl_->job.job_id) + " has no " +
                          (options.converged_only ? "converged cell" : "stored result") +
                          " yet (" + std::to_string(impl_->n_stored) + " of " +
                          std::to_string(impl_->job.n_cells) + " cells stored)");
  }
  std::vector<Neighbor> found;
  found.reserve(1);
  const std::vector<std::uint8_t>& flags = impl_->flags;
  impl_->grid.nearest_k(params.data(), 1,
                        [&](std::uint64_t id) { return (flags[id] & wanted) != 0; }, found);
  const std::uint64_t best_cell = found.front().cell_id;
  const double best_d2 = found.front().distance * found.front().distance;
  Match match;
  match.cell = cell(best_cell);
  match.distance = std::sqrt(best_d2);
  return match;
}

StoredCell LookupTable::cell(std::uint64_t cell_id) const {
  const std::string sql =
      std::string("SELECT ") + kCellColumns + " FROM cells WHERE job_id = ?1 AND cell_id = ?2";
  return reading(impl_->path, [&] {
    Statement s(impl_->db, sql);
    s.bind(1, static_cast<std::int64_t>(impl_->job.job_id)).bind(2, static_cast<std::int64_t>(cell_id));
    if (!s.step()) {
      throw LookupError(ErrorKind::kNotFound, impl_->path + ": job " +
                                                  std::to_string(impl_->job.job_id) +
                                                  " has no cell " + std::to_string(cell_id));
    }
    return read_cell(s, impl_->job.job_id, impl_->job.axes.size(), impl_->path);
  });
}

std::map<std::string, std::string> LookupTable::job_files() const {
  return reading(impl_->path, [&] {
    std::map<std::string, std::string> files;
    Statement s(impl_->db, "SELECT path, content FROM job_files WHERE job_id = ?1 ORDER BY path");
    s.bind(1, static_cast<std::int64_t>(impl_->job.job_id));
    while (s.step()) files[s.text(0)] = s.text(1);
    return files;
  });
}

void LookupTable::for_each_cell(const std::function<void(const StoredCell&)>& visit) const {
  const std::string sql = std::string("SELECT ") + kCellColumns +
                          " FROM cells WHERE job_id = ?1 ORDER BY cell_id";
  reading(impl_->path, [&] {
    Statement s(impl_->db, sql);
    s.bind(1, static_cast<std::int64_t>(impl_->job.job_id));
    while (s.step()) visit(read_cell(s, impl_->job.job_id, impl_->job.axes.size(), impl_->path));
  });
}

void LookupTable::for_each_solution(const std::function<void(const Solution&)>& visit) const {
  reading(impl_->path, [&] {
    Statement s(impl_->db,
                "SELECT cell_id, status, cost, T, n_joints, n_ctrl, coefficients FROM cells "
                "WHERE job_id = ?1 AND status IS NOT NULL ORDER BY cell_id");
    s.bind(1, static_cast<std::int64_t>(impl_->job.job_id));
    std::vector<double> coefficients;
    while (s.step()) {
      Solution sol;
      sol.cell_id = static_cast<std::uint64_t>(s.int64(0));
      sol.status = status_from_text(s.text(1), impl_->path, sol.cell_id);
      sol.cost = s.real_or(2, 0);
      sol.T = s.real_or(3, 0);
      sol.n_joints = s.int32(4);
      sol.n_ctrl = s.int32(5);
      coefficients = json_column(s, 6, impl_->path, "coefficients", sol.cell_id);
      if (coefficients.size() != static_cast<std::size_t>(sol.n_joints) * sol.n_ctrl) {
        throw_db(impl_->path, "cell " + std::to_string(sol.cell_id) + " has " +
                                  std::to_string(coefficients.size()) +
                                  " coefficients for n_joints " + std::to_string(sol.n_joints) +
                                  " x n_ctrl " + std::to_string(sol.n_ctrl));
      }
      sol.coefficients = &coefficients;
      visit(sol);
    }
  });
}

}  // namespace trajlut::lookup
