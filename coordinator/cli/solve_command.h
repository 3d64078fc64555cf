#pragma once
// `trajlut solve SCENARIO --param name=value ... [--json] [--out FILE]
//                [--baseline] [--gpu] [--check]`: solves one cell and prints
// the result and its timings (docs/cli.md).
#include <CLI/CLI.hpp>

namespace trajlut::cli {

void add_solve_command(CLI::App& app);

}  // namespace trajlut::cli

using trajlut::cli::add_solve_command;
