#include "query_command.h"

#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "exit_codes.h"
#include "export_command.h"
#include "job_id.h"
#include "text_format.h"
#include "trajlut/common/scenario.h"
#include "trajlut/gpu_collision/batch.h"
#include "trajlut/online/replanner.h"
#include "trajlut/planner/cell_solver.h"
#include "trajlut/planner/result_io.h"
#include "trajlut/planner/trajectory_check.h"
#include "trajlut/store/lookup_table.h"
#include "trajlut/store/online_table.h"

namespace trajlut::cli {
namespace {

struct QueryOptions {
  std::string db;
  std::vector<std::string> params;
  std::uint64_t job_id = 0;
  bool json = false;
  bool any_status = false;
  bool reoptimize = false;
  std::string backend = "auto";
  int starts = -1;
  double deadline_s = 0;
  bool check = false;
  std::string out;
};

collision::Backend choose_backend(const std::string& name) {
  if (name == "cpu") return collision::Backend::kCpu;
  if (name == "cuda") {
    if (!collision::cuda_available()) {
      throw CliError(Exit::kRuntime, "--backend cuda: no usable CUDA device in this build/host");
    }
    return collision::Backend::kCuda;
  }
  return collision::cuda_available() ? collision::Backend::kCuda : collision::Backend::kCpu;
}

Json result_json(const CellResult& r) {
  Json o;
  o["status"] = lookup::status_name(r.status);
  o["reason"] = r.reason;
  o["cost"] = r.cost;
  o["max_violation"] = r.max_violation;
  o["T"] = r.T;
  o["min_signed_distance"] = r.min_signed_distance;
  o["iterations"] = r.iterations;
  o["evaluations"] = r.evaluations;
  o["wall_s"] = r.time.wall_s;
  o["n_joints"] = r.n_joints;
  o["n_ctrl"] = r.n_ctrl;
  o["coefficients"] = r.coefficients;
  o["n_via"] = r.n_via;
  o["t_via"] = r.t_via;
  o["q_via"] = r.q_via;
  o["base_pose_via"] = r.base_pose_via;
  return o;
}

void print_result(const char* title, const CellResult& r) {
  std::printf("%s\n  status %s%s%s\n  cost %.9g  max_violation %.3g  T %.6g s  min_signed_distance %.6g m\n"
              "  iterations %d  evaluations %d  wall %.3f s\n",
              title, lookup::status_name(r.status), r.reason.empty() ? "" : " (",
              r.reason.empty() ? "" : (r.reason + ")").c_str(), r.cost, r.max_violation, r.T,
              r.min_signed_distance, r.iterations, r.evaluations, r.time.wall_s);
  std::printf("  coefficients (%d joints x %d control points, joint-major) %s\n", r.n_joints,
              r.n_ctrl, json_array(r.coefficients).c_str());
}

void run_query(const QueryOptions& options) {
  const lookup::LookupTable table = lookup::LookupTable::open(options.db, options.job_id);
  const lookup::JobInfo& job = table.job();
  const std::vector<double> params = table.params_from_assignments(options.params);
  lookup::NearestOptions nearest_options;
  nearest_options.converged_only = !options.any_status;
  const lookup::Match match = table.nearest(params, nearest_options);

  std::optional<online::Answer> reoptimized;
  std::shared_ptr<const Scenario> scenario;
  std::string backend_used;
  if (options.reoptimize) {
    // The table file holds the scenario as submitted (YAML + URDF), so it alone suffices.
    planner::SolverConfig config;
    config.backend = choose_backend(options.backend);
    backend_used = config.backend == collision::Backend::kCuda ? "cuda" : "cpu";
    online::Replanner replanner(lookup::OnlineTable::open(options.db, options.job_id), config);
    scenario = replanner.scenario();
    online::Budget budget;
    budget.deadline_s = options.deadline_s;
    budget.cold_starts = options.starts;
    reoptimized = replanner.replan(params, budget);
  } else if (options.check || !options.out.empty()) {
    ScenarioSource source;
    source.path = options.db + ":" + job.scenario_name;
    source.yaml = job.scenario_yaml;
    source.files = table.job_files();
    scenario = std::make_shared<const Scenario>(parse_scenario(source));
  }
  // The answer: the re-planned trajectory, or the stored cell's (at the cell's own point).
  const CellResult& answer_result = reoptimized ? reoptimized->result : match.cell.result;
  const std::vector<double>& answer_params = reoptimized ? params : match.cell.params;
  std::optional<planner::TrajectoryCheck> check;
  if (options.check && answer_result.status != CellStatus::kFailed) {
    check = planner::check_trajectory(*scenario, answer_params, answer_result);
  }
  if (!options.out.empty()) {
    if (answer_result.status == CellStatus::kFailed) {
      throw CliError(Exit::kRuntime, "--out: the answer failed, there is no trajectory to write");
    }
    std::ofstream f(options.out);
    if (!f) throw CliError(Exit::kRuntime, "--out: cannot open " + options.out + " for writing");
    planner::write_trajectory_csv(f, *scenario, answer_result);
    if (!f) throw CliError(Exit::kRuntime, "--out: write to " + options.out + " failed");
  }

  if (options.json) {
    Json answer;
    answer["job_id"] = job.job_id;
    Json& query = answer["query"] = Json::object();
    for (std::size_t k = 0; k < job.axes.size(); ++k) query[job.axes[k].name] = params[k];
    answer["distance_grid_steps"] = match.distance;
    answer["cell"] = fields_object(export_fields(job, match.cell));
    if (reoptimized) {
      answer["reoptimized"] = result_json(reoptimized->result);
      answer["reoptimize_backend"] = backend_used;
      answer["reoptimize_start"] = lookup::start_name(reoptimized->start);
      answer["reoptimize_starts_run"] = reoptimized->starts_run;
      answer["deadline_reached"] = reoptimized->deadline_reached;
    }
    if (check) {
      answer["check"] = Json::parse(planner::cell_result_json(*scenario, answer_params,
                                                              answer_result, &*check))["check"];
    }
    std::cout << answer.dump() << "\n";
    return;
  }
  std::printf("job %llu '%s': nearest %s cell %llu at %.4g grid steps (of %zu stored, %zu converged)\n",
              static_cast<unsigned long long>(job.job_id), job.name.c_str(),
              options.any_status ? "stored" : "converged",
              static_cast<unsigned long long>(match.cell.cell_id), match.distance,
              table.n_stored(), table.n_converged());
  std::printf("  %-12s %-22s %s\n", "axis", "query", "cell");
  for (std::size_t k = 0; k < job.axes.size(); ++k) {
    std::printf("  %-12s %-22.17g %.17g\n", job.axes[k].name.c_str(), params[k],
                match.cell.params[k]);
  }
  print_result("stored result:", match.cell.result);
  if (reoptimized) {
    print_result(("re-optimized at the query point (" +
                  std::string(lookup::start_name(reoptimized->start)) + " start of " +
                  std::to_string(reoptimized->starts_run) + " run" +
                  (reoptimized->deadline_reached ? ", deadline reached" : "") + ", backend " +
                  backend_used + "):")
                     .c_str(),
                 reoptimized->result);
  }
  if (check) {
    std::printf("check (%d points): min distance at via %.4g m, between via %.4g m (%s at s=%.3g)\n"
                "  limits excess q %.3g, qdot %.3g; terminal |dp| %.3g m, angle %.3g rad, |dv| %.3g m/s\n",
                check->n_points, check->min_distance_at_via, check->min_distance_between,
                check->closest_pair.c_str(), check->closest_s, check->position_limit_excess,
                check->velocity_limit_excess, check->terminal_position_error,
                check->terminal_angle_error, check->terminal_velocity_error);
  }
}

}  // namespace

void add_query_command(CLI::App& app) {
  auto options = std::make_shared<QueryOptions>();
  CLI::App* sub = app.add_subcommand(
      "query", "Nearest stored trajectory to a task-space point (the online phase)");
  sub->add_option("--db", options->db, "The table's SQLite file (opened read-only)")->required();
  sub->add_option("--param,-p", options->params,
                  "name=value for an axis (repeat for each axis; single-point axes may be left out)")
      ->take_all();
  sub->add_option("--job", options->job_id, "Job id (needed when the file holds several jobs)")
      ->check(job_id_check());
  sub->add_flag("--json", options->json, "Print one JSON object (the export fields of the cell)");
  sub->add_flag("--any-status", options->any_status,
                "Consider infeasible and failed cells too (default: converged only)");
  sub->add_flag("--reoptimize", options->reoptimize,
                "Re-plan at the query point: the interpolated start (the enclosing grid box's "
                "converged corners), then the nearest converged cell's, then cold starts");
  sub->add_option("--backend", options->backend, "Collision backend for --reoptimize")
      ->check(CLI::IsMember({"auto", "cpu", "cuda"}))
      ->capture_default_str();
  sub->add_option("--starts", options->starts,
                  "Cold starts after the warm ones for --reoptimize (default: the scenario's "
                  "solver.starts)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--deadline", options->deadline_s,
                  "Wall-time budget of --reoptimize [s]; the best answer found by then is printed")
      ->check(CLI::PositiveNumber);
  sub->add_flag("--check", options->check,
                "Re-check the answer on a via-point grid ten times finer");
  sub->add_option("--out", options->out,
                  "Write the answer's sampled trajectory (t, q, base pose per via point) as CSV");
  sub->footer(
      "Distance is measured in grid steps (each axis scaled by its spacing); ties go to the\n"
      "lowest cell id.  Values outside an axis' range are rejected.  The database is never\n"
      "modified (re-optimized results are printed, not stored); a table in a read-only\n"
      "directory is read as it is (SQLite immutable) when no coordinator has it open.\n\n"
      "Examples (tables from `trajlut run examples/catch.yaml --db catch.sqlite` and\n"
      "`trajlut run examples/capture.yaml --db capture.sqlite`):\n"
      "  trajlut query --db capture.sqlite --param wx=0.02 --param wy=-0.01 --param wz=0.03 \\\n"
      "      --param rx=0 --param ry=0.05 --param rz=-0.1\n"
      "  trajlut query --db catch.sqlite -p y=0.05 -p vx=-0.6 -p vz=4.7 --json | jq .cell.T\n"
      "  trajlut query --db catch.sqlite -p y=0.05 -p vx=-0.6 -p vz=4.7 --reoptimize \\\n"
      "      --deadline 0.5 --check --out catch.csv\n"
      "  trajlut query --db capture.sqlite -p rx=0 -p ry=0 -p rz=0 -p wx=0.02 -p wy=0 -p wz=0.01 \\\n"
      "      --reoptimize --starts 2 --json | jq .reoptimize_start\n");
  sub->callback([options] { run_query(*options); });
}

}  // namespace trajlut::cli
