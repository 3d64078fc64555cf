#pragma once
#include <CLI/CLI.hpp>

namespace trajlut::cli {

// `trajlut keygen`: a CURVE key pair (zmq_curve_keypair) for the coordinator or a worker.
void add_keygen_command(CLI::App& app);

}  // namespace trajlut::cli
