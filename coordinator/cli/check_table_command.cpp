#include "check_table_command.h"

#include <sqlite3.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "exit_codes.h"
#include "trajlut/common/json.h"
#include "trajlut/common/scenario.h"
#include "trajlut/coordinator/job_grid.h"
#include "trajlut/planner/cell_solver.h"
#include "trajlut/store/schema.h"
#include "trajlut/store/sqlite.h"

namespace trajlut::cli {
namespace {

// A cell counts as improvable when a neighbour's solution converges there to
// a cost lower than the stored one by more than this share (the refinement
// tolerance of the coordinator's neighbour-consistent tables).
constexpr double kImprovement = 1e-3;

struct CheckOptions {
  std::string db;
  std::int64_t job_id = 0;
  int sample = 100;
  int threads = 0;
  bool json = false;
};

struct StoredCell {
  std::vector<double> params;
  bool converged = false;
  double cost = 0;
  Seed spline;
};

struct StoredJob {
  std::int64_t job_id = 0;
  std::shared_ptr<const Scenario> scenario;
  std::vector<int> points;
  std::vector<StoredCell> cells;  // index = cell id
};

StoredJob load(const std::string& path, std::int64_t job_id) {
  const store::Database db = [&path] {
    try {
      return store::Database(path, SQLITE_OPEN_READONLY);
    } catch (const store::SqliteError& e) {
      throw CliError(Exit::kNotFound, path + ": cannot open read-only: " + e.message());
    }
  }();
  {
    store::Statement v(db, "PRAGMA user_version");
    const std::int64_t version = v.step() ? v.int64(0) : 0;
    if (version != store::kSchemaVersion) {
      throw CliError(Exit::kUsage, path + ": schema version " + std::to_string(version) + ", this trajlut reads " +
                                       std::to_string(store::kSchemaVersion));
    }
  }
  StoredJob job;
  if (job_id == 0) {
    store::Statement q(db, "SELECT MAX(job_id) FROM jobs");
    if (!q.step() || q.is_null(0)) throw CliError(Exit::kNotFound, path + ": holds no job");
    job_id = q.int64(0);
  }
  job.job_id = job_id;
  ScenarioSource source;
  {
    store::Statement q(db, "SELECT scenario_name, scenario_yaml FROM jobs WHERE job_id = ?1");
    q.bind(1, job_id);
    if (!q.step()) throw CliError(Exit::kNotFound, path + ": no job " + std::to_string(job_id));
    source.path = q.text(0);
    source.yaml = q.text(1);
  }
  {
    store::Statement q(db, "SELECT path, content FROM job_files WHERE job_id = ?1");
    q.bind(1, job_id);
    while (q.step()) source.files[q.text(0)] = q.text(1);
  }
  job.scenario = std::make_shared<const Scenario>(parse_scenario(source));
  {
    store::Statement q(db, "SELECT points FROM axes WHERE job_id = ?1 ORDER BY axis_index");
    q.bind(1, job_id);
    while (q.step()) job.points.push_back(q.int32(0));
  }
  store::Statement q(db,
                     "SELECT cell_id, params, coalesce(status, ''), coalesce(cost, 0), coalesce(T, 0), "
                     "coalesce(coefficients, '[]') FROM cells WHERE job_id = ?1 ORDER BY cell_id");
  q.bind(1, job_id);
  while (q.step()) {
    StoredCell c;
    c.params = parse_json_numbers(q.text(1));
    c.converged = q.text(2) == "converged";
    c.cost = q.real(3);
    if (c.converged) {
      c.spline.T = q.real(4);
      c.spline.coefficients = parse_json_numbers(q.text(5));
    }
    job.cells.push_back(std::move(c));
  }
  return job;
}

struct Finding {
  std::int64_t cell = 0;
  int neighbours = 0;        // converged neighbours re-solved from
  double best_cost = 0;      // lowest converged cost from a neighbour's solution (stored cost if none)
  std::int64_t best_from = -1;
  double iterations = 0, wall_s = 0;
};

void run_check(const CheckOptions& o) {
  const StoredJob job = load(o.db, o.job_id);
  const coordinator::Grid grid(job.points);
  if (grid.n_cells() != static_cast<std::int64_t>(job.cells.size())) {
    throw CliError(Exit::kRuntime, o.db + ": job " + std::to_string(job.job_id) + " has an inconsistent cell count");
  }
  std::vector<std::int64_t> converged;
  for (std::size_t c = 0; c < job.cells.size(); ++c) {
    if (job.cells[c].converged) converged.push_back(static_cast<std::int64_t>(c));
  }
  // Evenly spaced over the converged cells in cell order: the same sample every run.
  std::vector<std::int64_t> sample;
  const std::size_t n = std::min(converged.size(), static_cast<std::size_t>(std::max(0, o.sample)));
  for (std::size_t i = 0; i < n; ++i) sample.push_back(converged[i * converged.size() / n]);

  std::vector<Finding> findings(sample.size());
  std::atomic<std::size_t> next{0};
  std::mutex error_mutex;
  std::string error;
  const auto work = [&] {
    try {
      planner::CellSolver solver(job.scenario, planner::SolverConfig{});
      for (std::size_t i = next++; i < sample.size(); i = next++) {
        Finding& f = findings[i];
        f.cell = sample[i];
        const StoredCell& cell = job.cells[f.cell];
        f.best_cost = cell.cost;
        for (const coordinator::Grid::AxisRay& ray : grid.rays(f.cell)) {
          if (ray.near < 0 || !job.cells[ray.near].converged) continue;
          ++f.neighbours;
          const CellResult r = solver.solve(cell.params, {job.cells[ray.near].spline}, planner::StartPolicy::kSeedsOnly);
          f.iterations += r.iterations;
          f.wall_s += r.time.wall_s;
          if (r.status == CellStatus::kConverged && r.cost < f.best_cost) {
            f.best_cost = r.cost;
            f.best_from = ray.near;
          }
        }
      }
    } catch (const std::exception& e) {
      const std::lock_guard<std::mutex> lock(error_mutex);
      error = e.what();
    }
  };
  const int threads = o.threads > 0 ? o.threads : std::max(1u, std::thread::hardware_concurrency());
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) pool.emplace_back(work);
  for (std::thread& t : pool) t.join();
  if (!error.empty()) throw CliError(Exit::kRuntime, "check-table: " + error);

  int improvable = 0, resolves = 0;
  double worst = 0, iterations = 0, wall = 0;
  Json cells = Json::array();
  for (const Finding& f : findings) {
    const double stored = job.cells[f.cell].cost;
    const double gain = stored > 0 ? 1 - f.best_cost / stored : 0;
    const bool improves = f.best_from >= 0 && f.best_cost < stored * (1 - kImprovement);
    if (improves) ++improvable;
    worst = std::max(worst, gain);
    resolves += f.neighbours;
    iterations += f.iterations;
    wall += f.wall_s;
    if (improves) {
      cells.push_back({{"cell", f.cell}, {"stored_cost", stored}, {"best_cost", f.best_cost}, {"from", f.best_from}});
    }
  }
  const double share = sample.empty() ? 0 : 100.0 * improvable / static_cast<double>(sample.size());
  if (o.json) {
    const Json doc = {{"db", o.db},
                      {"job_id", job.job_id},
                      {"converged", converged.size()},
                      {"sampled", sample.size()},
                      {"resolves", resolves},
                      {"improvable", improvable},
                      {"improvable_pct", share},
                      {"tolerance", kImprovement},
                      {"max_improvement", worst},
                      {"iterations_per_resolve", resolves ? iterations / resolves : 0.0},
                      {"wall_s_per_resolve", resolves ? wall / resolves : 0.0},
                      {"improvable_cells", cells}};
    std::cout << doc.dump() << "\n";
    return;
  }
  std::printf("job %lld: %zu of %zu converged cells sampled, %d re-solves from converged neighbours' solutions\n",
              static_cast<long long>(job.job_id), sample.size(), converged.size(), resolves);
  std::printf("improvable by more than %.1f%%: %d cells (%.1f%%); largest improvement %.2f%%\n", 100 * kImprovement,
              improvable, share, 100 * worst);
  for (const Json& c : cells) {
    std::printf("  cell %lld: stored cost %.6g, from cell %lld's solution %.6g\n", c["cell"].get<long long>(),
                c["stored_cost"].get<double>(), c["from"].get<long long>(), c["best_cost"].get<double>());
  }
}

}  // namespace

void add_check_table_command(CLI::App& app) {
  auto o = std::make_shared<CheckOptions>();
  CLI::App* sub = app.add_subcommand(
      "check-table", "Consistency of a table: re-solve sampled cells from their neighbours' solutions");
  sub->add_option("--db", o->db, "The table (SQLite, opened read-only)")->required()->check(CLI::ExistingFile);
  sub->add_option("--job", o->job_id, "Job id (default: the highest)")->check(CLI::PositiveNumber);
  sub->add_option("--sample", o->sample, "Converged cells to check, evenly spaced over the grid (default 100)")
      ->check(CLI::Range(1, 100000000));
  sub->add_option("--threads", o->threads, "Solver threads (default: every core)")->check(CLI::Range(0, 4096));
  sub->add_flag("--json", o->json, "One JSON object instead of text");
  sub->footer(
      "Each sampled converged cell is solved again from every converged axis neighbour's stored\n"
      "solution (that solution alone, CPU collision); the cell is improvable when one of them\n"
      "converges to a cost lower than the stored one by more than 0.1%. A neighbour-consistent\n"
      "table (trajlut run's default) has none up to the solver's determinism.\n\n"
      "Example:\n"
      "  trajlut check-table --db catch.sqlite --sample 300\n");
  sub->callback([o] { run_check(*o); });
}

}  // namespace trajlut::cli
