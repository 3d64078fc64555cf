#pragma once
#include <CLI/CLI.hpp>

namespace trajlut::cli {

// `trajlut query --db FILE --param name=value ... [--json] [--reoptimize]`.
void add_query_command(CLI::App& app);

}  // namespace trajlut::cli
