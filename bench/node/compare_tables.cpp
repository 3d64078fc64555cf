// trajlut-compare-tables: do two tables hold the same local optima, and how fast were they made?
//
//   trajlut-compare-tables A.sqlite B.sqlite [--job-a ID] [--job-b ID] [--json | --summary] [--cells]
//                          [--label-a TEXT] [--label-b TEXT]
//
// Reads both files read-only through the documented schema (PRAGMA user_version = kSchemaVersion,
// common/store/include/trajlut/store/schema.h).  Default job: the highest job_id in
// each file.  Cells are matched by their parameter values (not by cell_id: the two tables may
// use different grids, e.g. a sub-grid), which must agree within 1e-9 absolute per axis (the
// values come from the same lo + (hi - lo) i / (n - 1) formula and are stored as text that
// parses back to the same double, so equal cells match exactly; 1e-9 only absorbs a grid written by hand).
//
// A common cell is one with a stored result (cells.status not NULL) in both tables.  Verdicts:
//   same optimum     both converged, |cost_A - cost_B| <= 1e-6 max(|cost_A|, |cost_B|) (a zero
//                    cost on both sides counts as equal), the same n_via and n_joints, and every
//                    via-point joint position within 1e-4 rad (max over via points and joints);
//                    1e-6 is the solver's ftol_rel, 1e-4 rad (0.006 deg) is far below anything a
//                    controller tracks, so two results inside both are one optimum;
//   other optimum    both converged, outside either tolerance;
//   same status      both infeasible, or both failed (no optimum to compare);
//   status differs   one converged and the other not, or infeasible vs failed.
// Throughput per table: results / (last stored_at - jobs.created_at) x 3600 cells/hour (start-up
// and the job's tail included); "steady": the results stored strictly after the 10th and up to
// the 90th percentile of stored_at, over that span (start-up and tail excluded; needs >= 10
// results, else reported as 0); the mean per-cell time split (wall, collision, gpu wait,
// dynamics, solver) over its results; and the per-cell work: starts, iterations (gradient
// evaluations), evaluations and ms of wall time per iteration, for all results and separately
// for the cells solved with neighbour seeds (n_seeds > 0) and without (cold): seconds per cell
// rise either with more work per cell (starts, iterations) or with slower iterations (busy
// cores, hyperthreads), and these columns tell which.
// Of the "other optimum" cells, those within the solver's stopping accuracy (cost 1e-4 relative,
// every via-point joint within 3e-2 rad) are counted apart: SLSQP stops when the cost changes by
// less than ftol_rel between iterates, not when it is within ftol_rel of the optimum, so two runs
// into one basin end apart.  Measured (trajlut-bench-planner seeds, capture.yaml at 5 points per
// axis, 78 neighbour-seeded runs of 6 cells against each cell's cold result): runs ending in the
// cold result's basin were 1e-8..1e-4 relative in cost and 1e-4..2.7e-2 rad from it; runs ending
// elsewhere were >= 1.5e-3 in cost (most >= 8e-2 and 0.2-3 rad).  The strict verdict stays the
// headline; this count says how much of "other optimum" is stopping accuracy, not another basin.
// Cost ratios B / A (the table against its baseline) over the cells converged in both: median,
// p90, p99 (nearest rank), max, and the share of cells above 1.001, 1.1 and 1.5.
// Refinement work (a neighbour-consistent table's re-solves, from its refinements table) is
// reported per table apart from the cells' rows, which hold only the solve whose result is stored.
// Cost of B against A among cells converged in both: how often B's cost is lower / higher than
// A's by more than the 1e-6 relative tolerance (a seeded table may settle in another local
// optimum, better or worse).
// The summary's ceiling, where B used seeds: the ratio B would reach if its converged cells cost
// nothing (B's throughput ratio x its solver threads' time over the part in cells that did not
// converge).
// Those cells run every start to NLopt's stop whatever their seeds, so a target above the
// ceiling cannot be reached by making converged cells cheaper.
// Exit code: 0 when the comparison ran (whatever it found), 1 on bad input.
#include <CLI/CLI.hpp>
#include <sqlite3.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "trajlut/common/json.h"
#include "trajlut/store/schema.h"
#include "trajlut/store/sqlite.h"

namespace {

using trajlut::Json;

using trajlut::store::kSchemaVersion;
constexpr double kParamTol = 1e-9;    // see the header comment
constexpr double kCostRelTol = 1e-6;  // the solver's ftol_rel
constexpr double kJointTol = 1e-4;    // rad
constexpr double kNearCostRelTol = 1e-4;  // the solver's stopping accuracy, see the header comment
constexpr double kNearJointTol = 3e-2;    // rad

// A JSON array column -> numbers ('' for NULL); a corrupt table is an error, not skipped.
std::vector<double> numbers(const trajlut::store::Statement& q, int col, const std::string& what) {
  if (q.is_null(col)) return {};
  try {
    return trajlut::parse_json_numbers(q.text(col));
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(what + ": " + e.what());
  }
}

struct Cell {
  std::int64_t cell_id = 0;
  std::vector<double> params;
  std::string state;
  bool has_result = false;
  std::string status, reason, worker, backend;
  double cost = 0, T = 0, max_violation = 0;
  int n_joints = 0, n_via = 0, n_seeds = 0;
  int starts = 0, iterations = 0, evaluations = 0;
  std::vector<double> q_via;
  double wall = 0, collision = 0, gpu_wait = 0, dynamics = 0, solver = 0, stored_at = 0;
};

struct Table {
  std::string path, job_name, scenario_name, gpu_name;
  std::int64_t job_id = 0, n_cells = 0;
  double created_at = 0;
  std::vector<std::string> axes;
  std::vector<Cell> cells;
  // Derived.
  std::map<std::string, int> status_counts, backend_counts;
  int n_results = 0, n_seeded = 0, n_workers = 0;
  double first_stored = 0, last_stored = 0, cells_per_hour = 0, steady_cells_per_hour = 0;
  double mean_wall = 0, mean_collision = 0, mean_gpu_wait = 0, mean_dynamics = 0, mean_solver = 0;
  struct Work {
    int n = 0;
    double starts = 0, iterations = 0, evaluations = 0, wall = 0;  // sums, then means
    double ms_per_iteration = 0;  // total wall / total iterations
    void add(const Cell& c) {
      ++n;
      starts += c.starts;
      iterations += c.iterations;
      evaluations += c.evaluations;
      wall += c.wall;
    }
    void finish() {
      ms_per_iteration = iterations > 0 ? 1000.0 * wall / iterations : 0;
      if (n == 0) return;
      starts /= n;
      iterations /= n;
      evaluations /= n;
      wall /= n;
    }
  };
  Work work_all, work_seeded, work_cold;
  Work work_not_converged;  // cells that ended infeasible or failed: all their starts ran
  // Refinements solved (outcome improved or kept): count and sums.
  int refinements = 0, improvements = 0;
  double refine_starts = 0, refine_iterations = 0, refine_wall = 0;
};

using Query = trajlut::store::Statement;

Table load(const std::string& path, std::int64_t job_id) {
  const trajlut::store::Database db = [&path] {
    try {
      return trajlut::store::Database(path, SQLITE_OPEN_READONLY);
    } catch (const trajlut::store::SqliteError& e) {
      throw std::runtime_error(path + ": cannot open read-only: " + e.message());
    }
  }();
  {
    Query v(db, "PRAGMA user_version");
    const std::int64_t version = v.step() ? v.int64(0) : 0;
    if (version != kSchemaVersion) {
      throw std::runtime_error(path + ": schema version " + std::to_string(version) + ", this tool reads version " +
                               std::to_string(kSchemaVersion));
    }
  }
  Table t;
  t.path = path;
  if (job_id == 0) {
    Query q(db, "SELECT MAX(job_id) FROM jobs");
    if (!q.step() || q.is_null(0)) throw std::runtime_error(path + ": holds no job");
    job_id = q.int64(0);
  }
  {
    Query q(db, "SELECT name, scenario_name, n_cells, created_at FROM jobs WHERE job_id = ?1");
    q.bind(1, job_id);
    if (!q.step()) throw std::runtime_error(path + ": no job " + std::to_string(job_id));
    t.job_id = job_id;
    t.job_name = q.text(0);
    t.scenario_name = q.text(1);
    t.n_cells = q.int64(2);
    t.created_at = q.real(3);
  }
  {
    Query q(db, "SELECT name FROM axes WHERE job_id = ?1 ORDER BY axis_index");
    q.bind(1, job_id);
    while (q.step()) t.axes.push_back(q.text(0));
  }
  Query q(db,
          "SELECT cell_id, params, state, status, reason, cost, T, max_violation, n_joints, n_via, q_via, wall_s, "
          "collision_s, gpu_wait_s, dynamics_s, solver_s, worker, backend, gpu_name, n_seeds, stored_at, "
          "starts, iterations, evaluations FROM cells WHERE job_id = ?1 ORDER BY cell_id");
  q.bind(1, job_id);
  std::map<std::string, int> workers;
  while (q.step()) {
    Cell c;
    c.cell_id = q.int64(0);
    const std::string where = path + ": cell " + std::to_string(c.cell_id);
    c.params = numbers(q, 1, where + " params");
    if (c.params.size() != t.axes.size()) throw std::runtime_error(where + ": params size differs from the axes");
    c.state = q.text(2);
    c.has_result = !q.is_null(3);
    if (c.has_result) {
      c.status = q.text(3);
      c.reason = q.text(4);
      c.cost = q.real(5);
      c.T = q.real(6);
      c.max_violation = q.real(7);
      c.n_joints = static_cast<int>(q.int64(8));
      c.n_via = static_cast<int>(q.int64(9));
      c.q_via = numbers(q, 10, where + " q_via");
      c.wall = q.real(11);
      c.collision = q.real(12);
      c.gpu_wait = q.real(13);
      c.dynamics = q.real(14);
      c.solver = q.real(15);
      c.worker = q.text(16);
      c.backend = q.text(17);
      if (!q.is_null(18) && !q.text(18).empty()) t.gpu_name = q.text(18);
      c.n_seeds = q.is_null(19) ? 0 : static_cast<int>(q.int64(19));
      c.stored_at = q.real(20);
      c.starts = static_cast<int>(q.int64(21));
      c.iterations = static_cast<int>(q.int64(22));
      c.evaluations = static_cast<int>(q.int64(23));
      if (c.status == "converged" && c.q_via.size() != static_cast<std::size_t>(c.n_via) * c.n_joints) {
        throw std::runtime_error(where + ": q_via holds " + std::to_string(c.q_via.size()) + " values, not n_via x n_joints");
      }
      ++t.n_results;
      ++t.status_counts[c.status];
      ++t.backend_counts[c.backend.empty() ? "?" : c.backend];
      ++workers[c.worker];
      if (c.n_seeds > 0) ++t.n_seeded;
      t.work_all.add(c);
      (c.n_seeds > 0 ? t.work_seeded : t.work_cold).add(c);
      if (c.status != "converged") t.work_not_converged.add(c);
      t.first_stored = t.n_results == 1 ? c.stored_at : std::min(t.first_stored, c.stored_at);
      t.last_stored = std::max(t.last_stored, c.stored_at);
      t.mean_wall += c.wall;
      t.mean_collision += c.collision;
      t.mean_gpu_wait += c.gpu_wait;
      t.mean_dynamics += c.dynamics;
      t.mean_solver += c.solver;
    } else {
      ++t.status_counts["(no result)"];
    }
    t.cells.push_back(std::move(c));
  }
  {
    Query r(db,
            "SELECT count(*), coalesce(sum(outcome = 'improved'), 0), coalesce(sum(starts), 0), "
            "coalesce(sum(iterations), 0), coalesce(sum(wall_s), 0) FROM refinements "
            "WHERE job_id = ?1 AND outcome IN ('improved', 'kept')");
    r.bind(1, job_id);
    if (r.step()) {
      t.refinements = static_cast<int>(r.int64(0));
      t.improvements = static_cast<int>(r.int64(1));
      t.refine_starts = r.real(2);
      t.refine_iterations = r.real(3);
      t.refine_wall = r.real(4);
    }
  }
  t.n_workers = static_cast<int>(workers.size());
  t.work_all.finish();
  t.work_seeded.finish();
  t.work_cold.finish();
  t.work_not_converged.finish();
  if (t.n_results > 0) {
    const double n = t.n_results;
    t.mean_wall /= n;
    t.mean_collision /= n;
    t.mean_gpu_wait /= n;
    t.mean_dynamics /= n;
    t.mean_solver /= n;
    const double span = t.last_stored - t.created_at;
    t.cells_per_hour = span > 0 ? 3600.0 * n / span : 0;  // 0: no measurable span (never a division by 0)
    std::vector<double> stored;
    for (const Cell& c : t.cells) {
      if (c.has_result) stored.push_back(c.stored_at);
    }
    std::sort(stored.begin(), stored.end());
    if (stored.size() >= 10) {
      const std::size_t i10 = stored.size() / 10, i90 = stored.size() - 1 - stored.size() / 10;
      const double steady_span = stored[i90] - stored[i10];
      t.steady_cells_per_hour = steady_span > 0 ? 3600.0 * static_cast<double>(i90 - i10) / steady_span : 0;
    }
  }
  return t;
}

enum class Verdict { kSame, kOther, kSameStatus, kStatusDiffers };
const char* to_string(Verdict v) {
  switch (v) {
    case Verdict::kSame: return "same";
    case Verdict::kOther: return "OTHER-OPTIMUM";
    case Verdict::kSameStatus: return "same-status";
    case Verdict::kStatusDiffers: return "STATUS-DIFFERS";
  }
  return "?";
}

struct Pair {
  const Cell* a;
  const Cell* b;
  Verdict verdict;
  double rel_cost = 0, max_dq = 0, dT = 0;  // only meaningful when both converged
  // Same status, cost, T and joint trajectory to the last bit (whatever the status): what the
  // GPU-vs-CPU runs must give, since the double GPU collision path is bit-identical to the CPU's.
  bool identical = false;
};

Pair judge(const Cell& a, const Cell& b) {
  Pair p{&a, &b, Verdict::kStatusDiffers};
  p.identical = a.status == b.status && a.cost == b.cost && a.T == b.T && a.q_via == b.q_via;
  if (a.status == "converged" && b.status == "converged") {
    const double scale = std::max(std::abs(a.cost), std::abs(b.cost));
    // Both zero: equal.  Otherwise relative to the larger magnitude (never a division by zero).
    p.rel_cost = scale > 0 ? std::abs(a.cost - b.cost) / scale : 0;
    p.dT = std::abs(a.T - b.T);
    const bool same_shape = a.n_via == b.n_via && a.n_joints == b.n_joints;
    if (same_shape) {
      for (std::size_t i = 0; i < a.q_via.size(); ++i) p.max_dq = std::max(p.max_dq, std::abs(a.q_via[i] - b.q_via[i]));
    } else {
      p.max_dq = INFINITY;  // different sampling: not comparable, so not the same optimum
    }
    p.verdict = same_shape && p.rel_cost <= kCostRelTol && p.max_dq <= kJointTol ? Verdict::kSame : Verdict::kOther;
  } else if (a.status == b.status) {
    p.verdict = Verdict::kSameStatus;
  }
  return p;
}

bool same_params(const std::vector<double>& x, const std::vector<double>& y) {
  for (std::size_t k = 0; k < x.size(); ++k) {
    if (std::abs(x[k] - y[k]) > kParamTol) return false;
  }
  return true;
}

std::string params_text(const Table& t, const std::vector<double>& p) {
  std::string s;
  char buf[64];
  for (std::size_t k = 0; k < p.size(); ++k) {
    std::snprintf(buf, sizeof buf, "%s%s=%+.4f", k ? " " : "", t.axes[k].c_str(), p[k]);
    s += buf;
  }
  return s;
}

std::string counts_text(const std::map<std::string, int>& m) {
  std::string s;
  for (const auto& [k, v] : m) s += (s.empty() ? "" : ", ") + k + " " + std::to_string(v);
  return s.empty() ? "none" : s;
}

struct Summary {
  int common = 0, same = 0, other = 0, same_status = 0, status_differs = 0, a_converged = 0;
  int b_lower = 0, b_higher = 0;  // both converged, cost outside the tolerance
  int identical = 0;              // Pair::identical
  int near = 0;                   // other optimum, but within the stopping accuracy (kNear*)
  double worst_rel_cost = 0, worst_dq = 0, worst_dT = 0;
  const Pair* worst_rel_cost_at = nullptr;
  const Pair* worst_dq_at = nullptr;
  // Cost ratios B / A over the cells converged in both (sorted).
  std::vector<double> ratios;
  double ratio_quantile(double q) const {
    if (ratios.empty()) return 0;
    // Nearest rank: the smallest ratio with at least q of the ratios at or below it.
    const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(ratios.size())));
    return ratios[std::min(ratios.size(), std::max<std::size_t>(rank, 1)) - 1];
  }
  double share_above(double x) const {
    const auto n = std::count_if(ratios.begin(), ratios.end(), [x](double r) { return r > x; });
    return ratios.empty() ? 0 : 100.0 * static_cast<double>(n) / static_cast<double>(ratios.size());
  }
};

Summary summarize(const std::vector<Pair>& pairs) {
  Summary s;
  for (const Pair& p : pairs) {
    ++s.common;
    if (p.identical) ++s.identical;
    if (p.a->status == "converged") ++s.a_converged;
    switch (p.verdict) {
      case Verdict::kSame: ++s.same; break;
      case Verdict::kOther:
        ++s.other;
        if (p.rel_cost <= kNearCostRelTol && p.max_dq <= kNearJointTol) ++s.near;
        break;
      case Verdict::kSameStatus: ++s.same_status; break;
      case Verdict::kStatusDiffers: ++s.status_differs; break;
    }
    if (p.a->status == "converged" && p.b->status == "converged") {
      if (!s.worst_rel_cost_at || p.rel_cost > s.worst_rel_cost) {
        s.worst_rel_cost = p.rel_cost;
        s.worst_rel_cost_at = &p;
      }
      if (!s.worst_dq_at || p.max_dq > s.worst_dq) {
        s.worst_dq = p.max_dq;
        s.worst_dq_at = &p;
      }
      s.worst_dT = std::max(s.worst_dT, p.dT);
      if (p.rel_cost > kCostRelTol) ++(p.b->cost < p.a->cost ? s.b_lower : s.b_higher);
      // A zero baseline cost: equal costs are ratio 1, any other is unbounded.
      s.ratios.push_back(p.a->cost != 0 ? p.b->cost / p.a->cost : (p.b->cost == 0 ? 1.0 : INFINITY));
    }
  }
  std::sort(s.ratios.begin(), s.ratios.end());
  return s;
}

double pct(int n, int d) { return d > 0 ? 100.0 * n / d : 0.0; }

void print_ratios(const Summary& s) {
  std::printf("cost ratio B/A over %zu cells converged in both: median %.4f, p90 %.4f, p99 %.4f, max %.4f; "
              "above 1.001: %.1f%%, above 1.1: %.1f%%, above 1.5: %.1f%%\n",
              s.ratios.size(), s.ratio_quantile(0.5), s.ratio_quantile(0.9), s.ratio_quantile(0.99),
              s.ratios.empty() ? 0.0 : s.ratios.back(), s.share_above(1.001), s.share_above(1.1), s.share_above(1.5));
}

void print_refinements(const char* label, const Table& t) {
  if (t.refinements == 0) return;
  std::printf("%s refinements: %d solved (%d improved a cell), per refinement %.2f starts, %.1f iterations, %.3f s; "
              "per cell with them: %.1f iterations, %.3f s\n",
              label, t.refinements, t.improvements, t.refine_starts / t.refinements, t.refine_iterations / t.refinements,
              t.refine_wall / t.refinements, t.n_results ? t.work_all.iterations + t.refine_iterations / t.n_results : 0.0,
              t.n_results ? t.work_all.wall + t.refine_wall / t.n_results : 0.0);
}

void print_table_text(const char* label, const Table& t) {
  std::printf("table %s: %s (job %lld '%s', scenario %s): %d of %lld grid cells with a result\n", label,
              t.path.c_str(), static_cast<long long>(t.job_id), t.job_name.c_str(), t.scenario_name.c_str(),
              t.n_results, static_cast<long long>(t.n_cells));
  std::printf("  cells per status: %s\n", counts_text(t.status_counts).c_str());
  std::printf("  backend: %s%s%s; %d worker(s); %d result(s) solved with neighbour seeds\n",
              counts_text(t.backend_counts).c_str(), t.gpu_name.empty() ? "" : "; gpu ", t.gpu_name.c_str(),
              t.n_workers, t.n_seeded);
  std::printf("  throughput: %d results in %.1f s from job creation to the last result = %.0f cells/hour "
              "(steady, middle 80%% of results: %.0f cells/hour)\n",
              t.n_results, t.n_results ? t.last_stored - t.created_at : 0.0, t.cells_per_hour, t.steady_cells_per_hour);
  std::printf("  per cell (mean s): wall %.3f = collision %.3f (of it gpu wait %.3f) + dynamics %.3f + solver %.3f "
              "+ other %.3f\n",
              t.mean_wall, t.mean_collision, t.mean_gpu_wait, t.mean_dynamics, t.mean_solver,
              t.mean_wall - t.mean_collision - t.mean_dynamics - t.mean_solver);
  for (const auto& [name, w] : {std::pair<const char*, const Table::Work&>{"all", t.work_all},
                                {"seeded", t.work_seeded},
                                {"cold", t.work_cold}}) {
    if (w.n == 0) continue;
    std::printf("  work per cell, %-6s %4d cells: starts %.2f, iterations %.1f, evaluations %.1f, wall %.3f s, "
                "%.2f ms per iteration\n",
                name, w.n, w.starts, w.iterations, w.evaluations, w.wall, w.ms_per_iteration);
  }
}

Json table_json(const Table& t) {
  Json o;
  o["path"] = t.path;
  o["job_id"] = t.job_id;
  o["job_name"] = t.job_name;
  o["scenario"] = t.scenario_name;
  o["n_cells"] = t.n_cells;
  o["results"] = t.n_results;
  o["steady_cells_per_hour"] = t.steady_cells_per_hour;
  o["status"] = Json::object();
  for (const auto& [k, v] : t.status_counts) o["status"][k] = v;
  o["backend"] = Json::object();
  for (const auto& [k, v] : t.backend_counts) o["backend"][k] = v;
  Json& work = o["work"];
  for (const auto& [name, w] : {std::pair<const char*, const Table::Work&>{"all", t.work_all},
                                {"seeded", t.work_seeded},
                                {"cold", t.work_cold}}) {
    Json& wj = work[name];
    wj["cells"] = w.n;
    wj["starts"] = w.starts;
    wj["iterations"] = w.iterations;
    wj["evaluations"] = w.evaluations;
    wj["wall_s"] = w.wall;
    wj["ms_per_iteration"] = w.ms_per_iteration;
  }
  o["gpu_name"] = t.gpu_name;
  o["workers"] = t.n_workers;
  o["seeded"] = t.n_seeded;
  o["span_s"] = t.n_results ? t.last_stored - t.created_at : 0.0;
  o["cells_per_hour"] = t.cells_per_hour;
  o["refinements"] = {{"solved", t.refinements},
                      {"improved", t.improvements},
                      {"starts", t.refine_starts},
                      {"iterations", t.refine_iterations},
                      {"wall_s", t.refine_wall}};
  Json& mean = o["mean_s"];
  mean["wall"] = t.mean_wall;
  mean["collision"] = t.mean_collision;
  mean["gpu_wait"] = t.mean_gpu_wait;
  mean["dynamics"] = t.mean_dynamics;
  mean["solver"] = t.mean_solver;
  return o;
}

// The few lines of the node benchmark's final table: one row per table, then the ratio and agreement.
void print_summary(const Table& a, const Table& b, const Summary& s, double ratio, const std::string& label_a,
                   const std::string& label_b) {
  std::printf("%-40s %7s %10s %10s | %8s %8s %8s %8s %8s | %s\n", "", "results", "cells/h", "steady/h", "wall/c", "coll/c", "gpuw/c",
              "dyn/c", "solver/c", "status; collision backend");
  for (const auto& [label, t] : {std::pair<const std::string&, const Table&>{label_a, a}, {label_b, b}}) {
    std::printf("%-40.40s %7d %10.0f %10.0f | %8.3f %8.3f %8.3f %8.3f %8.3f | %s; %s\n", label.c_str(), t.n_results,
                t.cells_per_hour, t.steady_cells_per_hour, t.mean_wall, t.mean_collision, t.mean_gpu_wait, t.mean_dynamics, t.mean_solver,
                counts_text(t.status_counts).c_str(), counts_text(t.backend_counts).c_str());
  }
  std::printf("%-40s %7s %7s %8s %8s %8s | %s\n", "work per cell", "cells", "starts", "iters", "evals", "ms/iter",
              "seeded cells: starts iters ms/iter | cold cells: starts iters ms/iter");
  for (const auto& [label, t] : {std::pair<const std::string&, const Table&>{label_a, a}, {label_b, b}}) {
    const Table::Work &w = t.work_all, &ws = t.work_seeded, &wc = t.work_cold;
    std::printf("%-40.40s %7d %7.2f %8.1f %8.1f %8.2f | %4d: %5.2f %6.1f %6.2f | %4d: %5.2f %6.1f %6.2f\n",
                label.c_str(), w.n, w.starts, w.iterations, w.evaluations, w.ms_per_iteration, ws.n, ws.starts,
                ws.iterations, ws.ms_per_iteration, wc.n, wc.starts, wc.iterations, wc.ms_per_iteration);
  }
  // The cells that end infeasible run every start to NLopt's stop: their share of the solver
  // time is what neither seeds nor the GPU reach.
  for (const auto& [label, t] : {std::pair<const std::string&, const Table&>{label_a, a}, {label_b, b}}) {
    const Table::Work &w = t.work_all, &wn = t.work_not_converged;
    const double total = w.wall * w.n, part = wn.wall * wn.n;
    std::printf("%-40.40s not converged: %d of %d cells (%.1f%%), %.1f%% of the solver threads' time, %.1f iterations "
                "and %.3f s per cell\n",
                label.c_str(), wn.n, w.n, pct(wn.n, w.n), total > 0 ? 100.0 * part / total : 0.0, wn.iterations, wn.wall);
  }
  const double steady_ratio = a.steady_cells_per_hour > 0 ? b.steady_cells_per_hour / a.steady_cells_per_hour : 0;
  std::printf("throughput ratio B/A: %.2fx (steady: %.2fx)\n", ratio, steady_ratio);
  // What B's not-converged cells alone allow: were its converged cells free, at the same
  // parallelism, B's throughput would rise by its solver time over theirs.  A target ratio
  // above this needs those cells themselves cheaper, not better seeds or a faster GPU path.
  // Printed where B used seeds (the full system), the comparison this bound is about.
  {
    const Table::Work &w = b.work_all, &wn = b.work_not_converged;
    const double part = wn.wall * wn.n;
    if (part > 0 && b.work_seeded.n > 0)
      std::printf("ceiling from B's not-converged cells (B's converged cells at no cost): %.1fx\n",
                  ratio * (w.wall * w.n) / part);
  }
  std::printf("agreement on %d common cells: same local optimum %d (%.1f%%), other optimum %d, same non-converged %d, "
              "status differs %d (%.1f%%)  [cost %.0e rel, q_via %.0e rad]\n",
              s.common, s.same, pct(s.same, s.common), s.other, s.same_status, s.status_differs,
              pct(s.status_differs, s.common), kCostRelTol, kJointTol);
  std::printf("bit-identical results (status, cost, T, joint trajectory): %d of %d common cells (%.1f%%)\n", s.identical,
              s.common, pct(s.identical, s.common));
  std::printf("same optimum within the solver's stopping accuracy [cost %.0e rel, q_via %.0e rad]: %d (%.1f%%) = %d same "
              "+ %d of the other optimum\n",
              kNearCostRelTol, kNearJointTol, s.same + s.near, pct(s.same + s.near, s.common), s.same, s.near);
  if (s.worst_rel_cost_at) {
    std::printf("worst among both converged: rel dcost %.2e, max |dq| %.2e rad, |dT| %.3g s; cost of B lower than A "
                "in %d cells, higher in %d\n",
                s.worst_rel_cost, s.worst_dq, s.worst_dT, s.b_lower, s.b_higher);
  }
  print_ratios(s);
  print_refinements(label_a.c_str(), a);
  print_refinements(label_b.c_str(), b);
}

int run(const std::string& path_a, const std::string& path_b, std::int64_t job_a, std::int64_t job_b, bool json,
        bool summary, bool per_cell, const std::string& label_a, const std::string& label_b) {
  const Table a = load(path_a, job_a), b = load(path_b, job_b);
  if (a.axes != b.axes) {
    std::string names_a, names_b;
    for (const auto& n : a.axes) names_a += n + " ";
    for (const auto& n : b.axes) names_b += n + " ";
    throw std::runtime_error("the tables have different axes (" + names_a + "vs " + names_b + ")");
  }
  std::vector<Pair> pairs;
  for (const Cell& ca : a.cells) {
    if (!ca.has_result) continue;
    for (const Cell& cb : b.cells) {
      if (cb.has_result && same_params(ca.params, cb.params)) {
        pairs.push_back(judge(ca, cb));
        break;  // a grid holds each parameter point once
      }
    }
  }
  const Summary s = summarize(pairs);
  const double ratio = a.cells_per_hour > 0 ? b.cells_per_hour / a.cells_per_hour : 0;
  if (summary) {
    print_summary(a, b, s, ratio, label_a, label_b);
    return 0;
  }
  if (json) {
    Json doc;
    doc["a"] = table_json(a);
    doc["b"] = table_json(b);
    doc["throughput_ratio_b_over_a"] = ratio;
    doc["tolerances"] = {{"cost_rel", kCostRelTol}, {"joint_rad", kJointTol}, {"param_abs", kParamTol}};
    Json& agree = doc["agreement"];
    agree["common"] = s.common;
    agree["same_optimum"] = s.same;
    agree["other_optimum"] = s.other;
    agree["same_status"] = s.same_status;
    agree["status_differs"] = s.status_differs;
    agree["a_converged"] = s.a_converged;
    agree["b_cost_lower"] = s.b_lower;
    agree["b_cost_higher"] = s.b_higher;
    agree["identical"] = s.identical;
    agree["other_within_stopping_accuracy"] = s.near;
    agree["same_optimum_pct"] = pct(s.same, s.common);
    agree["status_differs_pct"] = pct(s.status_differs, s.common);
    agree["worst_rel_cost"] = s.worst_rel_cost;
    agree["worst_max_dq"] = s.worst_dq;
    agree["worst_dT"] = s.worst_dT;
    Json& ratios = doc["cost_ratio_b_over_a"];
    ratios["cells"] = s.ratios.size();
    ratios["median"] = s.ratio_quantile(0.5);
    ratios["p90"] = s.ratio_quantile(0.9);
    ratios["p99"] = s.ratio_quantile(0.99);
    ratios["max"] = s.ratios.empty() ? 0.0 : s.ratios.back();
    ratios["pct_above_1.001"] = s.share_above(1.001);
    ratios["pct_above_1.1"] = s.share_above(1.1);
    ratios["pct_above_1.5"] = s.share_above(1.5);
    Json& cells = doc["cells"] = Json::array();
    for (const Pair& p : pairs) {
      Json c;
      c["params"] = p.a->params;
      c["cell_a"] = p.a->cell_id;
      c["cell_b"] = p.b->cell_id;
      c["status_a"] = p.a->status;
      c["status_b"] = p.b->status;
      c["cost_a"] = p.a->cost;
      c["cost_b"] = p.b->cost;
      c["rel_cost"] = p.rel_cost;
      c["max_dq"] = p.max_dq;
      c["dT"] = p.dT;
      c["verdict"] = to_string(p.verdict);
      c["identical"] = p.identical;
      cells.push_back(std::move(c));
    }
    std::printf("%s\n", doc.dump().c_str());
    return 0;
  }
  print_table_text("A", a);
  print_table_text("B", b);
  std::printf("throughput ratio B/A: %.2fx\n", ratio);
  std::printf("agreement on %d common cells (a result in both; matched by parameter values):\n", s.common);
  std::printf("  same local optimum   %4d  %5.1f%%   (both converged, |dcost| <= %.0e relative, max |dq_via| <= %.0e rad)\n",
              s.same, pct(s.same, s.common), kCostRelTol, kJointTol);
  std::printf("  other optimum        %4d  %5.1f%%   (both converged, outside a tolerance)\n", s.other,
              pct(s.other, s.common));
  std::printf("    of them within the solver's stopping accuracy %4d  (|dcost| <= %.0e relative, max |dq_via| <= %.0e rad)\n",
              s.near, kNearCostRelTol, kNearJointTol);
  std::printf("  same non-converged   %4d  %5.1f%%   (both infeasible or both failed)\n", s.same_status,
              pct(s.same_status, s.common));
  std::printf("  status differs       %4d  %5.1f%%\n", s.status_differs, pct(s.status_differs, s.common));
  std::printf("  bit-identical        %4d  %5.1f%%   (status, cost, T and joint trajectory equal to the last bit)\n",
              s.identical, pct(s.identical, s.common));
  std::printf("  same optimum among the %d cells converged in A: %.1f%%\n", s.a_converged, pct(s.same, s.a_converged));
  std::printf("  both converged, cost outside the tolerance: B lower than A in %d cells, higher in %d\n", s.b_lower,
              s.b_higher);
  if (s.worst_rel_cost_at) {
    std::printf("  worst among both converged: rel dcost %.2e (A cell %lld), max |dq| %.2e rad (A cell %lld), |dT| %.3g s\n",
                s.worst_rel_cost, static_cast<long long>(s.worst_rel_cost_at->a->cell_id), s.worst_dq,
                static_cast<long long>(s.worst_dq_at->a->cell_id), s.worst_dT);
  }
  print_ratios(s);
  print_refinements("A", a);
  print_refinements("B", b);
  // Always list the cells that are not the same optimum; every common cell with --cells.
  std::printf("%7s %7s %-10s %-10s %11s %11s %9s %9s %8s %-14s %s\n", "cell_A", "cell_B", "status_A", "status_B", "cost_A",
              "cost_B", "rel_dcost", "max_dq", "dT", "verdict", "params");
  for (const Pair& p : pairs) {
    if (!per_cell && p.verdict == Verdict::kSame) continue;
    std::printf("%7lld %7lld %-10s %-10s %11.5g %11.5g %9.2e %9.2e %8.3g %-14s %s\n", static_cast<long long>(p.a->cell_id),
                static_cast<long long>(p.b->cell_id), p.a->status.c_str(), p.b->status.c_str(), p.a->cost, p.b->cost,
                p.rel_cost, p.max_dq, p.dT, to_string(p.verdict), params_text(a, p.a->params).c_str());
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"trajlut-compare-tables: agreement (same local optimum?) and throughput of two trajlut tables"};
  std::string a, b;
  std::int64_t job_a = 0, job_b = 0;
  bool json = false, summary = false, per_cell = false;
  std::string label_a = "A", label_b = "B";
  app.add_option("table_a", a, "First table (SQLite, read-only), e.g. the serial baseline")->required()->check(CLI::ExistingFile);
  app.add_option("table_b", b, "Second table (SQLite, read-only), e.g. the full system")->required()->check(CLI::ExistingFile);
  app.add_option("--job-a", job_a, "Job id in A (default: the highest)")->check(CLI::PositiveNumber);
  app.add_option("--job-b", job_b, "Job id in B (default: the highest)")->check(CLI::PositiveNumber);
  auto* json_flag = app.add_flag("--json", json, "One JSON object instead of the text table");
  app.add_flag("--summary", summary, "Only the short table: throughput, time split, agreement")->excludes(json_flag);
  app.add_option("--label-a", label_a, "Row label of A in --summary");
  app.add_option("--label-b", label_b, "Row label of B in --summary");
  app.add_flag("--cells", per_cell, "List every common cell (default: only those that are not the same optimum)");
  CLI11_PARSE(app, argc, argv);
  try {
    return run(a, b, job_a, job_b, json, summary, per_cell, label_a, label_b);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "trajlut-compare-tables: error: %s\n", e.what());
    return 1;
  }
}
