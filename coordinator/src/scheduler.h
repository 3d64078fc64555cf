#pragma once
// The jobs in memory (the store holds the same, durably): each job's cells,
// its pending queue in corner-BFS rank order (Grid::rank), the leases of the
// cells in flight, and handing cells to the workers with credits, each with
// the seeds of SeedPolicy.  Every write goes through the group commit.
#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <optional>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "group_commit.h"
#include "job_grid.h"
#include "result_check.h"
#include "seed_policy.h"
#include "trajlut/coordinator/coordinator.h"
#include "trajlut/proto/messages.pb.h"
#include "worker_registry.h"

namespace trajlut::coordinator {

// Seconds since the epoch: the clock of the store's timestamps.
double unix_now();

// A refinement's key: the cell re-solved, the neighbour whose solution seeds
// it and that solution's cost when queued (store::RefinementRow).
using RefKey = std::tuple<std::int64_t, std::int64_t, double>;

struct SweepCount {
  std::uint64_t queued = 0, done = 0, improved = 0;
};

struct JobState {
  std::int64_t id = 0;
  std::string name, state;
  proto::ScenarioSource scenario;
  std::optional<ResultShape> shape;  // what every result must look like (result_check.h)
  std::vector<AxisRow> axes;
  Grid grid{{}};
  std::vector<CellRow> cells;                              // index = cell id
  std::set<std::pair<std::int64_t, std::int64_t>> pending;  // (rank, cell)
  std::uint64_t n_leased = 0, n_done = 0, n_failed = 0;
  std::uint64_t n_converged = 0, n_feasible = 0, n_infeasible = 0, n_solver_failed = 0;
  double created_at = 0, finished_at = 0;
  Clock::time_point loaded_at;
  std::uint64_t stored_since_load = 0;
  // Neighbour-consistent table: refinements follow the first pass.
  bool consistent = true;
  std::map<RefKey, store::RefinementRow> refinements;        // every one queued
  std::set<std::pair<int, RefKey>> refine_pending;           // (sweep, key)
  std::set<std::int64_t> refining;                           // cells with a refinement in flight
  std::map<int, SweepCount> sweeps;                          // by sweep
};

struct Lease {
  std::string identity;
  int attempt = 0;
  int n_seeds = 0;
  std::optional<RefKey> refinement;  // set: a refinement of a stored cell
  // First pass: the neighbours whose solutions went as seeds, with their
  // costs then (the cell has run them: no refinement from them is queued).
  std::vector<std::pair<std::int64_t, double>> seeded;
};

class Scheduler {
 public:
  Scheduler(const CoordinatorConfig& config, GroupCommit& out, proto::Counters& counters,
            WorkerRegistry& workers);

  // The store's jobs; cells in flight at the last stop go back to pending.
  void load_jobs();
  // A job the store has just created under `id`, running from `now`.
  JobState& add_job(std::int64_t id, NewJob job, double now);
  // Cancels a running job: its pending cells are no longer handed out.
  void cancel(JobState& job);

  const std::map<std::int64_t, JobState>& jobs() const { return jobs_; }
  JobState* find_job(std::int64_t id);
  const Lease& lease(const CellKey& key) const { return leases_.at(key); }

  // RESULT: stores the result of a live lease and acknowledges it, or
  // acknowledges a duplicate or late one as not stored.
  void on_result(const std::string& identity, const proto::Result& msg);
  // SCENARIO_REQUEST of a registered worker.
  void on_scenario_request(WorkerState& w, const proto::ScenarioRequest& req);
  // Ends every lease of `w`: its cells go back to pending (a hand-back), or
  // count a loss each (lost: a dead worker), failing those lost
  // max_worker_losses times.
  void release_all(WorkerState& w, bool lost);
  // Hands pending cells to the workers with credits.
  void dispatch();

 private:
  void index_cells(JobState& job);
  // Ends a lease: the cell goes to `to` (pending, done or failed).
  void release(WorkerState& w, JobState& job, const CellKey& key, CellState to);
  void maybe_finish(JobState& job);
  JobState* next_job();
  // Neighbour-consistent tables.  After cell `cell`'s row was written by a
  // result of sweep `sweep` (0: the first pass), queues the refinements it
  // brings: its (converged) solution at every stored neighbour, and (first
  // pass) every converged neighbour's solution at it, except those in
  // `seeded` (already run as seeds of that first pass).
  void queue_refinements(JobState& job, std::int64_t cell, int sweep,
                         const std::vector<std::pair<std::int64_t, double>>& seeded = {});
  void queue_refinement(JobState& job, std::int64_t cell, std::int64_t seed_cell, int sweep);
  void on_refinement_result(WorkerState& w, JobState& job, const CellKey& key, const Lease& lease,
                            const proto::Result& msg, proto::ResultAck* ack);
  // Ends a refinement's lease; to_pending: it is issued again later.
  void release_refinement(WorkerState& w, JobState& job, const CellKey& key, const RefKey& ref, bool to_pending);
  // The next refinement to issue (none: nullopt); those made stale by a
  // later result are finished as skipped on the way.
  std::optional<RefKey> next_refinement(JobState& job);
  bool has_work(const JobState& job) const;

  const CoordinatorConfig& config_;
  GroupCommit& out_;
  proto::Counters& counters_;
  WorkerRegistry& workers_;
  SeedPolicy seeds_;
  int unproven_losses_charged_ = 0;  // CoordinatorConfig::unproven_loss_budget
  std::map<std::int64_t, JobState> jobs_;
  std::map<CellKey, Lease> leases_;
};

}  // namespace trajlut::coordinator
