// trajlut-bench-online: the online phase measured in-process on a finished table.  Draws N
// random points uniformly in the table's axis ranges (off the grid almost surely; fixed
// seed) and solves each three ways: the Replanner (interpolated / nearest / cold starts),
// a cold solve with 4 starts and a cold solve with 1 start.  Prints success, median and p90
// wall time, and cost against the cold 4-start solve, then the nearest-cell lookup time.
//   trajlut-bench-online --db catch.sqlite --db capture.sqlite --points 200
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "trajlut/online/replanner.h"
#include "trajlut/planner/cell_solver.h"
#include "trajlut/store/online_table.h"

namespace {

using Clock = std::chrono::steady_clock;
using trajlut::CellResult;
using trajlut::CellStatus;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

struct Method {
  explicit Method(const char* n) : name(n) {}
  const char* name;
  std::vector<double> wall_s;
  std::vector<bool> converged;
  std::vector<double> cost;
  void add(const CellResult& r, double wall) {
    wall_s.push_back(wall);
    converged.push_back(r.status == CellStatus::kConverged);
    cost.push_back(r.cost);
  }
};

void bench_table(const std::string& db, int n_points, unsigned seed, const trajlut::online::Budget& budget,
                 int lookup_reps) {
  const double deadline_s = budget.deadline_s;
  const auto t_open = Clock::now();
  const auto table = trajlut::lookup::OnlineTable::open(db);
  const double open_s = seconds_since(t_open);
  trajlut::online::Replanner replanner(table);
  const auto& scenario = replanner.scenario();
  trajlut::planner::SolverConfig cold_config;
  cold_config.use_seeds = false;
  cold_config.max_starts = 4;
  trajlut::planner::CellSolver cold4(scenario, cold_config);
  cold_config.max_starts = 1;
  trajlut::planner::CellSolver cold1(scenario, cold_config);

  const auto& axes = table->job().axes;
  std::mt19937_64 rng(seed);
  std::vector<std::vector<double>> points(static_cast<std::size_t>(n_points));
  for (auto& p : points) {
    for (const auto& a : axes) {
      std::uniform_real_distribution<double> u(a.min, a.max);
      p.push_back(a.points > 1 ? u(rng) : a.min);
    }
  }

  Method online("online"), c4("cold-4"), c1("cold-1");
  int by_start[3] = {0, 0, 0};
  int interpolable = 0;
  trajlut::Seed probe;
  for (const auto& p : points) {
    interpolable += table->interpolated_start(p, probe, budget.interpolation);
    auto t0 = Clock::now();
    const trajlut::online::Answer a = replanner.replan(p, budget);
    online.add(a.result, seconds_since(t0));
    if (a.result.status == CellStatus::kConverged) ++by_start[static_cast<int>(a.start)];
    t0 = Clock::now();
    const CellResult r4 = cold4.solve(p, {});
    c4.add(r4, seconds_since(t0));
    t0 = Clock::now();
    const CellResult r1 = cold1.solve(p, {});
    c1.add(r1, seconds_since(t0));
  }

  std::printf("table %s: job '%s', %llu cells (%zu converged), %zu axes; opened in %.3f ms\n", db.c_str(),
              table->job().name.c_str(), static_cast<unsigned long long>(table->grid().n_cells()),
              table->n_converged(), axes.size(), open_s * 1e3);
  std::printf("%d random points (seed %u)%s\n", n_points, seed,
              deadline_s > 0 ? (", online deadline " + std::to_string(deadline_s) + " s").c_str() : "");
  std::printf("  %-8s %8s %11s %9s %10s %14s %14s\n", "method", "success", "median_ms", "p90_ms",
              "both_conv", "cost_vs_c4_med", "within_1%_c4");
  for (const Method* m : {&online, &c4, &c1}) {
    int success = 0, both = 0, within = 0;
    std::vector<double> rel;
    for (std::size_t i = 0; i < points.size(); ++i) {
      success += m->converged[i];
      if (m->converged[i] && c4.converged[i]) {
        ++both;
        const double d = (m->cost[i] - c4.cost[i]) / std::abs(c4.cost[i]);
        rel.push_back(d);
        within += d <= 0.01;
      }
    }
    std::printf("  %-8s %7.1f%% %11.2f %9.2f %10d %+13.2f%% %13.1f%%\n", m->name,
                100.0 * success / n_points, quantile(m->wall_s, 0.5) * 1e3, quantile(m->wall_s, 0.9) * 1e3,
                both, 100 * quantile(rel, 0.5), both ? 100.0 * within / both : NAN);
  }
  int cold_ok = 0, online_where_cold_ok = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    cold_ok += c4.converged[i];
    online_where_cold_ok += c4.converged[i] && online.converged[i];
  }
  std::printf("  online success where cold-4 succeeds: %d of %d (%.1f%%); converged online by start: "
              "interpolated %d, nearest %d, cold %d; interpolated start available at %d points\n",
              online_where_cold_ok, cold_ok, cold_ok ? 100.0 * online_where_cold_ok / cold_ok : NAN,
              by_start[0], by_start[1], by_start[2], interpolable);
  std::printf("  online median time / cold-4: %.1f%%, / cold-1: %.1f%%\n",
              100 * quantile(online.wall_s, 0.5) / quantile(c4.wall_s, 0.5),
              100 * quantile(online.wall_s, 0.5) / quantile(c1.wall_s, 0.5));

  // Nearest converged cell: each point looked up lookup_reps times in a row, per-call time.
  std::vector<double> per_call;
  trajlut::lookup::Neighbor n;
  std::uint64_t sink = 0;
  for (const auto& p : points) {
    const auto t0 = Clock::now();
    for (int r = 0; r < lookup_reps; ++r) {
      table->nearest(p, n);
      sink += n.cell_id;
    }
    per_call.push_back(seconds_since(t0) / lookup_reps);
  }
  std::printf("  nearest converged cell lookup: median %.3f us, p90 %.3f us per call (%d calls per point; %llu)\n",
              quantile(per_call, 0.5) * 1e6, quantile(per_call, 0.9) * 1e6, lookup_reps,
              static_cast<unsigned long long>(sink % 10));
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"trajlut-bench-online: the online phase (Replanner) against cold solves, in-process"};
  std::vector<std::string> dbs;
  int points = 100;
  unsigned seed = 1;
  trajlut::online::Budget budget;
  int lookup_reps = 1000;
  app.add_option("--db", dbs, "A finished table (repeat for several)")->required();
  app.add_option("--points", points, "Random points per table")->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--seed", seed, "Random seed")->capture_default_str();
  app.add_option("--deadline", budget.deadline_s, "Online deadline [s] (0: none)")->capture_default_str();
  app.add_option("--max-spread", budget.interpolation.max_coefficient_spread,
                 "Interpolate only between corners whose coefficients differ by at most this")
      ->capture_default_str();
  app.add_option("--max-T-ratio", budget.interpolation.max_T_ratio,
                 "Interpolate only between corners whose T differ by at most this factor")
      ->capture_default_str();
  app.add_option("--lookup-reps", lookup_reps, "Nearest-cell lookups per point")->capture_default_str()
      ->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);
  for (const std::string& db : dbs) bench_table(db, points, seed, budget, lookup_reps);
  return 0;
}
