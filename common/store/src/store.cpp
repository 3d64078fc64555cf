#include "trajlut/store/store.h"

#include <stdexcept>

#include "trajlut/common/json.h"
#include "trajlut/proto/convert.h"
#include "trajlut/store/schema.h"

namespace trajlut::store {

namespace {

CellState parse_state(const std::string& s) {
  if (s == "pending") return CellState::kPending;
  if (s == "leased") return CellState::kLeased;
  if (s == "done") return CellState::kDone;
  if (s == "failed") return CellState::kFailed;
  throw std::runtime_error("store: unknown cell state '" + s + "'");
}

int parse_status(const std::string& s) {
  if (s == "converged") return proto::CELL_CONVERGED;
  if (s == "feasible") return proto::CELL_FEASIBLE;
  if (s == "infeasible") return proto::CELL_INFEASIBLE;
  if (s == "failed") return proto::CELL_FAILED;
  return -1;
}

std::string json_of(const google::protobuf::RepeatedField<double>& v) {
  return json_array(v.data(), static_cast<std::size_t>(v.size()));
}

std::vector<double> numbers_of(const std::string& json, const char* column, std::int64_t cell) {
  try {
    return parse_json_numbers(json);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error("store: cells." + std::string(column) + " of cell " +
                             std::to_string(cell) + ": " + e.what());
  }
}

Database open_file(const std::string& path) {
  if (path.empty()) throw std::runtime_error("store: no database path given (--db)");
  try {
    // Readers (trajlut query/export, sqlite3) may hold short read locks: busy timeout 5 s.
    return Database(path, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
  } catch (const SqliteError& e) {
    throw std::runtime_error("cannot open database '" + path + "': " + e.message());
  }
}

int pragma_int(sqlite3* db, const char* sql) {
  Statement s(db, sql);
  if (!s.step()) throw std::runtime_error(std::string("store: no value from ") + sql);
  return static_cast<int>(s.int64(0));
}

// The result columns that store_result and replace_result write (?3: attempt).
constexpr const char* kResultColumns =
    "status=?4, reason=?5, cost=?6, max_violation=?7, "
    "T=?8, n_joints=?9, n_ctrl=?10, coefficients=?11, n_via=?12, t_via=?13, q_via=?14, "
    "base_pose_via=?15, min_signed_distance=?16, iterations=?17, evaluations=?18, "
    "starts=?19, best_start=?20, wall_s=?21, collision_s=?22, gpu_wait_s=?23, "
    "dynamics_s=?24, solver_s=?25, worker=?26, backend=?27, gpu_name=?28, attempt=?3, "
    "n_seeds=?29, stored_at=?30 ";

// Part of schema 1 -> 2: cells.status also admits 'feasible'.  SQLite cannot alter a
// CHECK constraint, so cells is rebuilt (SQLite's documented procedure for
// other table changes): the new table from the stored definition with the
// widened CHECK, every row copied, the old one dropped, its index recreated.
// Nothing references cells, so the foreign keys stay valid throughout.
void migrate_1_to_2(sqlite3* db) {
  std::string sql;
  {
    Statement s(db, "SELECT sql FROM sqlite_master WHERE type='table' AND name='cells'");
    if (!s.step()) throw std::runtime_error("schema 1 without a cells table");
    sql = s.text(0);
  }
  const std::string old_check = "CHECK (status IN ('converged', 'infeasible', 'failed'))";
  const std::string new_check = "CHECK (status IN ('converged', 'feasible', 'infeasible', 'failed'))";
  const std::string old_name = "CREATE TABLE cells (";
  const std::size_t at_check = sql.find(old_check);
  if (sql.rfind(old_name, 0) != 0 || at_check == std::string::npos) {
    throw std::runtime_error("schema 1 with an unexpected cells definition");
  }
  sql.replace(at_check, old_check.size(), new_check);
  sql.replace(0, old_name.size(), "CREATE TABLE cells_v2 (");
  exec(db, sql.c_str());
  exec(db,
       "INSERT INTO cells_v2 SELECT * FROM cells; DROP TABLE cells; "
       "ALTER TABLE cells_v2 RENAME TO cells; "
       "CREATE INDEX cells_by_state ON cells (job_id, state);");
}

}  // namespace

struct Store::Cached {
  explicit Cached(sqlite3* db)
      : begin(db, "BEGIN IMMEDIATE", true),
        commit(db, "COMMIT", true),
        rollback(db, "ROLLBACK", true),
        mark_leased(db, "UPDATE cells SET state='leased', attempts=?3 WHERE job_id=?1 AND cell_id=?2",
                    true),
        return_to_pending(
            db, "UPDATE cells SET state='pending' WHERE job_id=?1 AND cell_id=?2 AND state='leased'",
            true),
        record_loss(db,
                    "UPDATE cells SET losses=losses+1, "
                    "state=CASE WHEN losses+1>=?3 THEN 'failed' ELSE 'pending' END, "
                    "status=CASE WHEN losses+1>=?3 THEN 'failed' ELSE status END, "
                    "reason=CASE WHEN losses+1>=?3 THEN ?4 ELSE reason END, "
                    "stored_at=CASE WHEN losses+1>=?3 THEN ?5 ELSE stored_at END "
                    "WHERE job_id=?1 AND cell_id=?2 AND state='leased' RETURNING state",
                    true),
        store_result(db,
                     (std::string("UPDATE cells SET state='done', ") + kResultColumns +
                      "WHERE job_id=?1 AND cell_id=?2 AND state='leased' AND attempts=?3")
                         .c_str(),
                     true),
        replace_result(db,
                       (std::string("UPDATE cells SET ") + kResultColumns +
                        "WHERE job_id=?1 AND cell_id=?2 AND state='done' AND attempts=?3 "
                        "AND ?4='converged' AND (status IS NOT 'converged' OR ?6 < cost * (1 - ?31))")
                           .c_str(),
                       true),
        set_job_state(db, "UPDATE jobs SET state=?2, finished_at=?3 WHERE job_id=?1", true),
        converged_spline(db,
                         "SELECT T, coefficients FROM cells WHERE job_id=?1 AND cell_id=?2 "
                         "AND state='done' AND status='converged'",
                         true) {}
  Statement begin, commit, rollback;
  Statement mark_leased, return_to_pending, record_loss, store_result, replace_result, set_job_state;
  Statement converged_spline;
};

Store::Cached& Store::hot() {
  // Prepared after the schema exists (the constructor creates it first).
  if (!hot_) hot_ = std::make_unique<Cached>(db_.get());
  return *hot_;
}

const char* to_string(CellState s) {
  switch (s) {
    case CellState::kPending: return "pending";
    case CellState::kLeased: return "leased";
    case CellState::kDone: return "done";
    case CellState::kFailed: return "failed";
  }
  return "pending";
}

Store::Store(const std::string& path) : lock_(path), db_(open_file(path)), path_(path) {
  try {
    // Identify the file before changing anything in it (journal mode included).
    const int version = pragma_int(db_.get(), "PRAGMA user_version");
    const int app_id = pragma_int(db_.get(), "PRAGMA application_id");
    if (version == 0 && pragma_int(db_.get(), "SELECT count(*) FROM sqlite_master") != 0) {
      throw std::runtime_error("has tables but no trajlut schema version: not a trajlut table");
    }
    if (version != 0 && app_id != kApplicationId) {
      throw std::runtime_error("application_id " + std::to_string(app_id) +
                               " is not trajlut's: not a trajlut table");
    }
    if (version > kSchemaVersion) {
      throw std::runtime_error("schema version " + std::to_string(version) +
                               " is newer than this build's (" + std::to_string(kSchemaVersion) +
                               "); use a newer trajlut");
    }
    {
      Statement wal(db_.get(), "PRAGMA journal_mode=WAL");
      if (!wal.step() || wal.text(0) != "wal") {
        throw std::runtime_error("cannot switch to WAL mode");
      }
    }
    // cache_size: 64 MiB of page cache (default 2 MiB); under load the profile
    // was dominated by pread() of cells pages evicted between iterations.
    exec(db_.get(), "PRAGMA synchronous=FULL; PRAGMA foreign_keys=ON; PRAGMA cache_size=-65536;");
    if (version == 0) {
      // Not a Transaction: its cached statements need the schema.  On a throw
      // the catch below closes the connection, which rolls this back.
      exec(db_.get(), "BEGIN IMMEDIATE");
      exec(db_.get(), kSchemaSql);
      exec(db_.get(), kRefinementsSql);
      exec(db_.get(), ("PRAGMA user_version=" + std::to_string(kSchemaVersion)).c_str());
      exec(db_.get(), ("PRAGMA application_id=" + std::to_string(kApplicationId)).c_str());
      exec(db_.get(), "COMMIT");
    } else if (version == 1) {
      // Schema 1 -> 2 in one transaction: its jobs were single-pass tables.
      exec(db_.get(), "BEGIN IMMEDIATE");
      exec(db_.get(),
           "ALTER TABLE jobs ADD COLUMN table_mode TEXT NOT NULL DEFAULT 'single-pass' "
           "CHECK (table_mode IN ('neighbour-consistent', 'single-pass'))");
      migrate_1_to_2(db_.get());  // before refinements, which may refer to cells
      exec(db_.get(), kRefinementsSql);
      exec(db_.get(), ("PRAGMA user_version=" + std::to_string(kSchemaVersion)).c_str());
      exec(db_.get(), "COMMIT");
    }
    remove_unfinished_jobs();
  } catch (const std::exception& e) {
    // db_ closes as the constructor unwinds, which rolls back an unfinished schema.
    throw std::runtime_error("database '" + path + "': " + e.what());
  }
}

Store::~Store() {
  hot_.reset();  // sqlite3_close refuses while statements are unfinalized
}

Store::Transaction::Transaction(Store& store) : store_(store) { store_.hot().begin.run(); }
Store::Transaction::~Transaction() {
  if (done_) return;
  try {
    store_.hot().rollback.run();
  } catch (const std::exception&) {
    // Nothing to roll back (SQLite already did, e.g. after a full disk): the
    // transaction is gone either way, and a destructor must not throw.
  }
}
void Store::Transaction::commit() {
  store_.hot().commit.run();
  done_ = true;
}

int Store::reset_leased() {
  Transaction tx(*this);
  int n = Statement(db_.get(), "UPDATE cells SET state='pending' WHERE state='leased'").run();
  n += Statement(db_.get(), "UPDATE refinements SET state='pending' WHERE state='leased'").run();
  tx.commit();
  return n;
}

std::vector<JobRow> Store::load_jobs() {
  std::vector<JobRow> jobs;
  Statement s(db_.get(),
              "SELECT job_id, name, state, spec_hash, scenario_name, scenario_yaml, n_cells, "
              "created_at, coalesce(finished_at, 0), table_mode FROM jobs ORDER BY job_id");
  while (s.step()) {
    JobRow j;
    j.job_id = s.int64(0);
    j.name = s.text(1);
    j.state = s.text(2);
    j.spec_hash = s.text(3);
    j.scenario.set_name(s.text(4));
    j.scenario.set_yaml(s.text(5));
    j.n_cells = s.int64(6);
    j.created_at = s.real(7);
    j.finished_at = s.real(8);
    j.table_mode = s.text(9);
    jobs.push_back(std::move(j));
  }
  for (JobRow& j : jobs) {
    Statement f(db_.get(), "SELECT path, content FROM job_files WHERE job_id=?1");
    f.bind(1, j.job_id);
    while (f.step()) (*j.scenario.mutable_files())[f.text(0)] = f.text(1);
    Statement a(db_.get(),
                "SELECT name, min, max, points FROM axes WHERE job_id=?1 ORDER BY axis_index");
    a.bind(1, j.job_id);
    while (a.step()) j.axes.push_back({a.text(0), a.real(1), a.real(2), static_cast<int>(a.int64(3))});
  }
  return jobs;
}

std::vector<CellRow> Store::load_cells(std::int64_t job_id) {
  std::vector<CellRow> cells;
  Statement s(db_.get(),
              "SELECT cell_id, state, attempts, losses, params, coalesce(status, ''), coalesce(cost, 0) "
              "FROM cells "
              "WHERE job_id=?1 ORDER BY cell_id");
  s.bind(1, job_id);
  while (s.step()) {
    CellRow c;
    c.cell_id = s.int64(0);
    c.state = parse_state(s.text(1));
    c.attempts = static_cast<int>(s.int64(2));
    c.losses = static_cast<int>(s.int64(3));
    c.params = numbers_of(s.text(4), "params", c.cell_id);
    c.status = parse_status(s.text(5));
    c.cost = s.real(6);
    cells.push_back(std::move(c));
  }
  return cells;
}

std::vector<RefinementRow> Store::load_refinements(std::int64_t job_id) {
  std::vector<RefinementRow> out;
  Statement s(db_.get(),
              "SELECT cell_id, seed_cell, seed_cost, sweep, state, attempts, losses, coalesce(outcome, '') "
              "FROM refinements WHERE job_id=?1 ORDER BY sweep, cell_id, seed_cell");
  s.bind(1, job_id);
  while (s.step()) {
    RefinementRow r;
    r.cell_id = s.int64(0);
    r.seed_cell = s.int64(1);
    r.seed_cost = s.real(2);
    r.sweep = static_cast<int>(s.int64(3));
    r.state = s.text(4);
    r.attempts = static_cast<int>(s.int64(5));
    r.losses = static_cast<int>(s.int64(6));
    r.outcome = s.text(7);
    out.push_back(std::move(r));
  }
  return out;
}

void Store::add_refinement(std::int64_t job, const RefinementRow& r) {
  Statement s(db_.get(),
              "INSERT OR IGNORE INTO refinements (job_id, cell_id, seed_cell, seed_cost, sweep, state) "
              "VALUES (?1, ?2, ?3, ?4, ?5, 'pending')");
  s.bind(1, job).bind(2, r.cell_id).bind(3, r.seed_cell).bind(4, r.seed_cost).bind(5, r.sweep).run();
}

void Store::lease_refinement(std::int64_t job, const RefinementRow& r, int attempt) {
  Statement s(db_.get(),
              "UPDATE refinements SET state='leased', attempts=attempts+1 "
              "WHERE job_id=?1 AND cell_id=?2 AND seed_cell=?3 AND seed_cost=?4");
  s.bind(1, job).bind(2, r.cell_id).bind(3, r.seed_cell).bind(4, r.seed_cost);
  if (s.run() != 1) throw std::runtime_error("store: no refinement of cell " + std::to_string(r.cell_id));
  Statement c(db_.get(), "UPDATE cells SET attempts=?3 WHERE job_id=?1 AND cell_id=?2 AND state='done'");
  c.bind(1, job).bind(2, r.cell_id).bind(3, attempt);
  if (c.run() != 1) throw std::runtime_error("store: refined cell " + std::to_string(r.cell_id) + " is not done");
}

bool Store::release_refinement(std::int64_t job, const RefinementRow& r, bool lost, int max_losses) {
  Statement s(db_.get(),
              "UPDATE refinements SET losses=losses+?5, "
              "state=CASE WHEN losses+?5>=?6 THEN 'done' ELSE 'pending' END, "
              "outcome=CASE WHEN losses+?5>=?6 THEN 'abandoned' ELSE outcome END "
              "WHERE job_id=?1 AND cell_id=?2 AND seed_cell=?3 AND seed_cost=?4 AND state='leased' "
              "RETURNING state");
  s.bind(1, job).bind(2, r.cell_id).bind(3, r.seed_cell).bind(4, r.seed_cost).bind(5, lost ? 1 : 0)
      .bind(6, max_losses);
  bool abandoned = false;
  if (s.step()) abandoned = s.text(0) == "done";
  s.reset();
  return abandoned;
}

void Store::finish_refinement(std::int64_t job, const RefinementRow& r, const std::string& outcome,
                              const proto::CellResult* solved) {
  Statement s(db_.get(),
              "UPDATE refinements SET state='done', outcome=?5, starts=?6, iterations=?7, evaluations=?8, wall_s=?9 "
              "WHERE job_id=?1 AND cell_id=?2 AND seed_cell=?3 AND seed_cost=?4");
  s.bind(1, job).bind(2, r.cell_id).bind(3, r.seed_cell).bind(4, r.seed_cost).bind(5, outcome);
  if (solved) {
    s.bind(6, solved->starts()).bind(7, solved->iterations()).bind(8, solved->evaluations()).bind(9, solved->time().wall_s());
  } else {
    s.bind_null(6).bind_null(7).bind_null(8).bind_null(9);
  }
  s.run();
}

std::optional<std::int64_t> Store::find_running_job(const std::string& spec_hash) {
  Statement s(db_.get(),
              "SELECT job_id FROM jobs WHERE spec_hash=?1 AND state!='cancelled' "
              "ORDER BY job_id DESC LIMIT 1");
  s.bind(1, spec_hash);
  if (s.step()) return s.int64(0);
  return std::nullopt;
}

void Store::remove_unfinished_jobs() {
  Transaction tx(*this);
  for (const char* sql :
       {"DELETE FROM cells WHERE job_id IN (SELECT job_id FROM jobs WHERE n_cells=0)",
        "DELETE FROM axes WHERE job_id IN (SELECT job_id FROM jobs WHERE n_cells=0)",
        "DELETE FROM job_files WHERE job_id IN (SELECT job_id FROM jobs WHERE n_cells=0)",
        "DELETE FROM jobs WHERE n_cells=0"}) {
    Statement(db_.get(), sql).run();
  }
  tx.commit();
}

std::int64_t Store::create_job(const NewJob& job, double now) {
  Transaction tx(*this);
  const std::int64_t job_id = insert_job(job, static_cast<std::int64_t>(job.cell_params.size()), now);
  insert_cells(job_id, 0, job.cell_params);
  tx.commit();
  return job_id;
}

std::int64_t Store::begin_job(const NewJob& job, double now) {
  Transaction tx(*this);
  const std::int64_t job_id = insert_job(job, 0, now);
  tx.commit();
  return job_id;
}

void Store::finish_job(std::int64_t job, std::int64_t n_cells) {
  Statement s(db_.get(), "UPDATE jobs SET n_cells=?2 WHERE job_id=?1");
  s.bind(1, job).bind(2, n_cells).run();
}

void Store::insert_cells(std::int64_t job_id, std::int64_t first_cell,
                         const std::vector<std::vector<double>>& params) {
  Statement cell(db_.get(),
                 "INSERT INTO cells (job_id, cell_id, params, state) VALUES (?1, ?2, ?3, 'pending')");
  for (std::size_t i = 0; i < params.size(); ++i) {
    cell.bind(1, job_id).bind(2, first_cell + static_cast<std::int64_t>(i))
        .bind(3, json_array(params[i])).run();
  }
}

std::int64_t Store::insert_job(const NewJob& job, std::int64_t n_cells, double now) {
  Statement ins(db_.get(),
                "INSERT INTO jobs (name, state, spec_hash, scenario_name, scenario_yaml, n_axes, "
                "n_cells, created_at, table_mode) VALUES (?1, 'running', ?2, ?3, ?4, ?5, ?6, ?7, ?8)");
  ins.bind(1, job.name)
      .bind(2, job.spec_hash)
      .bind(3, job.scenario.name())
      .bind(4, job.scenario.yaml())
      .bind(5, static_cast<std::int64_t>(job.axes.size()))
      .bind(6, n_cells)
      .bind(7, now)
      .bind(8, job.table_mode)
      .run();
  const std::int64_t job_id = sqlite3_last_insert_rowid(db_.get());
  Statement file(db_.get(), "INSERT INTO job_files (job_id, path, content) VALUES (?1, ?2, ?3)");
  for (const auto& [path, content] : job.scenario.files()) {
    file.bind(1, job_id).bind(2, path).bind_blob(3, content).run();
  }
  Statement axis(db_.get(),
                 "INSERT INTO axes (job_id, axis_index, name, min, max, points) "
                 "VALUES (?1, ?2, ?3, ?4, ?5, ?6)");
  for (std::size_t i = 0; i < job.axes.size(); ++i) {
    const AxisRow& a = job.axes[i];
    axis.bind(1, job_id).bind(2, static_cast<std::int64_t>(i)).bind(3, a.name).bind(4, a.min)
        .bind(5, a.max).bind(6, a.points).run();
  }
  return job_id;
}

void Store::mark_leased(std::int64_t job, std::int64_t cell, int attempt) {
  Statement& s = hot().mark_leased;
  s.bind(1, job).bind(2, cell).bind(3, attempt);
  if (s.run() != 1) throw std::runtime_error("store: no cell " + std::to_string(cell));
}

void Store::return_to_pending(std::int64_t job, std::int64_t cell) {
  Statement& s = hot().return_to_pending;
  s.bind(1, job).bind(2, cell).run();
}

bool Store::record_loss(std::int64_t job, std::int64_t cell, int max_losses,
                        const std::string& reason, double now) {
  Statement& s = hot().record_loss;
  s.bind(1, job).bind(2, cell).bind(3, max_losses).bind(4, reason).bind(5, now);
  bool failed = false;
  if (s.step()) failed = s.text(0) == "failed";
  s.reset();
  return failed;
}

namespace {

void bind_result(Statement& s, std::int64_t job, std::int64_t cell, int attempt, const proto::CellResult& r,
                 const ResultMeta& meta, double now) {
  s.bind(1, job).bind(2, cell).bind(3, attempt)
      .bind(4, std::string(proto::status_name(r.status())))
      .bind(5, r.reason())
      .bind(6, r.cost())
      .bind(7, r.max_violation())
      .bind(8, r.t())
      .bind(9, r.n_joints())
      .bind(10, r.n_ctrl())
      .bind(11, json_of(r.coefficients()))
      .bind(12, r.n_via())
      .bind(13, json_of(r.t_via()))
      .bind(14, json_of(r.q_via()))
      .bind(15, json_of(r.base_pose_via()))
      .bind(16, r.min_signed_distance())
      .bind(17, r.iterations())
      .bind(18, r.evaluations())
      .bind(19, r.starts())
      .bind(20, r.best_start())
      .bind(21, r.time().wall_s())
      .bind(22, r.time().collision_s())
      .bind(23, r.time().gpu_wait_s())
      .bind(24, r.time().dynamics_s())
      .bind(25, r.time().solver_s())
      .bind(26, meta.worker)
      .bind(27, meta.backend)
      .bind(28, meta.gpu_name)
      .bind(29, meta.n_seeds)
      .bind(30, now);
}

}  // namespace

bool Store::store_result(std::int64_t job, std::int64_t cell, int attempt,
                         const proto::CellResult& r, const ResultMeta& meta, double now) {
  Statement& s = hot().store_result;
  bind_result(s, job, cell, attempt, r, meta, now);
  return s.run() == 1;
}

bool Store::replace_result(std::int64_t job, std::int64_t cell, int attempt, const proto::CellResult& r,
                           const ResultMeta& meta, double now, double improvement) {
  Statement& s = hot().replace_result;
  bind_result(s, job, cell, attempt, r, meta, now);
  s.bind(31, improvement);
  return s.run() == 1;
}

void Store::set_job_state(std::int64_t job, const std::string& state, double finished_at) {
  Statement& s = hot().set_job_state;
  s.bind(1, job).bind(2, state);
  if (finished_at > 0) {
    s.bind(3, finished_at);
  } else {
    s.bind_null(3);
  }
  s.run();
}

std::vector<std::pair<std::int64_t, trajlut::Seed>> Store::converged_splines(
    std::int64_t job, const std::vector<std::int64_t>& cells) {
  std::vector<std::pair<std::int64_t, trajlut::Seed>> out;
  Statement& s = hot().converged_spline;
  for (const std::int64_t c : cells) {
    s.bind(1, job).bind(2, c);
    if (s.step()) {
      trajlut::Seed seed;
      seed.T = s.real(0);
      seed.coefficients = numbers_of(s.text(1), "coefficients", c);
      out.emplace_back(c, std::move(seed));
    }
    s.reset();
  }
  return out;
}

}  // namespace trajlut::store
