#include "job_spec.h"

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <vector>

#include "exit_codes.h"
#include "trajlut/common/scenario.h"

namespace trajlut::cli {
namespace {

std::vector<int> parse_counts(const std::string& text) {
  std::vector<int> counts;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    char* end = nullptr;
    errno = 0;
    const long v = std::strtol(item.c_str(), &end, 10);
    if (item.empty() || *end != '\0' || errno == ERANGE || v < 1 || v > 1000000) {
      throw CliError(Exit::kUsage, "--grid-points " + text + ": '" + item +
                                       "' is not a point count (an integer >= 1)");
    }
    counts.push_back(static_cast<int>(v));
  }
  if (counts.empty()) throw CliError(Exit::kUsage, "--grid-points: empty");
  return counts;
}

}  // namespace

void add_table_option(CLI::App* app, JobFileOptions* options) {
  app->add_option("--table", options->table,
                  "neighbour-consistent (default): every cell runs all its cold starts and its "
                  "neighbours' seeds, then neighbours' solutions are re-solved where they may "
                  "improve a cell until none does; single-pass: faster, seeds first and the first "
                  "converged seed ends a cell (a cell may be worse than its cold solve)")
      ->check(CLI::IsMember({"neighbour-consistent", "single-pass"}));
}

proto::JobSpec make_job_spec(const JobFileOptions& options, bool resume_existing) {
  std::error_code ec;
  if (!std::filesystem::exists(options.path, ec)) {
    throw CliError(Exit::kNotFound, options.path + ": no such scenario file");
  }
  if (std::filesystem::is_directory(options.path, ec)) {
    throw CliError(Exit::kUsage, options.path + ": is a directory, not a scenario file");
  }
  // ScenarioError propagates (main maps it to exit 2 with its field-naming message).
  const ScenarioSource source = read_scenario_source(options.path);
  const Scenario scenario = parse_scenario(source);

  proto::JobSpec spec;
  spec.mutable_scenario()->set_yaml(source.yaml);
  spec.mutable_scenario()->set_name(std::filesystem::path(options.path).filename().string());
  for (const auto& [path, content] : source.files) {
    (*spec.mutable_scenario()->mutable_files())[path] = content;
  }
  spec.set_name(options.name);
  spec.set_resume_existing(resume_existing);
  spec.set_table(options.table == "single-pass" ? proto::TABLE_SINGLE_PASS : proto::TABLE_NEIGHBOUR_CONSISTENT);

  if (!options.grid_points.empty()) {
    const std::vector<int> counts = parse_counts(options.grid_points);
    std::vector<int> points;
    if (counts.size() == 1) {
      for (const GridAxis& axis : scenario.axes) points.push_back(axis.n > 1 ? counts[0] : 1);
    } else if (counts.size() == scenario.axes.size()) {
      points = counts;
    } else {
      std::string names;
      for (const GridAxis& axis : scenario.axes) names += (names.empty() ? "" : ",") + axis.name;
      throw CliError(Exit::kUsage, "--grid-points " + options.grid_points + ": " +
                                       std::to_string(counts.size()) + " counts for " +
                                       std::to_string(scenario.axes.size()) + " axes (" +
                                       names + ")");
    }
    for (const int n : points) spec.mutable_grid()->add_points(n);
  }
  return spec;
}

}  // namespace trajlut::cli
