#include "trajlut/lookup/lookup_table.h"

#include <sqlite3.h>

#include <nanoflann.hpp>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "trajlut/coordinator/store_schema.h"

namespace trajlut::lookup {
namespace {

// ---- SQLite, read-only ----------------------------------------------------------------

struct DbCloser {
  void operator()(sqlite3* db) const { sqlite3_close(db); }
};
struct StmtFinalizer {
  void operator()(sqlite3_stmt* stmt) const { sqlite3_finalize(stmt); }
};
using DbPtr = std::unique_ptr<sqlite3, DbCloser>;
using StmtPtr = std::unique_ptr<sqlite3_stmt, StmtFinalizer>;

[[noreturn]] void throw_db(const std::string& path, const std::string& what) {
  throw LookupError(ErrorKind::kBadDatabase, path + ": " + what);
}

DbPtr open_read_only(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    throw LookupError(ErrorKind::kNotFound, path + ": no such database file");
  }
  if (std::filesystem::is_directory(path, ec)) {
    throw LookupError(ErrorKind::kBadDatabase, path + ": is a directory, not a database file");
  }
  sqlite3* raw = nullptr;
  // READONLY: a query or export never changes a table, whatever it is asked.
  const int rc = sqlite3_open_v2(path.c_str(), &raw, SQLITE_OPEN_READONLY, nullptr);
  DbPtr db(raw);
  if (rc != SQLITE_OK) {
    throw_db(path, std::string("cannot open: ") + (raw ? sqlite3_errmsg(raw) : sqlite3_errstr(rc)));
  }
  // The coordinator may be committing right now: wait for its write lock briefly.
  sqlite3_busy_timeout(db.get(), 5000);
  return db;
}

StmtPtr prepare(sqlite3* db, const std::string& path, const char* sql) {
  sqlite3_stmt* raw = nullptr;
  const int rc = sqlite3_prepare_v2(db, sql, -1, &raw, nullptr);
  StmtPtr stmt(raw);
  if (rc != SQLITE_OK) {
    // SQLITE_NOTADB surfaces here, at the first statement, for a file that is not SQLite.
    if (rc == SQLITE_NOTADB) throw_db(path, "not an SQLite database (not a trajlut table)");
    throw_db(path, std::string("query failed: ") + sqlite3_errmsg(db));
  }
  return stmt;
}

// Steps once; true for a row, false when done; throws on an error.
bool step(sqlite3_stmt* stmt, sqlite3* db, const std::string& path) {
  const int rc = sqlite3_step(stmt);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  if (rc == SQLITE_NOTADB) throw_db(path, "not an SQLite database (not a trajlut table)");
  throw_db(path, std::string("read failed: ") + sqlite3_errmsg(db));
}

std::string column_text(sqlite3_stmt* stmt, int i) {
  const unsigned char* text = sqlite3_column_text(stmt, i);
  return text ? reinterpret_cast<const char*>(text) : std::string();
}

struct SchemaInfo {
  int user_version = 0;
  std::set<std::string> tables;
};

SchemaInfo read_schema_info(sqlite3* db, const std::string& path) {
  SchemaInfo info;
  StmtPtr version = prepare(db, path, "PRAGMA user_version");
  if (!step(version.get(), db, path)) throw_db(path, "cannot read PRAGMA user_version");
  info.user_version = sqlite3_column_int(version.get(), 0);
  StmtPtr tables = prepare(db, path, "SELECT name FROM sqlite_master WHERE type = 'table'");
  while (step(tables.get(), db, path)) info.tables.insert(column_text(tables.get(), 0));
  return info;
}

constexpr const char* kRequiredTables[] = {"jobs", "job_files", "axes", "cells"};

void check_schema(sqlite3* db, const std::string& path) {
  const SchemaInfo info = read_schema_info(db, path);
  const int user_version = info.user_version;
  const std::set<std::string>& names = info.tables;
  for (const char* required : kRequiredTables) {
    if (names.count(required) == 0) {
      throw_db(path, std::string("not a trajlut table (no '") + required +
                         "' table; schema version " + std::to_string(user_version) + ")");
    }
  }
  if (user_version != coordinator::kSchemaVersion) {
    throw_db(path, "schema version " + std::to_string(user_version) + ", this trajlut reads " +
                       std::to_string(coordinator::kSchemaVersion) +
                       (user_version > coordinator::kSchemaVersion
                            ? " (written by a newer trajlut)"
                            : " (start the coordinator once to migrate it)"));
  }
}

double column_double_or(sqlite3_stmt* stmt, int i, double fallback) {
  return sqlite3_column_type(stmt, i) == SQLITE_NULL ? fallback : sqlite3_column_double(stmt, i);
}

std::vector<double> json_column(sqlite3_stmt* stmt, int i, const std::string& path,
                                const char* column, std::uint64_t cell_id) {
  if (sqlite3_column_type(stmt, i) == SQLITE_NULL) return {};
  try {
    return parse_json_numbers(column_text(stmt, i));
  } catch (const std::invalid_argument& e) {
    throw_db(path, std::string("cells.") + column + " of cell " + std::to_string(cell_id) +
                       ": " + e.what());
  }
}

CellStatus status_from_text(const std::string& text, const std::string& path,
                            std::uint64_t cell_id) {
  if (text == "converged") return CellStatus::kConverged;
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

StoredCell read_cell(sqlite3_stmt* s, std::uint64_t job_id, std::size_t n_axes,
                     const std::string& path) {
  StoredCell c;
  c.job_id = job_id;
  c.cell_id = static_cast<std::uint64_t>(sqlite3_column_int64(s, 0));
  c.params = json_column(s, 1, path, "params", c.cell_id);
  if (c.params.size() != n_axes) {
    throw_db(path, "cells.params of cell " + std::to_string(c.cell_id) + " has " +
                       std::to_string(c.params.size()) + " values for " +
                       std::to_string(n_axes) + " axes");
  }
  c.state = column_text(s, 2);
  c.attempts = sqlite3_column_int(s, 3);
  c.losses = sqlite3_column_int(s, 4);
  c.has_result = sqlite3_column_type(s, 5) != SQLITE_NULL;
  if (!c.has_result) return c;
  CellResult& r = c.result;
  r.status = status_from_text(column_text(s, 5), path, c.cell_id);
  r.reason = column_text(s, 6);
  r.cost = column_double_or(s, 7, 0);
  r.max_violation = column_double_or(s, 8, 0);
  r.T = column_double_or(s, 9, 0);
  r.n_joints = sqlite3_column_int(s, 10);
  r.n_ctrl = sqlite3_column_int(s, 11);
  r.coefficients = json_column(s, 12, path, "coefficients", c.cell_id);
  r.n_via = sqlite3_column_int(s, 13);
  r.t_via = json_column(s, 14, path, "t_via", c.cell_id);
  r.q_via = json_column(s, 15, path, "q_via", c.cell_id);
  r.base_pose_via = json_column(s, 16, path, "base_pose_via", c.cell_id);
  r.min_signed_distance = column_double_or(s, 17, 0);
  r.iterations = sqlite3_column_int(s, 18);
  r.evaluations = sqlite3_column_int(s, 19);
  r.starts = sqlite3_column_int(s, 20);
  r.best_start = sqlite3_column_type(s, 21) == SQLITE_NULL ? -1 : sqlite3_column_int(s, 21);
  r.time.wall_s = column_double_or(s, 22, 0);
  r.time.collision_s = column_double_or(s, 23, 0);
  r.time.gpu_wait_s = column_double_or(s, 24, 0);
  r.time.dynamics_s = column_double_or(s, 25, 0);
  r.time.solver_s = column_double_or(s, 26, 0);
  c.worker = column_text(s, 27);
  c.backend = column_text(s, 28);
  c.gpu_name = column_text(s, 29);
  c.attempt = sqlite3_column_int(s, 30);
  c.n_seeds = sqlite3_column_int(s, 31);
  c.stored_at = column_double_or(s, 32, 0);
  // A converged result must carry a usable spline: the online phase seeds from it.
  if (r.coefficients.size() != static_cast<std::size_t>(r.n_joints) * r.n_ctrl) {
    throw_db(path, "cell " + std::to_string(c.cell_id) + " has " +
                       std::to_string(r.coefficients.size()) + " coefficients for n_joints " +
                       std::to_string(r.n_joints) + " x n_ctrl " + std::to_string(r.n_ctrl));
  }
  return c;
}

std::vector<JobInfo> read_jobs(sqlite3* db, const std::string& path) {
  std::vector<JobInfo> jobs;
  StmtPtr s = prepare(db, path,
                      "SELECT job_id, name, state, scenario_name, scenario_yaml, n_cells, "
                      "created_at, finished_at FROM jobs ORDER BY job_id");
  while (step(s.get(), db, path)) {
    JobInfo job;
    job.job_id = static_cast<std::uint64_t>(sqlite3_column_int64(s.get(), 0));
    job.name = column_text(s.get(), 1);
    job.state = column_text(s.get(), 2);
    job.scenario_name = column_text(s.get(), 3);
    job.scenario_yaml = column_text(s.get(), 4);
    job.n_cells = static_cast<std::uint64_t>(sqlite3_column_int64(s.get(), 5));
    job.created_at = sqlite3_column_double(s.get(), 6);
    if (sqlite3_column_type(s.get(), 7) != SQLITE_NULL) {
      job.finished_at = sqlite3_column_double(s.get(), 7);
    }
    jobs.push_back(std::move(job));
  }
  StmtPtr a = prepare(db, path,
                      "SELECT job_id, axis_index, name, min, max, points FROM axes "
                      "ORDER BY job_id, axis_index");
  while (step(a.get(), db, path)) {
    const auto job_id = static_cast<std::uint64_t>(sqlite3_column_int64(a.get(), 0));
    const auto it = std::find_if(jobs.begin(), jobs.end(),
                                 [&](const JobInfo& j) { return j.job_id == job_id; });
    if (it == jobs.end()) throw_db(path, "axes row for missing job " + std::to_string(job_id));
    const int index = sqlite3_column_int(a.get(), 1);
    if (index != static_cast<int>(it->axes.size())) {
      throw_db(path, "axes of job " + std::to_string(job_id) + " are not numbered 0, 1, ...");
    }
    Axis axis;
    axis.name = column_text(a.get(), 2);
    axis.min = sqlite3_column_double(a.get(), 3);
    axis.max = sqlite3_column_double(a.get(), 4);
    axis.points = sqlite3_column_int(a.get(), 5);
    if (axis.points < 1 || !(axis.min <= axis.max)) {
      throw_db(path, "axis '" + axis.name + "' of job " + std::to_string(job_id) +
                         " has an invalid range or point count");
    }
    it->axes.push_back(std::move(axis));
  }
  return jobs;
}

// ---- nearest-neighbour index ----------------------------------------------------------

// Points in grid-step units, row-major (point i at coords[i * dim]).
struct PointCloud {
  std::size_t dim = 0;
  std::vector<double> coords;
  std::vector<std::uint64_t> cell_ids;

  std::size_t kdtree_get_point_count() const { return cell_ids.size(); }
  double kdtree_get_pt(std::size_t i, std::size_t d) const { return coords[i * dim + d]; }
  template <class BBox>
  bool kdtree_get_bbox(BBox&) const {
    return false;  // let nanoflann compute it
  }
};

using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, PointCloud>,
                                                   PointCloud, -1, std::uint32_t>;

struct Index {
  PointCloud cloud;
  std::unique_ptr<KdTree> tree;  // null when the cloud is empty
};

}  // namespace

const char* status_name(CellStatus status) {
  switch (status) {
    case CellStatus::kConverged: return "converged";
    case CellStatus::kInfeasible: return "infeasible";
    case CellStatus::kFailed: return "failed";
  }
  return "failed";
}

std::vector<double> parse_json_numbers(const std::string& text) {
  std::vector<double> values;
  std::size_t i = 0;
  const auto skip_space = [&] {
    while (i < text.size() && std::isspace(static_cast<unsigned char>(text[i]))) ++i;
  };
  skip_space();
  if (i >= text.size() || text[i] != '[') throw std::invalid_argument("not a JSON array");
  ++i;
  skip_space();
  if (i < text.size() && text[i] == ']') {
    ++i;
  } else {
    while (true) {
      skip_space();
      const char* begin = text.c_str() + i;
      char* end = nullptr;
      errno = 0;
      const double v = std::strtod(begin, &end);
      // strtod also takes "nan", "inf" and hex floats; JSON has none of those.
      if (end == begin || errno == ERANGE || !std::isfinite(v) ||
          std::any_of(begin, static_cast<const char*>(end),
                      [](char ch) { return std::isalpha(static_cast<unsigned char>(ch)) &&
                                           ch != 'e' && ch != 'E'; })) {
        throw std::invalid_argument("not a finite JSON number at offset " + std::to_string(i));
      }
      values.push_back(v);
      i = static_cast<std::size_t>(end - text.c_str());
      skip_space();
      if (i < text.size() && text[i] == ',') {
        ++i;
        continue;
      }
      if (i < text.size() && text[i] == ']') {
        ++i;
        break;
      }
      throw std::invalid_argument("expected ',' or ']' at offset " + std::to_string(i));
    }
  }
  skip_space();
  if (i != text.size()) throw std::invalid_argument("text after the array");
  return values;
}

TableFile inspect_table_file(const std::string& db_path) {
  std::error_code ec;
  if (!std::filesystem::exists(db_path, ec)) return TableFile::kMissing;
  const DbPtr db = open_read_only(db_path);
  const SchemaInfo info = read_schema_info(db.get(), db_path);
  if (info.tables.empty() && info.user_version == 0) return TableFile::kEmpty;
  for (const char* required : kRequiredTables) {
    if (info.tables.count(required) == 0) {
      throw_db(db_path, std::string("not a trajlut table (no '") + required + "' table)");
    }
  }
  if (info.user_version > coordinator::kSchemaVersion) {
    throw_db(db_path, "schema version " + std::to_string(info.user_version) +
                          ", newer than this trajlut's " +
                          std::to_string(coordinator::kSchemaVersion));
  }
  // user_version 0 with trajlut's tables is not something any release wrote.
  if (info.user_version < 1) throw_db(db_path, "trajlut tables without a schema version");
  return info.user_version == coordinator::kSchemaVersion ? TableFile::kCurrent
                                                          : TableFile::kOlder;
}

void check_table_file(const std::string& db_path) {
  const DbPtr db = open_read_only(db_path);
  check_schema(db.get(), db_path);
}

std::vector<JobInfo> list_jobs(const std::string& db_path) {
  const DbPtr db = open_read_only(db_path);
  check_schema(db.get(), db_path);
  return read_jobs(db.get(), db_path);
}

struct LookupTable::Impl {
  std::string path;
  DbPtr db;
  JobInfo job;
  std::vector<double> step;  // grid spacing per axis; 0 for single-point axes
  Index converged;
  Index stored;
  std::size_t n_stored = 0;

  // Grid-step coordinates of params (axis with one point: 0).
  void to_grid_units(const std::vector<double>& params, double* out) const {
    for (std::size_t k = 0; k < params.size(); ++k) {
      out[k] = step[k] > 0 ? (params[k] - job.axes[k].min) / step[k] : 0.0;
    }
  }
};

LookupTable::LookupTable(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
LookupTable::~LookupTable() = default;
LookupTable::LookupTable(LookupTable&&) noexcept = default;
LookupTable& LookupTable::operator=(LookupTable&&) noexcept = default;

LookupTable LookupTable::open(const std::string& db_path, std::uint64_t job_id) {
  auto impl = std::make_unique<Impl>();
  impl->path = db_path;
  impl->db = open_read_only(db_path);
  check_schema(impl->db.get(), db_path);
  std::vector<JobInfo> jobs = read_jobs(impl->db.get(), db_path);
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

  const std::size_t dim = impl->job.axes.size();
  for (const Axis& axis : impl->job.axes) {
    // Single-point axes have no spacing; they add nothing to any distance.
    impl->step.push_back(axis.points > 1 ? (axis.max - axis.min) / (axis.points - 1) : 0.0);
  }
  impl->converged.cloud.dim = dim;
  impl->stored.cloud.dim = dim;
  std::vector<double> u(dim);
  const std::string sql = "SELECT cell_id, params, status FROM cells WHERE job_id = ?1 AND "
                          "status IS NOT NULL ORDER BY cell_id";
  StmtPtr s = prepare(impl->db.get(), db_path, sql.c_str());
  sqlite3_bind_int64(s.get(), 1, static_cast<sqlite3_int64>(impl->job.job_id));
  while (step(s.get(), impl->db.get(), db_path)) {
    const auto cell_id = static_cast<std::uint64_t>(sqlite3_column_int64(s.get(), 0));
    const std::vector<double> params = json_column(s.get(), 1, db_path, "params", cell_id);
    if (params.size() != dim) {
      throw_db(db_path, "cells.params of cell " + std::to_string(cell_id) + " has " +
                            std::to_string(params.size()) + " values for " +
                            std::to_string(dim) + " axes");
    }
    impl->to_grid_units(params, u.data());
    const bool converged = column_text(s.get(), 2) == "converged";
    for (Index* index : {&impl->stored, converged ? &impl->converged : nullptr}) {
      if (index == nullptr) continue;
      index->cloud.coords.insert(index->cloud.coords.end(), u.begin(), u.end());
      index->cloud.cell_ids.push_back(cell_id);
    }
    ++impl->n_stored;
  }
  for (Index* index : {&impl->stored, &impl->converged}) {
    if (dim > 0 && !index->cloud.cell_ids.empty()) {
      index->tree = std::make_unique<KdTree>(dim, index->cloud,
                                             nanoflann::KDTreeSingleIndexAdaptorParams(16));
    }
  }
  return LookupTable(std::move(impl));
}

const JobInfo& LookupTable::job() const { return impl_->job; }
std::size_t LookupTable::n_stored() const { return impl_->n_stored; }
std::size_t LookupTable::n_converged() const { return impl_->converged.cloud.cell_ids.size(); }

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
  const Index& index = options.converged_only ? impl_->converged : impl_->stored;
  if (index.cloud.cell_ids.empty()) {
    throw LookupError(ErrorKind::kNotFound,
                      impl_->path + ": job " + std::to_string(impl_->job.job_id) + " has no " +
                          (options.converged_only ? "converged cell" : "stored result") +
                          " yet (" + std::to_string(impl_->n_stored) + " of " +
                          std::to_string(impl_->job.n_cells) + " cells stored)");
  }
  std::uint64_t best_cell = index.cloud.cell_ids.front();
  double best_d2 = 0;
  if (index.tree) {
    std::vector<double> u(dim);
    impl_->to_grid_units(params, u.data());
    std::uint32_t nearest_i = 0;
    double nearest_d2 = 0;
    index.tree->knnSearch(u.data(), 1, &nearest_i, &nearest_d2);
    // Ties (a query midway between grid points) are resolved to the lowest cell_id, which
    // the k-d tree does not guarantee: collect every point within 1e-9 grid steps of the
    // best distance.  radiusSearch takes the squared radius for L2.
    const double r = std::sqrt(nearest_d2) + 1e-9;
    std::vector<std::pair<std::uint32_t, double>> ties;
    index.tree->radiusSearch(u.data(), r * r, ties, nanoflann::SearchParams(32, 0, false));
    best_cell = index.cloud.cell_ids[nearest_i];
    best_d2 = nearest_d2;
    for (const auto& [i, d2] : ties) {
      if (index.cloud.cell_ids[i] < best_cell) {
        best_cell = index.cloud.cell_ids[i];
        best_d2 = d2;
      }
    }
  }
  Match match;
  match.cell = cell(best_cell);
  match.distance = std::sqrt(best_d2);
  return match;
}

StoredCell LookupTable::cell(std::uint64_t cell_id) const {
  const std::string sql =
      std::string("SELECT ") + kCellColumns + " FROM cells WHERE job_id = ?1 AND cell_id = ?2";
  StmtPtr s = prepare(impl_->db.get(), impl_->path, sql.c_str());
  sqlite3_bind_int64(s.get(), 1, static_cast<sqlite3_int64>(impl_->job.job_id));
  sqlite3_bind_int64(s.get(), 2, static_cast<sqlite3_int64>(cell_id));
  if (!step(s.get(), impl_->db.get(), impl_->path)) {
    throw LookupError(ErrorKind::kNotFound, impl_->path + ": job " +
                                                std::to_string(impl_->job.job_id) +
                                                " has no cell " + std::to_string(cell_id));
  }
  return read_cell(s.get(), impl_->job.job_id, impl_->job.axes.size(), impl_->path);
}

std::map<std::string, std::string> LookupTable::job_files() const {
  std::map<std::string, std::string> files;
  StmtPtr s = prepare(impl_->db.get(), impl_->path,
                      "SELECT path, content FROM job_files WHERE job_id = ?1 ORDER BY path");
  sqlite3_bind_int64(s.get(), 1, static_cast<sqlite3_int64>(impl_->job.job_id));
  while (step(s.get(), impl_->db.get(), impl_->path)) {
    const void* blob = sqlite3_column_blob(s.get(), 1);
    const int size = sqlite3_column_bytes(s.get(), 1);
    files[column_text(s.get(), 0)] =
        blob ? std::string(static_cast<const char*>(blob), static_cast<std::size_t>(size))
             : std::string();
  }
  return files;
}

void LookupTable::for_each_cell(const std::function<void(const StoredCell&)>& visit) const {
  const std::string sql = std::string("SELECT ") + kCellColumns +
                          " FROM cells WHERE job_id = ?1 ORDER BY cell_id";
  StmtPtr s = prepare(impl_->db.get(), impl_->path, sql.c_str());
  sqlite3_bind_int64(s.get(), 1, static_cast<sqlite3_int64>(impl_->job.job_id));
  while (step(s.get(), impl_->db.get(), impl_->path)) {
    visit(read_cell(s.get(), impl_->job.job_id, impl_->job.axes.size(), impl_->path));
  }
}

}  // namespace trajlut::lookup
