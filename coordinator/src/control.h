#pragma once
// The client's requests: SUBMIT (a new job, or with resume_existing the
// running job of the same spec and planner version), STATUS (jobs, workers,
// counters) and CANCEL.
#include <cstdint>
#include <string>

#include "group_commit.h"
#include "scheduler.h"
#include "trajlut/coordinator/coordinator.h"
#include "trajlut/proto/messages.pb.h"
#include "worker_registry.h"

namespace trajlut::coordinator {

// What a STATUS reply says of the coordinator itself.
struct ServerStatus {
  const proto::Counters& counters;
  std::uint64_t curve_refused;
  const std::string& endpoint;  // bound, port resolved
  Clock::time_point started_at;
};

class Control {
 public:
  Control(const CoordinatorConfig& config, GroupCommit& out, Scheduler& scheduler, const WorkerRegistry& workers);

  void on_submit(const std::string& identity, const proto::SubmitJob& submit);
  void on_status(const std::string& identity, const proto::StatusRequest& req, const ServerStatus& server);
  void on_cancel(const std::string& identity, const proto::CancelJob& req);

 private:
  const CoordinatorConfig& config_;
  GroupCommit& out_;
  Scheduler& scheduler_;
  const WorkerRegistry& workers_;
};

}  // namespace trajlut::coordinator
