// trajlut-bench-planner: seconds per cell and where they go, for a shipped
// scenario, plus the layout comparison and the GPU-vs-CPU agreement check.
//
//   trajlut-bench-planner cells  SCENARIO [--cells N] [--first F] [--fast] [--gpu] [--layout per-via|softmin] [--starts K] [--plain]
//   trajlut-bench-planner layout SCENARIO [--cells N]
//   trajlut-bench-planner agree  SCENARIO [--cells N]        (needs a GPU)
//   trajlut-bench-planner eval   SCENARIO [--cells N] [--repeats R] [--gpu]
//   trajlut-bench-planner seeds  SCENARIO [--cells N] [--points P] [--neighbours K] [--seed-table T.sqlite]
//   trajlut-bench-planner stall  SCENARIO --points P --seed-table T.sqlite [--stride K] [--part I --parts N] [--plain]
//   trajlut-bench-planner floor  SCENARIO [--cells N] [--points P] [--plain]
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
// The call is overlapped with the CPU work that does not need it (as the planner runs); each
// evaluation is also timed with the call finished at once, so the table shows how much of the
// call the CPU work hid (on the CPU path nothing: the CPU evaluator computes in finish).
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "trajlut/common/scenario.h"
#include "trajlut/gpu_collision/batch.h"
#if defined(TRAJLUT_HAVE_CUDA)
#include "trajlut/gpu_collision/batch_cuda.h"
#endif
#include "trajlut/store/lookup_table.h"
#include "trajlut/planner/cell_solver.h"
#include "trajlut/planner/initial_guess.h"
#include "trajlut/planner/preconditioned_problem.h"
#include "trajlut/planner/slsqp.h"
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
  long long iterations = 0, evaluations = 0;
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
    iterations += r.iterations;
    evaluations += r.evaluations;
  }
};

int run_cells(const std::string& path, int n_cells, bool fast, bool gpu, const std::string& layout, int starts,
              long long first, bool gradients_when_asked, bool cpu_rows, bool plain = false) {
  auto sc = std::make_shared<const Scenario>(trajlut::load_scenario(path));
  planner::SolverConfig config;
  config.use_seeds = fast;
  config.precondition = !plain;
  config.gradient_every_evaluation = !gradients_when_asked;
  config.max_starts = starts;
  if (gpu) config.backend = trajlut::collision::Backend::kCuda;
  planner::ProblemOptions options;
  options.layout = layout == "per-via" ? planner::CollisionLayout::kPerViaPoint : planner::CollisionLayout::kSoftMinPerPair;
  options.softmin_rows_on_device = !cpu_rows;
  planner::CellSolver solver(sc, config, options);
  std::vector<std::int64_t> ids;
  if (first >= 0) {
    for (std::int64_t id = first; id < std::min<std::int64_t>(first + n_cells, sc->n_cells()); ++id) ids.push_back(id);
  } else {
    ids = spread_cells(*sc, n_cells);
  }
  std::printf("# %s: %s, %s collision (double), soft-min rows chained on the %s, gradients %s, %s layout, "
              "%d collision rows + %d velocity rows, %d pairs, %d via points\n",
              path.c_str(), fast ? "fast (neighbour seeds)" : "baseline (cold starts)", gpu ? "GPU" : "CPU",
              solver.problem().rows_on_device() ? "GPU" : "CPU",
              gradients_when_asked ? "when SLSQP asks" : "at every evaluation", layout.c_str(), solver.problem().n_collision_rows(),
              solver.problem().n_velocity_rows(), static_cast<int>(solver.collision_model().model.pairs.size()),
              solver.problem().n_via());
  std::printf("# check: min signed distance on a grid 10x finer, at the via points and between them (margin %.3f m)\n",
              sc->safety_margin);
  std::printf("%6s %-10s %9s %7s %7s | %7s %7s %7s %7s %7s | %5s %5s %3s | %8s %8s %9s %9s %9s | %s\n", "cell", "status",
              "cost", "T", "viol", "wall", "coll", "gpuw", "dyn", "solver", "iter", "evals", "st", "d_via", "d_betw", "dp",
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
    std::printf("%6lld %-10s %9.4g %7.3f %7.1e | %7.3f %7.3f %7.3f %7.3f %7.3f | %5d %5d %3d | %8.4f %8.4f %9.2e %9.2e %9.2e | %s\n",
                static_cast<long long>(id), trajlut::to_string(r.status), r.cost, r.T, r.max_violation, r.time.wall_s,
                r.time.collision_s, r.time.gpu_wait_s, r.time.dynamics_s, r.time.solver_s, r.iterations, r.evaluations, r.starts,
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
  std::printf("# seconds per cell: wall %.4f = collision %.4f (gpu wait %.4f) + dynamics %.4f + solver %.4f; "
              "collision share %.1f%%; per cell %.1f iterations, %.1f evaluations\n",
              tot.wall / n, tot.collision / n, tot.gpu_wait / n, tot.dynamics / n, tot.solver / n,
              100.0 * tot.collision / std::max(1e-300, tot.wall), double(tot.iterations) / n, double(tot.evaluations) / n);
  if (tot.converged == 0) {
    std::printf("# converged cells, re-checked 10x finer: none converged\n");
  } else {
    std::printf("# converged cells, re-checked 10x finer: worst d at via %.5f m, worst d between via %.5f m "
                "(margin %.3f), worst terminal error / tolerance %.3g, worst limit excess %.3g\n",
                tot.worst_via, tot.worst_between, sc->safety_margin, tot.worst_terminal_rel, tot.worst_limits);
  }
  return 0;
}

int run_layout(const std::string& path, int n_cells) {
  for (const char* layout : {"softmin", "per-via"}) run_cells(path, n_cells, false, false, layout, -1, -1, false, false);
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
  // The planner as it runs (the collision call overlapped with the CPU work
  // that does not need its results) and the same problem with the call
  // finished right after it is begun (its whole latency exposed): same bits,
  // so the difference of their batch times is the part of the call hidden.
  planner::CellSolver solver(sc, config);
  planner::ProblemOptions sequential_options;
  sequential_options.overlap_collision = false;
  planner::CellSolver sequential(sc, config, sequential_options);
  planner::TrajectoryProblem* problems[2] = {&solver.problem(), &sequential.problem()};
  planner::Evaluation e = problems[0]->make_evaluation();
  std::printf("# %s: us per evaluation at each cell's one-start solution, %s collision (double), %d repeats, "
              "%d pairs, %d via points, %d collision rows\n",
              path.c_str(), gpu ? "GPU" : "CPU", repeats, static_cast<int>(solver.collision_model().model.pairs.size()),
              problems[0]->n_via(), problems[0]->n_collision_rows());
  std::printf("# grad: with gradient (an SLSQP iteration); value: without (a line-search step).  batch = the collision "
              "call on the caller's thread (begin_evaluate + finish); rows = collision rows + chaining (collision - "
              "batch); wait = blocked in finish (GPU); window = CPU work between begin and finish (the call runs "
              "meanwhile); seq = the same evaluation with the call finished at once (seqbatch: its whole time); "
              "hidden = seqbatch - batch; terms = distance gradients chained per evaluation; coll%% = (batch + rows) / "
              "grad\n");
  std::printf("%6s %-10s | %8s %8s %8s %8s %8s %8s %6s %7s | %8s %8s %8s | %8s %8s %8s %8s %8s | %8s %8s\n", "cell",
              "status", "grad", "dyn", "batch", "wait", "window", "rows", "terms", "coll%", "seq", "seqbatch",
              "hidden", "value", "dyn", "batch", "wait", "rows", "seq", "seqbatch");
  // Per kind (0 grad, 1 value) and mode (0 overlapped, 1 sequential): wall, dyn, batch, wait, window, rows.
  constexpr int kCols = 6;
  double sum[2][2][kCols] = {};
  // Per kind, the GPU call's host side summed over the last call of each cell
  // (the CUDA evaluator's CallProfile), and how many of them went as one graph.
  struct HostSplit {
    double prepare = 0, select = 0, enqueue = 0, wait = 0, finish = 0;
    int calls = 0, graphs = 0;
  } host[2];
  std::string host_plan;
  int n = 0;
  for (const auto id : spread_cells(*sc, n_cells)) {
    const auto params = sc->cell_params(id);
    const CellResult r = solver.solve(params, {});
    if (r.status == CellStatus::kFailed) continue;
    std::vector<double> x = r.coefficients;
    x.push_back(r.T);
    const trajlut::TargetTrajectory target(sc->target, sc->motion, sc->target_initial_state(params), sc->T_max);
    double row[2][2][kCols];
    long long terms = 0;
    for (planner::TrajectoryProblem* p : problems) p->set_target(&target);
    for (int g = 0; g < 2; ++g) {
      for (int m = 0; m < 2; ++m) {
        planner::TrajectoryProblem& problem = *problems[m];
        problem.evaluate(x.data(), g == 0, e);  // warm-up (first GPU call of a shape, caches)
        problem.timers().reset();
        const auto t0 = std::chrono::steady_clock::now();
        for (int i = 0; i < repeats; ++i) problem.evaluate(x.data(), g == 0, e);
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const planner::ProblemTimers& tm = problem.timers();
        const double us = 1e6 / repeats;
        const double cols[kCols] = {wall, tm.dynamics_s, tm.batch_s, tm.gpu_wait_s, tm.overlap_s,
                                    tm.collision_s - tm.batch_s};
        for (int c = 0; c < kCols; ++c) {
          row[g][m][c] = cols[c] * us;
          sum[g][m][c] += row[g][m][c];
        }
        if (g == 0 && m == 0) terms = tm.distance_gradients / repeats;
#if defined(TRAJLUT_HAVE_CUDA)
        // The host side of the last call (the CUDA evaluator's profile).
        if (const auto* cuda = dynamic_cast<const trajlut::collision::cuda::CudaEvaluator<double>*>(&problem.evaluator());
            cuda != nullptr && m == 0) {
          const auto& pr = cuda->last_profile();
          HostSplit& h = host[g];
          h.prepare += pr.prepare_us;
          h.select += pr.select_us;
          h.enqueue += pr.enqueue_us;
          h.wait += pr.wait_us;
          h.finish += pr.finish_us;
          ++h.calls;
          h.graphs += pr.graph;
          host_plan = trajlut::collision::cuda::call_plan_name(cuda->plan());
        }
#endif
      }
    }
    for (planner::TrajectoryProblem* p : problems) p->set_target(nullptr);
    ++n;
    const auto& G = row[0];
    const auto& V = row[1];
    std::printf("%6lld %-10s | %8.1f %8.1f %8.1f %8.1f %8.1f %8.1f %6lld %6.1f%% | %8.1f %8.1f %8.1f | %8.1f %8.1f %8.1f "
                "%8.1f %8.1f | %8.1f %8.1f\n",
                static_cast<long long>(id), trajlut::to_string(r.status), G[0][0], G[0][1], G[0][2], G[0][3], G[0][4],
                G[0][5], terms, 100.0 * (G[0][2] + G[0][5]) / G[0][0], G[1][0], G[1][2], G[1][2] - G[0][2], V[0][0],
                V[0][1], V[0][2], V[0][3], V[0][5], V[1][0], V[1][2]);
    std::fflush(stdout);
  }
  if (n == 0) throw std::runtime_error("eval: every cell failed");
  const auto mean = [&](int g, int m, int c) { return sum[g][m][c] / n; };
  std::printf("# mean over %d cells: grad %.1f us = dyn %.1f + batch %.1f (wait %.1f) + rows %.1f (collision %.1f%%), "
              "window %.1f; sequential grad %.1f, batch %.1f: hidden %.1f us per evaluation; value %.1f us = dyn %.1f + "
              "batch %.1f (wait %.1f) + rows %.1f; sequential value %.1f, batch %.1f\n",
              n, mean(0, 0, 0), mean(0, 0, 1), mean(0, 0, 2), mean(0, 0, 3), mean(0, 0, 5),
              100.0 * (mean(0, 0, 2) + mean(0, 0, 5)) / mean(0, 0, 0), mean(0, 0, 4), mean(0, 1, 0), mean(0, 1, 2),
              mean(0, 1, 2) - mean(0, 0, 2), mean(1, 0, 0), mean(1, 0, 1), mean(1, 0, 2), mean(1, 0, 3), mean(1, 0, 5),
              mean(1, 1, 0), mean(1, 1, 2));
  for (int g = 0; g < 2; ++g) {
    const HostSplit& h = host[g];
    if (h.calls == 0) continue;
    const double k = 1.0 / h.calls;
    std::printf("# GPU call, host side, %s (the last call per cell): prepare %.1f (cudaSetDevice %.1f) + enqueue %.1f "
                "+ wait %.1f + finish %.1f us; kernels as one graph in %d of %d (plan %s)\n",
                g == 0 ? "with gradient" : "value only", h.prepare * k, h.select * k, h.enqueue * k, h.wait * k,
                h.finish * k, h.graphs, h.calls, host_plan.c_str());
  }
  return 0;
}

// The studies' scenario: the file's, every axis refined to `points`.
std::shared_ptr<const Scenario> refined_scenario(const std::string& path, int points) {
  trajlut::Scenario sc = trajlut::load_scenario(path);
  for (auto& a : sc.axes) a.n = points;
  return std::make_shared<const Scenario>(std::move(sc));
}
// Whether a seed table holds the refined scenario's grid; says why not on stderr.
bool same_grid(const char* study, const trajlut::lookup::LookupTable& table, const std::string& table_path,
               const Scenario& sc, int points) {
  const auto& axes = table.job().axes;
  if (axes.size() == sc.axes.size() &&
      std::all_of(axes.begin(), axes.end(), [&](const auto& a) { return a.points == points; }))
    return true;
  std::fprintf(stderr, "%s: %s does not hold a grid of %d points on each of the scenario's %zu axes (--points)\n",
               study, table_path.c_str(), points, sc.axes.size());
  return false;
}

// Records every gradient evaluation (an SLSQP iteration) of a run: cost, feasibility, x.
class TracedProblem final : public planner::SmoothProblem {
 public:
  struct Point {
    double cost, violation;
    bool feasible;
    std::vector<double> x;
  };
  explicit TracedProblem(planner::SmoothProblem& inner) : inner_(inner) {}
  int n_x() const override { return inner_.n_x(); }
  int n_ineq() const override { return inner_.n_ineq(); }
  int n_eq() const override { return inner_.n_eq(); }
  const std::vector<double>& lower_bounds() const override { return inner_.lower_bounds(); }
  const std::vector<double>& upper_bounds() const override { return inner_.upper_bounds(); }
  const std::vector<double>& ineq_tolerance() const override { return inner_.ineq_tolerance(); }
  const std::vector<double>& eq_tolerance() const override { return inner_.eq_tolerance(); }
  std::string ineq_name(int i) const override { return inner_.ineq_name(i); }
  std::string eq_name(int i) const override { return inner_.eq_name(i); }
  void evaluate(const double* x, bool with_gradient, planner::Evaluation& out) override {
    inner_.evaluate(x, with_gradient, out);
    if (!with_gradient) return;
    std::vector<double> xv(x, x + n_x());
    trace.push_back({out.cost, planner::max_violation(inner_, xv, out), planner::is_feasible(inner_, xv, out), xv});
  }
  std::vector<Point> trace;

 private:
  planner::SmoothProblem& inner_;
};


// x = s .* y: SLSQP sees y (its first quasi-Newton Hessian is the identity in y), the
// problem x.  For the study of variable scaling only (the planner runs unscaled).
class ScaledProblem final : public planner::SmoothProblem {
 public:
  ScaledProblem(planner::SmoothProblem& inner, std::vector<double> scale)
      : inner_(inner), s_(std::move(scale)), x_(s_.size()), lb_(s_.size()), ub_(s_.size()) {
    for (size_t i = 0; i < s_.size(); ++i) {
      lb_[i] = inner.lower_bounds()[i] / s_[i];
      ub_[i] = inner.upper_bounds()[i] / s_[i];
    }
  }
  int n_x() const override { return inner_.n_x(); }
  int n_ineq() const override { return inner_.n_ineq(); }
  int n_eq() const override { return inner_.n_eq(); }
  const std::vector<double>& lower_bounds() const override { return lb_; }
  const std::vector<double>& upper_bounds() const override { return ub_; }
  const std::vector<double>& ineq_tolerance() const override { return inner_.ineq_tolerance(); }
  const std::vector<double>& eq_tolerance() const override { return inner_.eq_tolerance(); }
  std::string ineq_name(int i) const override { return inner_.ineq_name(i); }
  std::string eq_name(int i) const override { return inner_.eq_name(i); }
  void evaluate(const double* y, bool with_gradient, planner::Evaluation& out) override {
    const size_t n = s_.size();
    for (size_t i = 0; i < n; ++i) x_[i] = s_[i] * y[i];
    inner_.evaluate(x_.data(), with_gradient, out);
    if (!with_gradient) return;
    for (size_t i = 0; i < n; ++i) out.cost_grad[i] *= s_[i];
    for (size_t r = 0; r < out.ineq.size(); ++r)
      for (size_t i = 0; i < n; ++i) out.ineq_jac[r * n + i] *= s_[i];
    for (size_t r = 0; r < out.eq.size(); ++r)
      for (size_t i = 0; i < n; ++i) out.eq_jac[r * n + i] *= s_[i];
  }
  std::vector<double> to_y(const std::vector<double>& x) const {
    std::vector<double> y(x.size());
    for (size_t i = 0; i < x.size(); ++i) y[i] = x[i] / s_[i];
    return y;
  }
  std::vector<double> to_x(const std::vector<double>& y) const {
    std::vector<double> x(y.size());
    for (size_t i = 0; i < y.size(); ++i) x[i] = s_[i] * y[i];
    return x;
  }

 private:
  planner::SmoothProblem& inner_;
  std::vector<double> s_;
  std::vector<double> x_, lb_, ub_;
};

// The study of task "why does a seeded cell need ~96 iterations": for N random interior
// cells of the grid refined to P points per axis, the baseline (4 cold starts, best kept),
// then one SLSQP run seeded from each axis neighbour's baseline solution and one from the
// cell's own solution (the floor: re-confirming an optimum), each traced per iteration.
// With a seed table (a `trajlut run` table of the same scenario and grid), the neighbours'
// solutions are read from it instead: the seeds a table run hands out, not the baseline's.
int run_seed_study(const std::string& path, int n_cells, int points, int max_neighbours, double scale_ctrl,
                   double scale_T, const std::string& seed_table) {
  const auto sc = refined_scenario(path, points);
  planner::SolverConfig cold_cfg;
  cold_cfg.use_seeds = false;
  planner::CellSolver solver(sc, cold_cfg);
  planner::TrajectoryProblem& problem = solver.problem();
  const planner::SlsqpSettings settings = planner::slsqp_settings(*sc);
  std::optional<trajlut::lookup::LookupTable> table;
  if (!seed_table.empty()) {
    table.emplace(trajlut::lookup::LookupTable::open(seed_table));
    if (!same_grid("seeds", *table, seed_table, *sc, points)) return 2;
  }
  std::mt19937_64 rng(12345);
  std::printf("# %s refined to %d points per axis (%lld cells); %d random interior cells; seeds: axis neighbours' "
              "%s solutions; seeded runs see x = s y with s = %g (control points), %g (T)\n",
              path.c_str(), points, static_cast<long long>(sc->n_cells()), n_cells,
              seed_table.empty() ? "baseline" : "table", scale_ctrl, scale_T);
  std::printf("# per run: it = SLSQP iterations; it_feas = first feasible iterate; it_1e3/it_1e6 = first feasible "
              "iterate with cost within 1e-3/1e-6 rel of the run's end; same = end is the baseline's optimum "
              "(cost 1e-6 rel, q_via 1e-4 rad)\n");
  std::printf("%6s %-9s %6s | %5s %9s %9s | %4s %7s %6s %6s %6s | %9s %8s %8s %s\n", "cell", "seed", "from",
              "iters", "cost0", "viol0", "it", "it_feas", "it_1e3", "it_1e6", "stat", "cost", "rel_base", "dq_base",
              "same");
  if (table) {
    std::printf("# neighbours' solutions from %s (job %llu, %zu stored cells), not solved here\n", seed_table.c_str(),
                static_cast<unsigned long long>(table->job().job_id), table->n_stored());
  }
  const int n_ax = static_cast<int>(sc->axes.size());
  planner::Evaluation e = problem.make_evaluation();
  // A neighbour's solution: the baseline's, or the table's (failed when it has none).  Kept
  // per cell: the linear and quadratic extrapolations along an axis share the cell two steps
  // back, and the baseline solver is deterministic, so solving it once gives the same seeds.
  std::map<std::int64_t, CellResult> solved;
  const auto neighbour = [&](std::int64_t cell) -> const CellResult& {
    const auto found = solved.find(cell);
    if (found != solved.end()) return found->second;
    CellResult r;
    if (!table) {
      r = solver.solve(sc->cell_params(cell), {});
    } else {
      const trajlut::lookup::StoredCell stored = table->cell(static_cast<std::uint64_t>(cell));
      r = stored.result;
      if (!stored.has_result) r.status = CellStatus::kFailed;
    }
    return solved.emplace(cell, std::move(r)).first->second;
  };
  long long sum_it[3] = {}, n_runs[3] = {}, n_same[3] = {};
  for (int c = 0; c < n_cells; ++c) {
    std::vector<int> idx(n_ax);
    // Interior, and at least 2 from the lower end so the extrapolation has two cells before it.
    for (auto& i : idx) i = std::min(points - 2, 2 + static_cast<int>(rng() % static_cast<unsigned>(points - 3)));
    const std::int64_t id = sc->cell_id(idx);
    const auto params = sc->cell_params(id);
    const CellResult b = solver.solve(params, {});
    std::printf("%6lld %-9s %6s | %5d %9s %9s | %4s %7s %6s %6s %6s | %9.5g %8s %8s %s\n", static_cast<long long>(id),
                "baseline", "-", b.iterations, "-", "-", "-", "-", "-", "-", trajlut::to_string(b.status), b.cost, "-",
                "-", "-");
    sum_it[0] += b.iterations;
    ++n_runs[0];
    if (b.status != CellStatus::kConverged) continue;
    std::vector<std::pair<std::string, CellResult>> sources;
    sources.push_back({"self", b});
    // Per axis: the -1 neighbour alone, the linear extrapolation 2 x(-1) - x(-2) from the
    // two cells before it (a table swept from the corner has both solved), and the midpoint of
    // the -1 and +1 neighbours.
    auto combine = [](const CellResult& p, const CellResult& q, double wp, double wq) {
      CellResult r = p;
      for (size_t i = 0; i < r.coefficients.size(); ++i) r.coefficients[i] = wp * p.coefficients[i] + wq * q.coefficients[i];
      r.T = wp * p.T + wq * q.T;
      return r;
    };
    for (int a = 0; a < n_ax && static_cast<int>(sources.size()) <= max_neighbours; ++a) {
      std::vector<int> ni = idx;
      ni[a] = idx[a] - 1;
      const CellResult m1 = neighbour(sc->cell_id(ni));
      ni[a] = idx[a] + 1;
      const CellResult p1 = neighbour(sc->cell_id(ni));
      const std::string ax = sc->axes[a].name;
      if (m1.status == CellStatus::kConverged) sources.push_back({ax + "-", m1});
      if (idx[a] >= 2) {
        ni[a] = idx[a] - 2;
        const CellResult m2 = neighbour(sc->cell_id(ni));
        if (m1.status == CellStatus::kConverged && m2.status == CellStatus::kConverged) {
          sources.push_back({ax + "-ex", combine(m1, m2, 2.0, -1.0)});
        }
      }
      if (m1.status == CellStatus::kConverged && p1.status == CellStatus::kConverged) {
        sources.push_back({ax + "-mid", combine(m1, p1, 0.5, 0.5)});
      }
      // Quadratic extrapolation 3 x(-1) - 3 x(-2) + x(-3) where three cells lie before it.
      if (idx[a] >= 3 && m1.status == CellStatus::kConverged) {
        ni[a] = idx[a] - 2;
        const CellResult m2 = neighbour(sc->cell_id(ni));
        ni[a] = idx[a] - 3;
        const CellResult m3 = neighbour(sc->cell_id(ni));
        if (m2.status == CellStatus::kConverged && m3.status == CellStatus::kConverged) {
          CellResult q = combine(m1, m2, 3.0, -3.0);
          for (size_t i = 0; i < q.coefficients.size(); ++i) q.coefficients[i] += m3.coefficients[i];
          q.T += m3.T;
          sources.push_back({ax + "-ex2", q});
        }
      }
    }
    const trajlut::TargetTrajectory target(sc->target, sc->motion, sc->target_initial_state(params), sc->T_max);
    problem.set_target(&target);
    for (const auto& [name, src] : sources) {
      std::vector<double> x0 = src.coefficients;
      x0.push_back(src.T);
      // Into the bounds, as CellSolver and run_slsqp do (an extrapolated T can leave [T_min, T_max]).
      for (size_t k = 0; k < x0.size(); ++k) x0[k] = std::clamp(x0[k], problem.lower_bounds()[k], problem.upper_bounds()[k]);
      problem.evaluate(x0.data(), false, e);
      const double cost0 = e.cost, viol0 = planner::max_violation(problem, x0, e);
      std::vector<double> scale(x0.size(), scale_ctrl);
      scale.back() = scale_T;
      ScaledProblem scaled(problem, scale);
      TracedProblem traced(scaled);
      planner::SlsqpRun run = planner::run_slsqp(traced, scaled.to_y(x0), settings);
      run.x = scaled.to_x(run.x);
      for (auto& p : traced.trace) p.x = scaled.to_x(p.x);
      problem.evaluate(run.x.data(), false, e);
      const bool feasible = planner::is_feasible(problem, run.x, e);
      const double cost_end = e.cost;
      double dq = 0;
      for (int k = 0; k < problem.n_via(); ++k) {
        for (int j = 0; j < problem.n_joints(); ++j) {
          dq = std::max(dq, std::abs(problem.q_via()[k][j] - b.q_via[static_cast<size_t>(k) * problem.n_joints() + j]));
        }
      }
      const double rel = std::abs(cost_end - b.cost) / std::abs(b.cost);
      const bool same = feasible && rel <= 1e-6 && dq <= 1e-4;
      int it_feas = -1, it3 = -1, it6 = -1;
      for (size_t i = 0; i < traced.trace.size(); ++i) {
        const auto& p = traced.trace[i];
        if (!p.feasible) continue;
        if (it_feas < 0) it_feas = static_cast<int>(i);
        const double r = std::abs(p.cost - cost_end) / std::abs(cost_end);
        if (it3 < 0 && r <= 1e-3) it3 = static_cast<int>(i);
        if (it6 < 0 && r <= 1e-6) it6 = static_cast<int>(i);
      }
      const int kind = name == "self" ? 1 : 2;
      sum_it[kind] += run.iterations;
      ++n_runs[kind];
      n_same[kind] += same;
      std::printf("%6lld %-9s %6s | %5d %9.4g %9.2e | %4s %7d %6d %6d %6s | %9.5g %8.1e %8.1e %s  %s\n",
                  static_cast<long long>(id), kind == 1 ? "self" : "neighbour", name.c_str(), run.iterations,
                  cost0, viol0, "", it_feas, it3, it6, feasible ? "feas" : "INFEAS", cost_end, rel, dq,
                  same ? "same" : "other", run.reason.c_str());
      std::fflush(stdout);
    }
    problem.set_target(nullptr);
  }
  std::printf("# mean SLSQP iterations: baseline cell %.1f (%lld cells); self-seeded run %.1f (%lld, same optimum %lld); "
              "neighbour-seeded run %.1f (%lld, same optimum as the baseline %lld)\n",
              double(sum_it[0]) / std::max(1LL, n_runs[0]), n_runs[0], double(sum_it[1]) / std::max(1LL, n_runs[1]),
              n_runs[1], n_same[1], double(sum_it[2]) / std::max(1LL, n_runs[2]), n_runs[2], n_same[2]);
  return 0;
}


// The study of "can a start be stopped once it is clearly not going to be feasible": for
// every cell of the grid refined to P points per axis (or every K-th: --stride), the
// scenario's cold starts and one run from each converged axis neighbour of a seed table,
// each traced per SLSQP iteration, preconditioned as CellSolver runs them (--plain: in x,
// as planner version 1 ran).  One line per run: cell, kind, start, whether its end is
// feasible, iterations, NLopt's reason, the end's cost, then the scaled violation at each iteration
// (max over rows of violation / tolerance, bounds by their raw excess; 0 = feasible).
// The lines are the data; the stop rules are judged from them offline.
int run_stall_study(const std::string& path, int points, int stride, int part, int parts, const std::string& seed_table,
                    bool preconditioned) {
  const auto sc = refined_scenario(path, points);
  planner::SolverConfig cold_cfg;
  cold_cfg.use_seeds = false;
  planner::CellSolver solver(sc, cold_cfg);
  planner::TrajectoryProblem& problem = solver.problem();
  planner::SlsqpSettings settings = planner::slsqp_settings(*sc);
  // Gradients only when SLSQP asks: the trace is then its iterates, not its line-search trial
  // points (the iterates are the same bits either way, see SlsqpSettings).
  settings.gradient_every_evaluation = false;
  auto table = trajlut::lookup::LookupTable::open(seed_table);
  if (!same_grid("stall", table, seed_table, *sc, points)) return 2;
  const int n_ax = static_cast<int>(sc->axes.size());
  planner::Evaluation e = problem.make_evaluation();
  const auto scaled_violation = [&](const std::vector<double>& x, const planner::Evaluation& ev) {
    double v = 0;
    const auto& ti = problem.ineq_tolerance();
    const auto& te = problem.eq_tolerance();
    for (size_t r = 0; r < ev.ineq.size(); ++r) v = std::max(v, std::max(0.0, ev.ineq[r]) / ti[r]);
    for (size_t r = 0; r < ev.eq.size(); ++r) v = std::max(v, std::abs(ev.eq[r]) / te[r]);
    for (size_t i = 0; i < x.size(); ++i)
      v = std::max({v, problem.lower_bounds()[i] - x[i], x[i] - problem.upper_bounds()[i]});
    return v;
  };
  std::printf("# %s refined to %d points per axis, every %d-th cell (part %d of %d); seeds from %s\n", path.c_str(),
              points, stride, part, parts, seed_table.c_str());
  std::printf("# cell kind start end iterations reason cost | scaled violation per iteration\n");
  for (std::int64_t id = 0; id < sc->n_cells(); id += stride) {
    if ((id / stride) % parts != part) continue;
    const auto params = sc->cell_params(id);
    const trajlut::TargetTrajectory target(sc->target, sc->motion, sc->target_initial_state(params), sc->T_max);
    problem.set_target(&target);
    std::vector<std::pair<std::string, std::vector<double>>> runs;
    for (auto& x : planner::heuristic_guesses(*sc, target, problem, sc->solver.starts)) runs.push_back({"cold", std::move(x)});
    const std::vector<int> idx = sc->cell_indices(id);
    for (int a = 0; a < n_ax; ++a) {
      for (const int d : {-1, 1}) {
        std::vector<int> ni = idx;
        ni[a] += d;
        if (ni[a] < 0 || ni[a] >= points) continue;
        const trajlut::lookup::StoredCell nb = table.cell(static_cast<std::uint64_t>(sc->cell_id(ni)));
        if (!nb.has_result || nb.result.status != CellStatus::kConverged) continue;
        std::vector<double> x = nb.result.coefficients;
        x.push_back(nb.result.T);
        runs.push_back({"seed", std::move(x)});
      }
    }
    int k = 0;
    for (auto& [kind, x0] : runs) {
      for (size_t i = 0; i < x0.size(); ++i) x0[i] = std::clamp(x0[i], problem.lower_bounds()[i], problem.upper_bounds()[i]);
      planner::SlsqpRun run;
      TracedProblem traced(problem);
      if (preconditioned) {
        planner::PreconditionedProblem pre(problem);
        TracedProblem traced_y(pre);
        run = planner::run_slsqp(traced_y, pre.to_y(x0), settings);
        run.x = pre.to_x_within_bounds(run.x);
        for (auto& p : traced_y.trace) traced.trace.push_back({p.cost, p.violation, p.feasible, pre.to_x_within_bounds(p.x)});
      } else {
        run = planner::run_slsqp(traced, x0, settings);
      }
      problem.evaluate(run.x.data(), false, e);
      const bool feasible = planner::is_feasible(problem, run.x, e);
      std::printf("%lld %s %d %s %d %s %.9g |", static_cast<long long>(id), kind.c_str(), k++, feasible ? "feas" : "infeas",
                  run.iterations, run.reason.c_str(), e.cost);
      for (const auto& p : traced.trace) {
        problem.evaluate(p.x.data(), false, e);
        std::printf(" %.3g", scaled_violation(p.x, e));
      }
      std::printf("\n");
      std::fflush(stdout);
    }
    problem.set_target(nullptr);
  }
  return 0;
}

// The least a seed can cost: N cells spread over the grid refined to P points per axis, each
// solved cold (the serial baseline: every start, the best kept), then solved again by the same
// CellSolver path a worker runs with the cell's own optimum as its only seed (one start, no
// heuristic).  No neighbour's solution is closer to the cell's optimum than that optimum itself,
// so the seeded run's SLSQP iterations are what re-confirming an optimum costs: the floor under
// a table's seeded cells (what bounds the node ratio).  --plain: SLSQP in x, not preconditioned.
int run_floor_study(const std::string& path, int n_cells, int points, bool plain) {
  const auto sc = refined_scenario(path, points);
  planner::SolverConfig cold_cfg;
  cold_cfg.use_seeds = false;
  cold_cfg.precondition = !plain;
  planner::SolverConfig self_cfg = cold_cfg;
  self_cfg.use_seeds = true;
  self_cfg.max_seeded_starts = 1;
  planner::CellSolver cold(sc, cold_cfg);
  planner::CellSolver self(sc, self_cfg);
  std::printf("# %s refined to %d points per axis (%lld cells), %d spread cells, SLSQP %s\n", path.c_str(), points,
              static_cast<long long>(sc->n_cells()), n_cells, plain ? "in x (plain)" : "preconditioned");
  std::printf("%6s %-10s %6s %6s %8s | %-10s %6s %6s %8s %9s %s\n", "cell", "cold", "iters", "evals", "wall_s", "self",
              "iters", "evals", "wall_s", "rel_dcost", "params");
  Totals t_cold, t_self;
  int n_same = 0;
  for (const std::int64_t id : spread_cells(*sc, n_cells)) {
    const auto params = sc->cell_params(id);
    const CellResult c = cold.solve(params, {});
    t_cold.add(c);
    if (c.status != CellStatus::kConverged) {
      std::printf("%6lld %-10s %6d %6d %8.3f | %-10s %6s %6s %8s %9s %s\n", static_cast<long long>(id),
                  trajlut::to_string(c.status), c.iterations, c.evaluations, c.time.wall_s, "-", "-", "-", "-", "-",
                  param_text(*sc, params).c_str());
      continue;
    }
    const CellResult r = self.solve(params, {trajlut::Seed{c.T, c.coefficients}});
    t_self.add(r);
    const double rel = std::abs(r.cost - c.cost) / std::max(std::abs(c.cost), 1e-300);
    n_same += r.status == CellStatus::kConverged && rel <= 1e-6;
    std::printf("%6lld %-10s %6d %6d %8.3f | %-10s %6d %6d %8.3f %9.1e %s\n", static_cast<long long>(id),
                trajlut::to_string(c.status), c.iterations, c.evaluations, c.time.wall_s, trajlut::to_string(r.status),
                r.iterations, r.evaluations, r.time.wall_s, rel, param_text(*sc, params).c_str());
    std::fflush(stdout);
  }
  const auto mean = [](double v, int n) { return n > 0 ? v / n : 0.0; };
  std::printf("# cold: %d cells (%d converged), %.1f iterations, %.1f evaluations, %.3f s per cell\n", t_cold.n,
              t_cold.converged, mean(double(t_cold.iterations), t_cold.n), mean(double(t_cold.evaluations), t_cold.n),
              mean(t_cold.wall, t_cold.n));
  std::printf("# seeded with its own optimum: %d cells (%d converged, %d at the same cost within 1e-6), %.1f iterations, "
              "%.1f evaluations, %.3f s per cell\n",
              t_self.n, t_self.converged, n_same, mean(double(t_self.iterations), t_self.n),
              mean(double(t_self.evaluations), t_self.n), mean(t_self.wall, t_self.n));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"trajlut-bench-planner: seconds per cell and their split, layout comparison, GPU/CPU agreement"};
  app.require_subcommand(1, 1);
  std::string path, layout = "softmin";
  int n_cells = 20, starts = -1;
  long long first = -1;
  bool fast = false, gpu = false, gradients_when_asked = false, cpu_rows = false;
  auto* cells = app.add_subcommand("cells", "Solve N spread cells and print the time split per cell");
  cells->add_option("scenario", path)->required();
  cells->add_option("--cells", n_cells);
  cells->add_flag("--fast", fast, "Seeds from solved neighbours");
  cells->add_flag("--gpu", gpu, "GPU collision (double)");
  cells->add_option("--layout", layout)->check(CLI::IsMember({"softmin", "per-via"}));
  cells->add_option("--starts", starts);
  cells->add_option("--first", first, "Cells first..first+N-1 (grid neighbours) instead of N spread cells");
  cells->add_flag("--gradients-when-asked", gradients_when_asked,
                  "Gradients only when SLSQP asks for them (not at line-search trial points)");
  bool plain = false;
  cells->add_flag("--plain", plain, "SLSQP in the plain variables x (not preconditioned, see preconditioned_problem.h)");
  cells->add_flag("--cpu-rows", cpu_rows, "With --gpu: the CPU chains the soft-min rows (not the GPU)");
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
  int points = 5, neighbours = 4;
  auto* seeds = app.add_subcommand("seeds", "Study: SLSQP iterations of runs seeded from neighbours vs cold, traced");
  seeds->add_option("scenario", path)->required();
  seeds->add_option("--cells", n_cells);
  seeds->add_option("--points", points, "grid points per axis")->check(CLI::Range(3, 1000));
  seeds->add_option("--neighbours", neighbours, "axis neighbours per cell");
  std::string seed_table;
  seeds->add_option("--seed-table", seed_table, "neighbours' solutions from this table (same scenario and grid) instead of solved cold")
      ->check(CLI::ExistingFile);
  double scale_ctrl = 1.0, scale_T = 1.0;
  seeds->add_option("--scale-ctrl", scale_ctrl, "seeded runs: SLSQP's variable = control point / this")->check(CLI::PositiveNumber);
  seeds->add_option("--scale-T", scale_T, "seeded runs: SLSQP's variable = T / this")->check(CLI::PositiveNumber);
  int stride = 1, part = 0, parts = 1;
  auto* stall = app.add_subcommand("stall", "Study: per-iteration violation of cold and neighbour-seeded runs, every cell");
  stall->add_option("scenario", path)->required();
  stall->add_option("--points", points, "grid points per axis")->check(CLI::Range(2, 1000));
  stall->add_option("--stride", stride, "every N-th cell")->check(CLI::PositiveNumber);
  stall->add_option("--part", part, "this process's share: cells with (id / stride) % parts == part");
  stall->add_option("--parts", parts)->check(CLI::PositiveNumber);
  stall->add_flag("--plain", plain, "SLSQP in the plain variables x (not preconditioned, see preconditioned_problem.h)");
  stall->add_option("--seed-table", seed_table, "a table of the same scenario and grid")->required()->check(CLI::ExistingFile);
  auto* floor_study = app.add_subcommand("floor", "Study: SLSQP iterations of a cell seeded with its own optimum (the least a seed costs)");
  floor_study->add_option("scenario", path)->required();
  floor_study->add_option("--cells", n_cells);
  floor_study->add_option("--points", points, "grid points per axis")->check(CLI::Range(2, 1000));
  floor_study->add_flag("--plain", plain, "SLSQP in the plain variables x (not preconditioned, see preconditioned_problem.h)");
  CLI11_PARSE(app, argc, argv);
  try {
    if (*cells) return run_cells(path, n_cells, fast, gpu, layout, starts, first, gradients_when_asked, cpu_rows, plain);
    if (*lay) return run_layout(path, n_cells);
    if (*eval) return run_eval(path, n_cells, repeats, gpu);
    if (*stall) return run_stall_study(path, points, stride, part, parts, seed_table, !plain);
    if (*floor_study) return run_floor_study(path, n_cells, points, plain);
    if (*seeds) return run_seed_study(path, n_cells, points, neighbours, scale_ctrl, scale_T, seed_table);
    return run_agree(path, n_cells);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "trajlut-bench-planner: %s\n", e.what());
    return 1;
  }
}
