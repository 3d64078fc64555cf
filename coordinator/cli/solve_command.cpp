#include "solve_command.h"

#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "exit_codes.h"
#include "trajlut/common/scenario.h"
#include "trajlut/gpu_collision/batch.h"
#include "trajlut/planner/cell_solver.h"
#include "trajlut/planner/result_io.h"
#include "trajlut/planner/trajectory_check.h"

namespace trajlut::cli {
namespace {

struct SolveOptions {
  std::string scenario;
  std::vector<std::string> params;
  bool json = false;
  std::string out;
  bool baseline = false;
  bool gpu = false;
  bool check = false;
  int starts = -1;
};

void run_solve(const SolveOptions& o) {
  if (o.baseline && o.gpu) throw CliError(Exit::kUsage, "--baseline and --gpu exclude each other (the baseline is CPU collision)");
  auto scenario = std::make_shared<const Scenario>(load_scenario(o.scenario));
  std::vector<double> params;
  try {
    params = scenario->params_from_assignments(o.params);
  } catch (const std::invalid_argument& e) {
    throw CliError(Exit::kUsage, std::string("--param: ") + e.what());
  }
  planner::SolverConfig config;
  config.max_starts = o.starts;
  if (o.baseline) config.use_seeds = false;  // one thread, CPU collision, cold starts
  if (o.gpu) {
    if (!collision::cuda_available()) {
      throw CliError(Exit::kRuntime, "--gpu: no usable CUDA device in this build/host (run without --gpu for CPU collision)");
    }
    config.backend = collision::Backend::kCuda;
  }
  std::unique_ptr<planner::CellSolver> solver;
  try {
    solver = std::make_unique<planner::CellSolver>(scenario, config);
  } catch (const std::runtime_error& e) {
    throw CliError(Exit::kRuntime, e.what());
  }
  const CellResult result = solver->solve(params, {});
  std::unique_ptr<planner::TrajectoryCheck> check;
  if (o.check && result.status != CellStatus::kFailed) {
    check = std::make_unique<planner::TrajectoryCheck>(planner::check_trajectory(*scenario, params, result));
  }
  if (o.json) {
    std::cout << planner::cell_result_json(*scenario, params, result, check.get()) << "\n";
  } else {
    std::cout << planner::cell_result_text(*scenario, params, result, check.get());
  }
  if (!o.out.empty()) {
    if (result.status == CellStatus::kFailed) {
      throw CliError(Exit::kRuntime, "--out: the cell failed, there is no trajectory to write");
    }
    std::ofstream f(o.out);
    if (!f) throw CliError(Exit::kRuntime, "--out: cannot open " + o.out + " for writing");
    planner::write_trajectory_csv(f, *scenario, result);
    if (!f) throw CliError(Exit::kRuntime, "--out: write to " + o.out + " failed");
  }
}

}  // namespace

void add_solve_command(CLI::App& app) {
  auto opts = std::make_shared<SolveOptions>();
  CLI::App* cmd = app.add_subcommand("solve", "Solve one table cell and print the result and its timings");
  cmd->add_option("scenario", opts->scenario, "Scenario YAML file")->required();
  cmd->add_option("--param", opts->params, "Cell parameter name=value, one per scenario axis")->take_all();
  cmd->add_flag("--json", opts->json, "Print the result as one JSON object");
  cmd->add_option("--out", opts->out, "Write the sampled trajectory (t, q, base pose per via point) as CSV");
  cmd->add_flag("--baseline", opts->baseline, "The serial baseline: CPU collision, cold starts");
  cmd->add_flag("--gpu", opts->gpu, "Evaluate collisions on the GPU (error when none is usable)");
  cmd->add_flag("--check", opts->check, "Re-check the solution on a via-point grid ten times finer");
  cmd->add_option("--starts", opts->starts, "Initial guesses (default: the scenario's solver.starts)")
      ->check(CLI::PositiveNumber);
  cmd->callback([opts] { run_solve(*opts); });
}

}  // namespace trajlut::cli
