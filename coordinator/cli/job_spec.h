#pragma once
// A scenario file on disk -> the JobSpec that `trajlut run` and `trajlut submit` send to a
// coordinator.  Everything is validated here, before any coordinator or database is
// touched: a bad job file fails with the parser's message naming the field, and nothing is
// written anywhere.
#include <CLI/CLI.hpp>

#include <string>

#include "trajlut/proto/messages.pb.h"

namespace trajlut::cli {

struct JobFileOptions {
  std::string path;         // the scenario YAML
  std::string name;         // job name; "" -> the scenario's name
  // Grid override: "" (the scenario's grid), "N" (N points on every axis that has more
  // than one point; single-point axes stay), or "N1,N2,..." (one count per axis, axis
  // order).  Counts >= 1; an axis overridden to 1 point sits at its lower bound.
  std::string grid_points;
  // "neighbour-consistent" (default) or "single-pass" (proto::TableMode).
  std::string table = "neighbour-consistent";
};

// The --table option of `trajlut run` and `trajlut submit`.
void add_table_option(CLI::App* app, JobFileOptions* options);

// Throws CliError: kNotFound for a missing file, kUsage for a bad scenario (the
// ScenarioError message: "<file>: <yaml.path>: <what>") or a bad --grid-points.
proto::JobSpec make_job_spec(const JobFileOptions& options, bool resume_existing);

}  // namespace trajlut::cli
