#pragma once
// `trajlut check-table`: how many sampled converged cells of a table a
// neighbour's solution improves (the consistency of a neighbour-consistent table).
#include <CLI/CLI.hpp>

namespace trajlut::cli {

void add_check_table_command(CLI::App& app);

}  // namespace trajlut::cli
