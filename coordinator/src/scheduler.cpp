#include "scheduler.h"

#include <spdlog/spdlog.h>

#include <stdexcept>

#include "trajlut/proto/convert.h"

namespace trajlut::coordinator {

namespace {

Grid grid_of(const std::vector<AxisRow>& axes) {
  std::vector<int> points;
  for (const AxisRow& a : axes) points.push_back(a.points);
  return Grid(points);
}

void count_status(JobState& job, int status) {
  if (status == proto::CELL_CONVERGED) ++job.n_converged;
  if (status == proto::CELL_FEASIBLE) ++job.n_feasible;
  if (status == proto::CELL_INFEASIBLE) ++job.n_infeasible;
  if (status == proto::CELL_FAILED) ++job.n_solver_failed;
}

}  // namespace

double unix_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

Scheduler::Scheduler(const CoordinatorConfig& config, GroupCommit& out, proto::Counters& counters,
                     WorkerRegistry& workers)
    : config_(config),
      out_(out),
      counters_(counters),
      workers_(workers),
      seeds_(config.max_seeds, config.extrapolated_seeds) {}

void Scheduler::load_jobs() {
  Store& store = out_.store();
  const int reset = store.reset_leased();
  if (reset > 0) spdlog::info("store: {} cells in flight at the last stop are pending again", reset);
  for (JobRow& row : store.load_jobs()) {
    JobState job;
    job.id = row.job_id;
    job.name = row.name;
    job.state = row.state;
    job.scenario = std::move(row.scenario);
    job.axes = row.axes;
    job.grid = grid_of(row.axes);
    job.created_at = row.created_at;
    job.finished_at = row.finished_at;
    job.cells = store.load_cells(row.job_id);
    if (static_cast<std::int64_t>(job.cells.size()) != row.n_cells || job.grid.n_cells() != row.n_cells) {
      throw std::runtime_error("store: job " + std::to_string(row.job_id) + " has an inconsistent cell count");
    }
    index_cells(job);
    job.loaded_at = Clock::now();
    spdlog::info("job {} '{}' ({}): {} cells, {} done, {} failed, {} pending", job.id, job.name, job.state,
                 job.cells.size(), job.n_done, job.n_failed, job.pending.size());
    jobs_.emplace(job.id, std::move(job));
  }
}

JobState& Scheduler::add_job(std::int64_t id, NewJob job, double now) {
  JobState state;
  state.id = id;
  state.name = job.name;
  state.state = "running";
  state.scenario = job.scenario;
  state.axes = job.axes;
  state.grid = grid_of(job.axes);
  state.cells.resize(job.cell_params.size());
  for (std::size_t c = 0; c < job.cell_params.size(); ++c) {
    state.cells[c].cell_id = static_cast<std::int64_t>(c);
    state.cells[c].params = std::move(job.cell_params[c]);
  }
  state.created_at = now;
  state.loaded_at = Clock::now();
  index_cells(state);
  spdlog::info("job {} '{}' submitted: {} cells", id, state.name, state.cells.size());
  JobState& added = jobs_.emplace(id, std::move(state)).first->second;
  maybe_finish(added);  // (a job always has >= 1 cell; kept for symmetry)
  return added;
}

void Scheduler::cancel(JobState& job) {
  if (job.state != "running") return;
  // Pending cells stay pending (and are no longer handed out); results of
  // cells already in flight are still stored when they arrive.
  job.state = "cancelled";
  job.finished_at = unix_now();
  out_.write().set_job_state(job.id, job.state, job.finished_at);
  spdlog::info("job {} '{}' cancelled ({} cells pending)", job.id, job.name, job.pending.size());
}

JobState* Scheduler::find_job(std::int64_t id) {
  const auto it = jobs_.find(id);
  return it == jobs_.end() ? nullptr : &it->second;
}

void Scheduler::index_cells(JobState& job) {
  for (const CellRow& c : job.cells) {
    switch (c.state) {
      case CellState::kPending:
      case CellState::kLeased:  // none after reset_leased
        job.pending.emplace(job.grid.rank(c.cell_id), c.cell_id);
        break;
      case CellState::kDone:
        ++job.n_done;
        count_status(job, c.status);
        break;
      case CellState::kFailed: ++job.n_failed; break;
    }
  }
}

void Scheduler::on_result(const std::string& identity, const proto::Result& msg) {
  const CellKey key{static_cast<std::int64_t>(msg.job_id()), static_cast<std::int64_t>(msg.cell_id())};
  proto::Envelope ack_env;
  proto::ResultAck* ack = ack_env.mutable_result_ack();
  ack->set_job_id(msg.job_id());
  ack->set_cell_id(msg.cell_id());
  ack->set_attempt(msg.attempt());
  auto lease = leases_.find(key);
  if (lease == leases_.end() || lease->second.identity != identity ||
      lease->second.attempt != static_cast<int>(msg.attempt())) {
    // Duplicate: the attempt whose result is stored, arriving again.  Late:
    // any other attempt (its lease expired or was handed back / re-issued).
    const auto job = jobs_.find(key.first);
    const bool duplicate = job != jobs_.end() && key.second >= 0 &&
                           key.second < static_cast<std::int64_t>(job->second.cells.size()) &&
                           job->second.cells[key.second].state == CellState::kDone &&
                           job->second.cells[key.second].attempts == static_cast<int>(msg.attempt());
    if (duplicate) {
      counters_.set_duplicate_results_discarded(counters_.duplicate_results_discarded() + 1);
      ack->set_reason("cell already has a stored result");
    } else {
      counters_.set_late_results_discarded(counters_.late_results_discarded() + 1);
      ack->set_reason("no live lease for this attempt (lease expired or re-issued)");
    }
    spdlog::info("discarded result job {} cell {} attempt {} from {}: {}", key.first, key.second, msg.attempt(),
                 hex(identity), ack->reason());
    ack->set_stored(false);
    out_.send(identity, ack_env);
    return;
  }
  WorkerState& w = workers_.at(identity);  // a lease implies a registered worker
  JobState& job = jobs_.at(key.first);
  const std::string invalid = proto::validate(msg.result());
  if (!invalid.empty()) {
    counters_.set_invalid_results(counters_.invalid_results() + 1);
    spdlog::warn("invalid result job {} cell {} from {}: {}", key.first, key.second, w.ready.worker_name(),
                 invalid);
    out_.write().return_to_pending(key.first, key.second);
    release(w, job, key, CellState::kPending);
    counters_.set_cells_reissued(counters_.cells_reissued() + 1);
    out_.send_error(identity, proto::ERROR_INVALID_RESULT, "result." + invalid);
    return;
  }
  const ResultMeta meta{w.ready.worker_name(), w.ready.backend(), w.ready.gpu_name(), lease->second.n_seeds};
  // Committed before the acknowledgement below is sent (GroupCommit::flush).
  const bool stored = out_.write().store_result(key.first, key.second, static_cast<int>(msg.attempt()),
                                                msg.result(), meta, unix_now());
  if (!stored) {
    throw std::runtime_error("store: cell " + std::to_string(key.second) + " of job " +
                             std::to_string(key.first) + " is leased in memory but not on disk");
  }
  job.cells[key.second].status = msg.result().status();
  count_status(job, msg.result().status());
  ++job.stored_since_load;
  ++w.results;
  counters_.set_results_stored(counters_.results_stored() + 1);
  release(w, job, key, CellState::kDone);
  ack->set_stored(true);
  out_.send(identity, ack_env);
}

void Scheduler::release(WorkerState& w, JobState& job, const CellKey& key, CellState to) {
  leases_.erase(key);
  w.in_flight.erase(key);
  CellRow& cell = job.cells[key.second];
  --job.n_leased;
  cell.state = to;
  if (to == CellState::kPending) job.pending.emplace(job.grid.rank(key.second), key.second);
  if (to == CellState::kDone) ++job.n_done;
  if (to == CellState::kFailed) ++job.n_failed;
  maybe_finish(job);
}

void Scheduler::maybe_finish(JobState& job) {
  if (job.state != "running" || !job.pending.empty() || job.n_leased != 0) return;
  job.state = "done";
  job.finished_at = unix_now();
  out_.write().set_job_state(job.id, job.state, job.finished_at);
  spdlog::info("job {} '{}' done: {} results ({} converged, {} feasible, {} infeasible, "
               "{} solver failed), {} cells failed",
               job.id, job.name, job.n_done, job.n_converged, job.n_feasible, job.n_infeasible, job.n_solver_failed,
               job.n_failed);
}

void Scheduler::on_scenario_request(WorkerState& w, const proto::ScenarioRequest& req) {
  const auto job = jobs_.find(static_cast<std::int64_t>(req.job_id()));
  if (job == jobs_.end()) {
    out_.send_error(w.identity, proto::ERROR_NO_SUCH_JOB, "no job " + std::to_string(req.job_id()));
    return;
  }
  proto::Envelope env;
  env.mutable_job_scenario()->set_job_id(req.job_id());
  *env.mutable_job_scenario()->mutable_scenario() = job->second.scenario;
  w.jobs_sent.insert(job->first);
  out_.send(w.identity, env);
}

void Scheduler::release_all(WorkerState& w, bool lost) {
  const std::vector<CellKey> cells(w.in_flight.begin(), w.in_flight.end());
  if (cells.empty()) return;
  Store& store = out_.write();
  std::vector<std::pair<CellKey, CellState>> outcome;
  for (const CellKey& key : cells) {
    if (!lost) {
      store.return_to_pending(key.first, key.second);
      outcome.emplace_back(key, CellState::kPending);
      continue;
    }
    const std::string reason = "abandoned: " + std::to_string(config_.max_worker_losses) +
                               " workers lost while solving this cell (last " + w.ready.worker_name() + ")";
    const bool failed = store.record_loss(key.first, key.second, config_.max_worker_losses, reason, unix_now());
    outcome.emplace_back(key, failed ? CellState::kFailed : CellState::kPending);
  }
  for (const auto& [key, to] : outcome) {
    JobState& job = jobs_.at(key.first);
    if (lost) ++job.cells[key.second].losses;
    if (to == CellState::kFailed) {
      counters_.set_cells_abandoned(counters_.cells_abandoned() + 1);
      job.cells[key.second].status = proto::CELL_FAILED;
      spdlog::warn("job {} cell {} marked failed after {} worker losses", key.first, key.second,
                   config_.max_worker_losses);
    } else {
      counters_.set_cells_reissued(counters_.cells_reissued() + 1);
    }
    release(w, job, key, to);
  }
}

JobState* Scheduler::next_job() {
  for (auto& [id, job] : jobs_) {
    if (job.state == "running" && !job.pending.empty()) return &job;
  }
  return nullptr;
}

void Scheduler::dispatch() {
  struct Issue {
    std::string identity;
    proto::Envelope env;
  };
  std::vector<Issue> issues;
  // Round-robin over the workers with credits, one cell per worker per pass,
  // so credits are spread evenly.
  JobState* job = next_job();
  while (job && !workers_.hungry().empty()) {
    for (auto it = workers_.hungry().begin(); it != workers_.hungry().end() && job;) {
      const std::string& identity = *it;
      WorkerState& w = workers_.at(identity);
      const std::int64_t cell_id = job->pending.begin()->second;
      job->pending.erase(job->pending.begin());
      CellRow& cell = job->cells[cell_id];
      cell.state = CellState::kLeased;
      cell.attempts += 1;
      ++job->n_leased;
      const CellKey key{job->id, cell_id};
      w.in_flight.insert(key);
      Issue issue{identity, {}};
      proto::Cell* msg = issue.env.mutable_cell();
      msg->set_job_id(static_cast<std::uint64_t>(job->id));
      msg->set_cell_id(static_cast<std::uint64_t>(cell_id));
      msg->set_attempt(static_cast<std::uint32_t>(cell.attempts));
      msg->mutable_params()->Assign(cell.params.begin(), cell.params.end());
      const int n_seeds = seeds_.add_seeds(out_.store(), job->id, job->grid, job->cells, cell_id, msg);
      if (w.jobs_sent.insert(job->id).second) *msg->mutable_scenario() = job->scenario;
      leases_[key] = Lease{identity, cell.attempts, n_seeds};
      issues.push_back(std::move(issue));
      if (job->pending.empty()) job = next_job();
      it = workers_.spend_credit(it);
    }
  }
  if (issues.empty()) return;
  // Leases are written, not only kept in memory: the attempt number must
  // survive a restart so that an attempt issued before a crash can never be
  // issued again (its late result would then match a new lease).  Inside the
  // group transaction this is one UPDATE, no fsync of its own.
  Store& store = out_.write();
  for (const Issue& i : issues) {
    store.mark_leased(static_cast<std::int64_t>(i.env.cell().job_id()),
                      static_cast<std::int64_t>(i.env.cell().cell_id()), static_cast<int>(i.env.cell().attempt()));
  }
  for (Issue& i : issues) out_.send(i.identity, i.env);
}

}  // namespace trajlut::coordinator
