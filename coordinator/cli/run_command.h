#pragma once
#include <CLI/CLI.hpp>

namespace trajlut::cli {

// `trajlut run SCENARIO --db FILE`: the embedded farm (in-process coordinator + local
// workers), with progress, resuming when re-run on the same database.
void add_run_command(CLI::App& app);

}  // namespace trajlut::cli
