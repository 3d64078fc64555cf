#pragma once
// Control client: submit / status / cancel against a running coordinator
// (`trajlut submit|status|cancel`, and `trajlut run` watching its in-process
// coordinator).  One DEALER socket, one request at a time, every call bounded
// by a timeout.  Replies are the protocol's messages (trajlut/proto/messages.pb.h),
// so `--json` can print them with google::protobuf::util::MessageToJsonString.
#include <chrono>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "trajlut/proto/messages.pb.h"

namespace trajlut::coordinator {

struct ClientConfig {
  std::string endpoint = "tcp://127.0.0.1:5555";
  std::chrono::milliseconds timeout{5000};  // per request
  // CURVE (needed when the coordinator runs with CURVE): the coordinator's
  // public key file and this client's secret key file (its public key must be
  // on the coordinator's allow-list).
  std::string curve_server_key_file;
  std::string curve_secret_key_file;
};

// Thrown for a timeout, an Error reply (code and reason kept) or a bad reply.
class ClientError : public std::runtime_error {
 public:
  ClientError(proto::ErrorCode code, const std::string& what)
      : std::runtime_error(what), code_(code) {}
  proto::ErrorCode code() const { return code_; }

 private:
  proto::ErrorCode code_;
};

class ControlClient {
 public:
  explicit ControlClient(const ClientConfig& config);
  ~ControlClient();
  ControlClient(const ControlClient&) = delete;
  ControlClient& operator=(const ControlClient&) = delete;

  // A rejected job (bad YAML, bad field) is a ClientError with ERROR_BAD_JOB
  // and the parser's message; nothing is written then.
  proto::SubmitReply submit(const proto::JobSpec& spec);
  proto::StatusReply status(std::uint64_t job_id = 0);  // 0: all jobs
  proto::CancelReply cancel(std::uint64_t job_id);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A JobSpec from a scenario file: reads the YAML and the files it refers to
// (trajlut::read_scenario_source; throws its ScenarioError).  grid_points: one
// count per axis to override the scenario's grid, or empty.  resume_existing:
// see proto::JobSpec.  name: "" -> the scenario's name.
proto::JobSpec make_job_spec(const std::string& scenario_path,
                             const std::vector<int>& grid_points = {},
                             bool resume_existing = false, const std::string& name = "");

}  // namespace trajlut::coordinator
