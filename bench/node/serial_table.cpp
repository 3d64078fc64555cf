// trajlut-node-serial: the serial baseline of the node benchmark, written as a table.
//
//   trajlut-node-serial SCENARIO --db OUT.sqlite [--cells N] [--time-cap S] [--gpu] [--starts K]
//                       [--threads P]
//
// One process, one thread (unless --threads), cold starts (planner::SolverConfig::use_seeds = false: the same as
// `trajlut solve --baseline`, the thesis's "original serial planner"), CPU collision unless
// --gpu (GPU double precision, same cold starts: the GPU-vs-CPU agreement run).  It solves N
// cells spread evenly over the scenario's grid, id_i = round(i (n_cells - 1) / (N - 1)) — the
// same formula as trajlut-bench-planner, so its `agree --cells M` cells are a subset whenever
// (N - 1) is a multiple of (M - 1) — one after the other in an order whose every prefix is itself
// spread over the grid (spread_order: a time-capped run is an unbiased sample, not the grid's
// first part), and stores each result as soon as it is solved, in a new SQLite file with the
// farm's documented schema
// (common/store/include/trajlut/store/schema.h), so trajlut-compare-tables,
// `trajlut export` and sqlite3 read it like a coordinator's table.
//
// The file holds one job with one row per grid cell (as the schema requires); cells outside
// the sample stay 'pending' and the job is 'cancelled' at the end: a subset run never hands
// them out, which is what 'cancelled' means in the farm.  Timestamps: jobs.created_at is taken
// before the solver is built (so a GPU run pays its device set-up), cells.stored_at after each
// commit; cells/hour = results / (last stored_at - created_at).
//
// --time-cap S: no new cell is started once S seconds have passed (the one in progress ends).
// --threads P: P independent solvers (each its own CellSolver, hence its own collision
// evaluator and CUDA stream) take the cells in list order from one shared counter; results are
// stored as they come.  For the GPU-vs-CPU agreement on many cells: every cell is still a cold,
// single-threaded solve, so its result does not depend on P (the baseline's cells/hour does).
#include <CLI/CLI.hpp>
#include <sqlite3.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <atomic>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "trajlut/common/json.h"
#include "trajlut/common/scenario.h"
#include "trajlut/gpu_collision/batch.h"
#include "trajlut/planner/cell_solver.h"
#include "trajlut/store/fnv.h"
#include "trajlut/store/schema.h"
#include "trajlut/store/sqlite.h"

namespace {

using trajlut::CellResult;
using trajlut::CellStatus;
using trajlut::Scenario;
namespace planner = trajlut::planner;
namespace collision = trajlut::collision;

double unix_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// The spec hash a coordinator would store, of the scenario text and its files.  Only an
// identity for this file's job (the coordinator also hashes the grid); nothing compares it
// across files.
std::string scenario_hash(const trajlut::ScenarioSource& src) {
  trajlut::store::Fnv1a64 h;
  h.field(src.yaml);
  for (const auto& [path, content] : src.files) h.field(path).field(content);
  return h.hex();
}

using trajlut::json_array;
using trajlut::store::Database;
using Stmt = trajlut::store::Statement;

Database create_table_file(const std::string& path) {
  if (std::filesystem::exists(path)) {
    throw std::runtime_error(path + ": exists; trajlut-node-serial writes a new table (remove it first)");
  }
  try {
    return Database(path, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
  } catch (const trajlut::store::SqliteError& e) {
    throw std::runtime_error(path + ": cannot create: " + e.message());
  }
}

std::vector<std::int64_t> spread_cells(std::int64_t total, int n) {
  std::vector<std::int64_t> ids;
  n = static_cast<int>(std::min<std::int64_t>(n, total));
  for (int i = 0; i < n; ++i) {
    ids.push_back(n == 1 ? 0 : static_cast<std::int64_t>(std::llround(double(i) * (total - 1) / (n - 1))));
  }
  return ids;
}

// The order the spread cells are solved in: index i of n at position
// bit-reverse(i) (van der Corput), skipping those >= n, so that every prefix
// of the list is itself spread over the whole grid.  Why: a time-capped run
// solves only a prefix, and in grid order a prefix is the grid's first
// part (its first axis below some value), a biased sample of the table.
std::vector<std::size_t> spread_order(std::size_t n) {
  int bits = 0;
  while ((std::size_t{1} << bits) < n) ++bits;
  std::vector<std::size_t> order;
  order.reserve(n);
  for (std::size_t i = 0; i < (std::size_t{1} << bits); ++i) {
    std::size_t r = 0;
    for (int b = 0; b < bits; ++b) r |= ((i >> b) & 1) << (bits - 1 - b);
    if (r < n) order.push_back(r);
  }
  return order;
}

constexpr std::int64_t kJobId = 1;

void write_job(const Database& db, const trajlut::ScenarioSource& src, const Scenario& sc, const std::string& name,
               double created_at) {
  db.exec("PRAGMA application_id = " + std::to_string(trajlut::store::kApplicationId) + ";");
  db.exec("BEGIN IMMEDIATE;");
  db.exec(trajlut::store::kSchemaSql);
  db.exec(trajlut::store::kRefinementsSql);
  db.exec("PRAGMA user_version = " + std::to_string(trajlut::store::kSchemaVersion) + ";");
  Stmt job(db,
               "INSERT INTO jobs (job_id, name, state, spec_hash, scenario_name, scenario_yaml, n_axes, n_cells, "
               "created_at) VALUES (?1, ?2, 'running', ?3, ?4, ?5, ?6, ?7, ?8)");
  job.bind(1, kJobId)
      .bind(2, name)
      .bind(3, scenario_hash(src))
      .bind(4, sc.name)
      .bind(5, src.yaml)
      .bind(6, static_cast<std::int64_t>(sc.axes.size()))
      .bind(7, sc.n_cells())
      .bind(8, created_at)
      .run();
  Stmt file(db, "INSERT INTO job_files (job_id, path, content) VALUES (?1, ?2, ?3)");
  for (const auto& [path, content] : src.files) file.bind(1, kJobId).bind(2, path).bind_blob(3, content).run();
  Stmt axis(db, "INSERT INTO axes (job_id, axis_index, name, min, max, points) VALUES (?1, ?2, ?3, ?4, ?5, ?6)");
  for (std::size_t k = 0; k < sc.axes.size(); ++k) {
    axis.bind(1, kJobId)
        .bind(2, static_cast<std::int64_t>(k))
        .bind(3, sc.axes[k].name)
        .bind(4, sc.axes[k].lo)
        .bind(5, sc.axes[k].hi)
        .bind(6, sc.axes[k].n)
        .run();
  }
  Stmt cell(db, "INSERT INTO cells (job_id, cell_id, params, state) VALUES (?1, ?2, ?3, 'pending')");
  for (std::int64_t id = 0; id < sc.n_cells(); ++id) {
    cell.bind(1, kJobId).bind(2, id).bind(3, json_array(sc.cell_params(id))).run();
  }
  db.exec("COMMIT;");
}

void store_result(const Database& db, std::int64_t cell_id, const CellResult& r, const std::string& worker,
                  const std::string& backend, const std::string& gpu_name) {
  Stmt st(db,
              "UPDATE cells SET state = 'done', attempts = 1, status = ?3, reason = ?4, cost = ?5, "
              "max_violation = ?6, T = ?7, n_joints = ?8, n_ctrl = ?9, coefficients = ?10, n_via = ?11, "
              "t_via = ?12, q_via = ?13, base_pose_via = ?14, min_signed_distance = ?15, iterations = ?16, "
              "evaluations = ?17, starts = ?18, best_start = ?19, wall_s = ?20, collision_s = ?21, "
              "gpu_wait_s = ?22, dynamics_s = ?23, solver_s = ?24, worker = ?25, backend = ?26, gpu_name = ?27, "
              "attempt = 1, n_seeds = 0, stored_at = ?28 WHERE job_id = ?1 AND cell_id = ?2");
  st.bind(1, kJobId)
      .bind(2, cell_id)
      .bind(3, trajlut::to_string(r.status))
      .bind(4, r.reason)
      .bind(5, r.cost)
      .bind(6, r.max_violation)
      .bind(7, r.T)
      .bind(8, r.n_joints)
      .bind(9, r.n_ctrl)
      .bind(10, json_array(r.coefficients))
      .bind(11, r.n_via)
      .bind(12, json_array(r.t_via))
      .bind(13, json_array(r.q_via))
      .bind(14, json_array(r.base_pose_via))
      .bind(15, r.min_signed_distance)
      .bind(16, r.iterations)
      .bind(17, r.evaluations)
      .bind(18, r.starts)
      .bind(19, r.best_start)
      .bind(20, r.time.wall_s)
      .bind(21, r.time.collision_s)
      .bind(22, r.time.gpu_wait_s)
      .bind(23, r.time.dynamics_s)
      .bind(24, r.time.solver_s)
      .bind(25, worker)
      .bind(26, backend)
      .bind(27, gpu_name)
      .bind(28, unix_now())
      .run();
}

int run(const std::string& path, const std::string& db_path, int n_cells, double time_cap_s, bool gpu, int starts,
        int threads) {
  const double created_at = unix_now();
  const trajlut::ScenarioSource src = trajlut::read_scenario_source(path);
  auto sc = std::make_shared<const Scenario>(trajlut::parse_scenario(src));
  if (gpu && !collision::cuda_available()) {
    std::fprintf(stderr, "trajlut-node-serial: --gpu: no usable CUDA device in this build/host\n");
    return 1;
  }
  planner::SolverConfig config;
  config.use_seeds = false;  // cold starts: the serial baseline
  config.max_starts = starts;
  config.backend = gpu ? collision::Backend::kCuda : collision::Backend::kCpu;
  config.precision = collision::Precision::kDouble;
  // One solver per thread, all built before the clock's first cell (a GPU run pays its device
  // set-up inside created_at .. first stored_at, as a single thread does).
  std::vector<std::unique_ptr<planner::CellSolver>> solvers;
  for (int t = 0; t < threads; ++t) solvers.push_back(std::make_unique<planner::CellSolver>(sc, config));
  const std::string backend = gpu ? "cuda" : "cpu";
  const std::string gpu_name = gpu ? collision::cuda_device_name() : "";
  char host[256] = {};
  ::gethostname(host, sizeof host - 1);
  const std::string worker = std::string("serial:") + host + ":" + std::to_string(::getpid());

  std::vector<std::int64_t> ids;
  {
    const auto spread = spread_cells(sc->n_cells(), n_cells);
    for (const std::size_t i : spread_order(spread.size())) ids.push_back(spread[i]);
  }
  const Database db = create_table_file(db_path);
  char name[160];
  std::snprintf(name, sizeof name, "serial %s cold starts, %zu of %lld cells, %d thread%s", backend.c_str(),
                ids.size(), static_cast<long long>(sc->n_cells()), threads, threads == 1 ? "" : "s");
  write_job(db, src, *sc, name, created_at);

  std::printf("# %s -> %s: %s, %zu cells spread over %lld, time cap %.0f s\n", path.c_str(), db_path.c_str(), name,
              ids.size(), static_cast<long long>(sc->n_cells()), time_cap_s);
  std::printf("%6s %-10s %10s %7s %8s %8s %8s %8s %8s\n", "cell", "status", "cost", "T", "wall", "coll", "gpuw", "dyn",
              "solver");
  const auto t0 = std::chrono::steady_clock::now();
  std::atomic<std::size_t> next{0};
  std::atomic<int> solved{0};
  std::atomic<bool> capped{false};
  std::mutex store_mutex;  // one SQLite connection, one printer
  std::string error;       // first exception of any thread (under store_mutex)
  auto work = [&](planner::CellSolver& solver) {
    try {
      for (std::size_t k = next++; k < ids.size(); k = next++) {
        const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (time_cap_s > 0 && elapsed >= time_cap_s) {
          capped = true;
          return;
        }
        const CellResult r = solver.solve(sc->cell_params(ids[k]), {});
        const std::lock_guard<std::mutex> lock(store_mutex);
        store_result(db, ids[k], r, worker, backend, gpu_name);
        ++solved;
        std::printf("%6lld %-10s %10.5g %7.3f %8.3f %8.3f %8.3f %8.3f %8.3f\n", static_cast<long long>(ids[k]),
                    trajlut::to_string(r.status), r.cost, r.T, r.time.wall_s, r.time.collision_s, r.time.gpu_wait_s,
                    r.time.dynamics_s, r.time.solver_s);
        std::fflush(stdout);
      }
    } catch (const std::exception& e) {
      const std::lock_guard<std::mutex> lock(store_mutex);
      if (error.empty()) error = e.what();
      next = ids.size();  // the others stop after their current cell
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work, std::ref(*solvers[t]));
  work(*solvers[0]);
  for (auto& th : pool) th.join();
  if (!error.empty()) throw std::runtime_error(error);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (capped) {
    std::printf("# time cap reached after %.0f s: %zu of %zu cells not solved\n", time_cap_s,
                ids.size() - static_cast<std::size_t>(solved.load()), ids.size());
  }
  Stmt fin(db, "UPDATE jobs SET state = 'cancelled', finished_at = ?2 WHERE job_id = ?1");
  fin.bind(1, kJobId).bind(2, unix_now()).run();
  std::printf("# %d cells solved in %.1f s\n", solved.load(), wall);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"trajlut-node-serial: the serial baseline (one thread, cold starts) written as a table"};
  std::string path, db;
  int n_cells = 16, starts = -1, threads = 1;
  double time_cap_s = 0;
  bool gpu = false;
  app.add_option("scenario", path, "Scenario YAML")->required();
  app.add_option("--db", db, "New SQLite file to write (must not exist)")->required();
  app.add_option("--cells", n_cells, "Cells spread evenly over the grid")->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--time-cap", time_cap_s, "Start no new cell after this many seconds (0: no cap)")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--gpu", gpu, "GPU collision (double), same cold starts");
  app.add_option("--starts", starts, "Initial guesses per cell (default: the scenario's)")->check(CLI::PositiveNumber);
  app.add_option("--threads", threads, "Independent solver threads taking the cells in turn (default 1: the baseline)")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    return run(path, db, n_cells, time_cap_s, gpu, starts, threads);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "trajlut-node-serial: error: %s\n", e.what());
    return 1;
  }
}
