#pragma once
// The client's requests: SUBMIT (a new job, or with resume_existing the
// running job of the same spec and planner version), STATUS (jobs, workers,
// counters) and CANCEL.
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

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

  // SUBMIT: a job of up to kCellsPerIteration cells is created at once; a larger one is
  // written across loop iterations (advance()), answered once all its cells are stored.
  void on_submit(const std::string& identity, const proto::SubmitJob& submit);
  // Writes the next batch of the job being created, if any (inside the iteration's
  // transaction); the loop does not wait in poll while creating() is true.
  void advance();
  bool creating() const { return !creations_.empty(); }
  static constexpr std::int64_t kCellsPerIteration = 20000;
  void on_status(const std::string& identity, const proto::StatusRequest& req, const ServerStatus& server);
  void on_cancel(const std::string& identity, const proto::CancelJob& req);

 private:
  const CoordinatorConfig& config_;
  GroupCommit& out_;
  Scheduler& scheduler_;
  const WorkerRegistry& workers_;

  struct Creation {
    std::int64_t job_id = 0;
    NewJob job;  // cell_params filled batch by batch
    std::int64_t n_cells = 0;
    double created_at = 0;
    std::vector<std::string> waiters;  // SUBMITs answered when it is complete
  };
  std::deque<Creation> creations_;
};

}  // namespace trajlut::coordinator
