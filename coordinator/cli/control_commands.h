#pragma once
#include <CLI/CLI.hpp>

#include <string>

#include "exit_codes.h"
#include "trajlut/coordinator/client.h"
#include "trajlut/proto/messages.pb.h"

namespace trajlut::cli {

// `trajlut submit JOB.yaml`, `trajlut status [--watch] [--json]`, `trajlut cancel JOB`:
// talk to a running trajlut-coordinator through coordinator::ControlClient.
void add_control_commands(CLI::App& app);

// The status table `trajlut status` prints.
std::string format_status(const proto::StatusReply& reply);
// StatusReply as JSON (proto field names, defaults included); one line unless pretty.
// A neighbour-consistent job's refinements, e.g. "refinements left 12, improved per
// sweep 40 5 1"; "" for a single-pass job.
std::string format_refinements(const proto::JobStatus& job);
std::string status_json(const proto::StatusReply& reply, bool pretty);

// The exit code for a coordinator's Error reply / a client timeout.
inline Exit exit_for(proto::ErrorCode code) {
  switch (code) {
    case proto::ERROR_BAD_JOB: return Exit::kUsage;
    case proto::ERROR_NO_SUCH_JOB: return Exit::kNotFound;
    case proto::ERROR_UNSPECIFIED: return Exit::kUnavailable;  // timeout: no answer at all
    default: return Exit::kRuntime;
  }
}

// Runs a client call; ClientError -> CliError with the documented exit code.
template <class Call>
auto call_coordinator(const std::string& endpoint, Call&& call) -> decltype(call()) {
  try {
    return call();
  } catch (const coordinator::ClientError& e) {
    throw CliError(exit_for(e.code()), "coordinator " + endpoint + ": " + e.what());
  }
}

}  // namespace trajlut::cli
