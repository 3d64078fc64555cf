// trajlut-bench-planner: seconds per cell and where they go, for a shipped
// scenario, plus the layout comparison and the GPU-vs-CPU agreement check.
//
//   trajlut-bench-planner cells  SCENARIO [--cells N] [--first F] [--fast] [--gpu] [--layout per-via|softmin] [--starts K]
//   trajlut-bench-planner layout SCENARIO [--cells N]
//   trajlut-bench-planner agree  SCENARIO [--cells N]        (needs a GPU)
//   trajlut-bench-planner eval   SCENARIO [--cells N] [--repeats R] [--gpu]
//
// Cells: N cell ids spread evenly over the grid (id_i = round(i (n_cells - 1) / (N - 1))),
// always the same ones; or with --first F the consecutive ids F..F+N-1 (grid neighbours along
// the last axes, as a table run meets them).  baseline = CPU collision, cold starts (the thesis's serial planner);
// fast = --gpu when given, and seeds: each cell gets the converged results of the two
// already-solved cells nearest to it in grid-index space (L1), nearest first.
// Every converged cell is re-checked on a grid ten times finer (check_trajectory).
// eval: microseconds per NLP evaluation (with gradient, as SLSQP's iterations; and value only, as
// its line search), split into dynamics, the collision batch call (on the GPU: launch, copies and
// synchronisation of one via-point grid) and the planner's collision rows and gradient chaining,
// at each cell's cold-start solution (a realistic set of near-active pairs); R repeats per cell.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "trajlut/common/scenario.h"
#include "trajlut/gpu_collision/batch.h"
#include "trajlut/planner/cell_solver.h"
#include "trajlut/planner/trajectory_check.h"

namespace {

using trajlut::CellResult;
using trajlut::CellStatus;
using trajlut::Scenario;
namespace planner = trajlut::planner;

std::vector<std::int64_t> spread_cells(const Scenario& sc, int n) {
  std::vector<std::int64_t> ids;
  const std::int64_t total = sc.n_cells();
  n = static_cast<int>(std::min<std::int64_t>(n, total));
  for (int i = 0; i < n; ++i) {
    ids.push_back(n == 1 ? 0 : static_cast<std::int64_t>(std::llround(double(i) * (total - 1) / (n - 1))));
  }
  return ids;
}

std::string param_text(const Scenario& sc, const std::vector<double>& p) {
  std::string s;
  char buf[64];
  for (size_t a = 0; a < p.size(); ++a) {
    std::snprintf(buf, sizeof buf, "%s%s=%+.4f", a ? " " : "", sc.axes[a].name.c_str(), p[a]);
    s += buf;
  }
  return s;
}

struct Totals {
  int n = 0, converged = 0, infeasible = 0, failed = 0;
  double wall = 0, collision = 0, gpu_wait = 0, dynamics = 0, solver = 0;
  double worst_via = 1e300, worst_between = 1e300, worst_terminal_rel = 0, worst_limits = 0;
  void add(const CellResult& r) {
    ++n;
    if (r.status == CellStatus::kConverged) ++converged;
    if (r.status == CellStatus::kInfeasible) ++infeasible;
    if (r.status == CellStatus::kFailed) ++failed;
    wall += r.time.wall_s;
    collision += r.time.collision_s;
    gpu_wait += r.time.gpu_wait_s;
    dynamics += r.time.dynamics_s;
    solver += r.time.solver_s;
  }
};

int run_cells(const std::string& path, int n_cells, bool fast, bool gpu, const std::string& layout, int starts,
              long long first) {
  auto sc = std::make_shared<const Scenario>(trajlut::load_scenario(path));
  planner::SolverConfig config;
  config.use_seeds = fast;
  config.max_starts = starts;
  if (gpu) config.backend = trajlut::collision::Backend::kCuda;
  planner::ProblemOptions options;
  options.layout = layout == "per-via" ? planner::CollisionLayout::kPerViaPoint : planner::CollisionLayout::kSoftMinPerPair;
  planner::CellSolver solver(sc, config, options);
  std::vector<std::int64_t> ids;
  if (first >= 0) {
    for (std::int64_t id = first; id < std::min<std::int64_t>(first + n_cells, sc->n_cells()); ++id) ids.push_back(id);
  } else {
    ids = spread_cells(*sc, n_cells);
  }
  std::printf("# %s: %s, %s collision (%s), %s layout, %d collision rows + %d velocity rows, %d pairs, %d via points\n",
              path.c_str(), fast ? "fast (neighbour seeds)" : "baseline (cold starts)", gpu ? "GPU" : "CPU",
              gpu ? "double" : "double", layout.c_str(), solver.problem().n_collision_rows(),
              solver.problem().n_velocity_rows(), static_cast<int>(solver.collision_model().model.pairs.size()),
              solver.problem().n_via());
  std::printf("# check: min signed distance on a grid 10x finer, at the via points and between them (margin %.3f m)\n",
              sc->safety_margin);
  std::printf("%6s %-10s %9s %7s %7s | %7s %7s %7s %7s %7s | %5s %3s | %8s %8s %9s %9s %9s | %s\n", "cell", "status",
              "cost", "T", "viol", "wall", "coll", "gpuw", "dyn", "solver", "iter", "st", "d_via", "d_betw", "dp",
              "angle", "dv", "params");
  Totals tot;
  std::vector<std::vector<int>> solved_idx;
  std::vector<CellResult> solved;
  for (const auto id : ids) {
    const auto params = sc->cell_params(id);
    const auto idx = sc->cell_indices(id);
    std::vector<trajlut::Seed> seeds;
    if (fast) {
      std::vector<std::pair<int, size_t>> near;
      for (size_t s = 0; s < solved.size(); ++s) {
        if (solved[s].status != CellStatus::kConverged) continue;
        int d = 0;
        for (size_t a = 0; a < idx.size(); ++a) d += std::abs(idx[a] - solved_idx[s][a]);
        near.push_back({d, s});
      }
      std::sort(near.begin(), near.end());
      for (size_t i = 0; i < near.size() && i < 2; ++i) {
        seeds.push_back({solved[near[i].second].T, solved[near[i].second].coefficients});
      }
    }
    const CellResult r = solver.solve(params, seeds);
    tot.add(r);
    planner::TrajectoryCheck c;
    if (r.status != CellStatus::kFailed) c = planner::check_trajectory(*sc, params, r);
    if (r.status == CellStatus::kConverged) {
      tot.worst_via = std::min(tot.worst_via, c.min_distance_at_via);
      tot.worst_between = std::min(tot.worst_between, c.min_distance_between);
      tot.worst_terminal_rel = std::max({tot.worst_terminal_rel, c.terminal_position_error / sc->tolerances.position,
                                         c.terminal_angle_error / sc->tolerances.orientation,
                                         c.terminal_velocity_error / sc->tolerances.velocity});
      tot.worst_limits = std::max({tot.worst_limits, c.position_limit_excess, c.velocity_limit_excess});
    }
    std::printf("%6lld %-10s %9.4g %7.3f %7.1e | %7.3f %7.3f %7.3f %7.3f %7.3f | %5d %3d | %8.4f %8.4f %9.2e %9.2e %9.2e | %s\n",
                static_cast<long long>(id), trajlut::to_string(r.status), r.cost, r.T, r.max_violation, r.time.wall_s,
                r.time.collision_s, r.time.gpu_wait_s, r.time.dynamics_s, r.time.solver_s, r.iterations, r.starts,
                c.min_distance_at_via, c.min_distance_between, c.terminal_position_error, c.terminal_angle_error,
                c.terminal_velocity_error, param_text(*sc, params).c_str());
    if (r.status != CellStatus::kConverged) std::printf("#        reason: %s\n", r.reason.c_str());
    std::fflush(stdout);
    solved.push_back(r);
    solved_idx.push_back(idx);
  }
  const double n = std::max(1, tot.n);
  std::printf("# summary %s %s: %d cells, %d converged, %d infeasible, %d failed\n", path.c_str(),
              fast ? "fast" : "baseline", tot.n, tot.converged, tot.infeasible, tot.failed);
  std::printf("# seconds per cell: wall %.3f = collision %.3f (gpu wait %.3f) + dynamics %.3f + solver %.3f\n",
              tot.wall / n, tot.collision / n, tot.gpu_wait / n, tot.dynamics / n, tot.solver / n);
  std::printf("# converged cells, re-checked 10x finer: worst d at via %.5f m, worst d between via %.5f m "
              "(margin %.3f), worst terminal error / tolerance %.3g, worst limit excess %.3g\n",
              tot.worst_via, tot.worst_between, sc->safety_margin, tot.worst_terminal_rel, tot.worst_limits);
  return 0;
}

int run_layout(const std::string& path, int n_cells) {
  for (const char* layout : {"softmin", "per-via"}) run_cells(path, n_cells, false, false, layout, -1, -1);
  return 0;
}

int run_agree(const std::string& path, int n_cells) {
  if (!trajlut::collision::cuda_available()) {
    std::fprintf(stderr, "agree: no usable CUDA device in this build/host\n");
    return 1;
  }
  auto sc = std::make_shared<const Scenario>(trajlut::load_scenario(path));
  planner::SolverConfig cpu_cfg, gpu_cfg;
  cpu_cfg.use_seeds = gpu_cfg.use_seeds = false;
  gpu_cfg.backend = trajlut::collision::Backend::kCuda;
  gpu_cfg.precision = trajlut::collision::Precision::kDouble;
  planner::CellSolver cpu(sc, cpu_cfg), gpu(sc, gpu_cfg);
  std::printf("# %s: the same cells, cold starts, CPU (double) vs GPU (double) collision\n", path.c_str());
  std::printf("%6s %-10s %-10s %10s %10s %10s %10s %8s %8s\n", "cell", "cpu", "gpu", "cost_cpu", "rel_dcost",
              "max_dq", "dT", "t_cpu", "t_gpu");
  int same = 0, n = 0;
  for (const auto id : spread_cells(*sc, n_cells)) {
    const auto params = sc->cell_params(id);
    const CellResult a = cpu.solve(params, {}), b = gpu.solve(params, {});
    double dq = 0;
    for (size_t i = 0; i < a.q_via.size() && i < b.q_via.size(); ++i) dq = std::max(dq, std::abs(a.q_via[i] - b.q_via[i]));
    const double rel = std::abs(a.cost - b.cost) / std::max(1e-300, std::abs(a.cost));
    // Same optimum: same status, cost within 1e-6 relative, joints within 1e-4 rad at every via point.
    const bool agree = a.status == b.status && rel <= 1e-6 && dq <= 1e-4 && a.q_via.size() == b.q_via.size();
    same += agree;
    ++n;
    std::printf("%6lld %-10s %-10s %10.5g %10.2e %10.2e %10.2e %8.3f %8.3f %s\n", static_cast<long long>(id),
                trajlut::to_string(a.status), trajlut::to_string(b.status), a.cost, rel, dq, std::abs(a.T - b.T),
                a.time.wall_s, b.time.wall_s, agree ? "same" : "DIFFERENT");
    std::fflush(stdout);
  }
  std::printf("# agreement: %d of %d cells reach the same optimum (%.1f%%)\n", same, n, 100.0 * same / std::max(1, n));
  return same == n ? 0 : 2;
}

int run_eval(const std::string& path, int n_cells, int repeats, bool gpu) {
  auto sc = std::make_shared<const Scenario>(trajlut::load_scenario(path));
  planner::SolverConfig config;
  config.use_seeds = false;
  config.max_starts = 1;
  if (gpu) config.backend = trajlut::collision::Backend::kCuda;
  planner::CellSolver solver(sc, config);
  planner::TrajectoryProblem& problem = solver.problem();
  planner::Evaluation e = problem.make_evaluation();
  std::printf("# %s: us per evaluation at each cell's one-start solution, %s collision (double), %d repeats, "
              "%d pairs, %d via points, %d collision rows\n",
              path.c_str(), gpu ? "GPU" : "CPU", repeats, static_cast<int>(solver.collision_model().model.pairs.size()),
              problem.n_via(), problem.n_collision_rows());
  std::printf("# grad: with gradient (an SLSQP iteration); value: without (a line-search step).  batch = the collision "
              "evaluate() call; rows = collision rows + chaining (collision - batch); terms = distance gradients "
              "chained per evaluation\n");
  std::printf("%6s %-10s | %8s %8s %8s %8s %6s %7s | %8s %8s %8s %8s\n", "cell", "status", "grad", "dyn", "batch",
              "rows", "terms", "coll%", "value", "dyn", "batch", "rows");
  double sum[2][4] = {};
  int n = 0;
  for (const auto id : spread_cells(*sc, n_cells)) {
    const auto params = sc->cell_params(id);
    const CellResult r = solver.solve(params, {});
    if (r.status == CellStatus::kFailed) continue;
    std::vector<double> x = r.coefficients;
    x.push_back(r.T);
    const trajlut::TargetTrajectory target(sc->target, sc->motion, sc->target_initial_state(params), sc->T_max);
    problem.set_target(&target);
    double row[2][4];
    long long terms = 0;
    for (int g = 0; g < 2; ++g) {
      problem.evaluate(x.data(), g == 0, e);  // warm-up (first GPU call of a shape, caches)
      problem.timers().reset();
      const auto t0 = std::chrono::steady_clock::now();
      for (int i = 0; i < repeats; ++i) problem.evaluate(x.data(), g == 0, e);
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const planner::ProblemTimers& tm = problem.timers();
      const double us = 1e6 / repeats;
      row[g][0] = wall * us;
      row[g][1] = tm.dynamics_s * us;
      row[g][2] = tm.batch_s * us;
      row[g][3] = (tm.collision_s - tm.batch_s) * us;
      if (g == 0) terms = tm.distance_gradients / repeats;
      for (int c = 0; c < 4; ++c) sum[g][c] += row[g][c];
    }
    problem.set_target(nullptr);
    ++n;
    std::printf("%6lld %-10s | %8.1f %8.1f %8.1f %8.1f %6lld %6.1f%% | %8.1f %8.1f %8.1f %8.1f\n",
                static_cast<long long>(id), trajlut::to_string(r.status), row[0][0], row[0][1], row[0][2], row[0][3],
                terms, 100.0 * (row[0][2] + row[0][3]) / row[0][0], row[1][0], row[1][1], row[1][2], row[1][3]);
    std::fflush(stdout);
  }
  if (n == 0) throw std::runtime_error("eval: every cell failed");
  std::printf("# mean over %d cells: grad %.1f us = dyn %.1f + batch %.1f + rows %.1f (collision %.1f%%); value %.1f "
              "us = dyn %.1f + batch %.1f + rows %.1f\n",
              n, sum[0][0] / n, sum[0][1] / n, sum[0][2] / n, sum[0][3] / n,
              100.0 * (sum[0][2] + sum[0][3]) / sum[0][0], sum[1][0] / n, sum[1][1] / n, sum[1][2] / n, sum[1][3] / n);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"trajlut-bench-planner: seconds per cell and their split, layout comparison, GPU/CPU agreement"};
  app.require_subcommand(1, 1);
  std::string path, layout = "softmin";
  int n_cells = 20, starts = -1;
  long long first = -1;
  bool fast = false, gpu = false;
  auto* cells = app.add_subcommand("cells", "Solve N spread cells and print the time split per cell");
  cells->add_option("scenario", path)->required();
  cells->add_option("--cells", n_cells);
  cells->add_flag("--fast", fast, "Seeds from solved neighbours");
  cells->add_flag("--gpu", gpu, "GPU collision (double)");
  cells->add_option("--layout", layout)->check(CLI::IsMember({"softmin", "per-via"}));
  cells->add_option("--starts", starts);
  cells->add_option("--first", first, "Cells first..first+N-1 (grid neighbours) instead of N spread cells");
  auto* lay = app.add_subcommand("layout", "Both collision layouts on the same cells (baseline)");
  lay->add_option("scenario", path)->required();
  lay->add_option("--cells", n_cells);
  auto* agree = app.add_subcommand("agree", "GPU (double) vs CPU collision: same optimum?");
  agree->add_option("scenario", path)->required();
  agree->add_option("--cells", n_cells);
  int repeats = 200;
  auto* eval = app.add_subcommand("eval", "Microseconds per NLP evaluation and their split (dynamics, batch, rows)");
  eval->add_option("scenario", path)->required();
  eval->add_option("--cells", n_cells);
  eval->add_option("--repeats", repeats)->check(CLI::PositiveNumber);
  eval->add_flag("--gpu", gpu, "GPU collision (double)");
  CLI11_PARSE(app, argc, argv);
  try {
    if (*cells) return run_cells(path, n_cells, fast, gpu, layout, starts, first);
    if (*lay) return run_layout(path, n_cells);
    if (*eval) return run_eval(path, n_cells, repeats, gpu);
    return run_agree(path, n_cells);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "trajlut-bench-planner: %s\n", e.what());
    return 1;
  }
}
