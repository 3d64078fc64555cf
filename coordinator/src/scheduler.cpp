#include "scheduler.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <stdexcept>

#include "trajlut/proto/convert.h"

namespace trajlut::coordinator {

namespace {

Grid grid_of(const std::vector<AxisRow>& axes) {
  std::vector<int> points;
  for (const AxisRow& a : axes) points.push_back(a.points);
  return Grid(points);
}

void count_status(JobState& job, int status, int by = 1) {
  if (status == proto::CELL_CONVERGED) job.n_converged += by;
  if (status == proto::CELL_INFEASIBLE) job.n_infeasible += by;
  if (status == proto::CELL_FAILED) job.n_solver_failed += by;
  if (status == proto::CELL_FEASIBLE) job.n_feasible += by;
}

// A refinement's result replaces the cell's row when it converges where the
// cell has no converged result, or costs less than the stored one by more
// than this share: every accepted improvement lowers a cost by a fixed
// factor, so the refinements end.  Any converged neighbour's solution is
// tried, whatever its own cost: a seed adapts to the cell's terminal
// constraints and may end below its neighbour's cost and the cell's.
constexpr double kImprovement = 1e-3;

bool may_improve(const CellRow& target, double cost) {
  return target.state == CellState::kDone &&
         (target.status != proto::CELL_CONVERGED || cost < target.cost * (1 - kImprovement));
}

bool converged(const CellRow& c) { return c.state == CellState::kDone && c.status == proto::CELL_CONVERGED; }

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
    job.shape = result_shape(job.scenario);
    if (!job.shape) spdlog::warn("job {}: its scenario does not parse; results get the wire checks only", job.id);
    job.axes = row.axes;
    job.grid = grid_of(row.axes);
    job.created_at = row.created_at;
    job.finished_at = row.finished_at;
    job.cells = store.load_cells(row.job_id);
    job.consistent = row.table_mode != "single-pass";
    for (store::RefinementRow& r : store.load_refinements(row.job_id)) {
      const RefKey key{r.cell_id, r.seed_cell, r.seed_cost};
      SweepCount& sweep = job.sweeps[r.sweep];
      ++sweep.queued;
      if (r.state == "done") ++sweep.done;
      if (r.outcome == "improved") ++sweep.improved;
      if (r.state != "done") job.refine_pending.emplace(r.sweep, key);
      job.refinements.emplace(key, std::move(r));
    }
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
  state.shape = result_shape(job.scenario);
  state.axes = job.axes;
  state.grid = grid_of(job.axes);
  state.cells.resize(job.cell_params.size());
  for (std::size_t c = 0; c < job.cell_params.size(); ++c) {
    state.cells[c].cell_id = static_cast<std::int64_t>(c);
    state.cells[c].params = std::move(job.cell_params[c]);
  }
  state.consistent = job.table_mode != "single-pass";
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
  const std::string invalid =
      job.shape ? check_result(msg.result(), *job.shape) : proto::validate(msg.result());
  if (!invalid.empty()) {
    counters_.set_invalid_results(counters_.invalid_results() + 1);
    spdlog::warn("invalid result job {} cell {} from {}: {}", key.first, key.second, w.ready.worker_name(),
                 invalid);
    if (const std::optional<RefKey> ref = lease->second.refinement) {
      out_.write().release_refinement(job.id, job.refinements.at(*ref), /*lost=*/false, config_.max_worker_losses);
      release_refinement(w, job, key, *ref, /*to_pending=*/true);
    } else {
      out_.write().return_to_pending(key.first, key.second);
      release(w, job, key, CellState::kPending);
    }
    counters_.set_cells_reissued(counters_.cells_reissued() + 1);
    out_.send_error(identity, proto::ERROR_INVALID_RESULT, "result." + invalid);
    return;
  }
  if (lease->second.refinement) {
    const Lease refinement = lease->second;
    on_refinement_result(w, job, key, refinement, msg, ack);
    out_.send(identity, ack_env);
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
  job.cells[key.second].cost = msg.result().cost();
  count_status(job, msg.result().status());
  ++job.stored_since_load;
  ++w.results;
  counters_.set_results_stored(counters_.results_stored() + 1);
  job.cells[key.second].state = CellState::kDone;  // before queueing: a stored cell is a refinement target
  if (job.consistent) queue_refinements(job, key.second, 0, lease->second.seeded);
  release(w, job, key, CellState::kDone);
  ack->set_stored(true);
  out_.send(identity, ack_env);
}

void Scheduler::queue_refinements(JobState& job, std::int64_t cell, int sweep,
                                  const std::vector<std::pair<std::int64_t, double>>& seeded) {
  const CellRow& c = job.cells[cell];
  for (const Grid::AxisRay& ray : job.grid.rays(cell)) {
    const std::int64_t n = ray.near;
    if (n < 0) continue;
    if (converged(c) && job.cells[n].state == CellState::kDone) queue_refinement(job, n, cell, sweep + 1);
    const bool was_seed = std::find(seeded.begin(), seeded.end(), std::make_pair(n, job.cells[n].cost)) != seeded.end();
    if (sweep == 0 && converged(job.cells[n]) && !was_seed) queue_refinement(job, cell, n, 1);
  }
}

void Scheduler::queue_refinement(JobState& job, std::int64_t cell, std::int64_t seed_cell, int sweep) {
  store::RefinementRow r;
  r.cell_id = cell;
  r.seed_cell = seed_cell;
  r.seed_cost = job.cells[seed_cell].cost;
  r.sweep = sweep;
  const RefKey key{cell, seed_cell, r.seed_cost};
  if (job.refinements.count(key) != 0) return;
  out_.write().add_refinement(job.id, r);
  ++job.sweeps[sweep].queued;
  job.refine_pending.emplace(sweep, key);
  job.refinements.emplace(key, std::move(r));
}

void Scheduler::on_refinement_result(WorkerState& w, JobState& job, const CellKey& key, const Lease& lease,
                                     const proto::Result& msg, proto::ResultAck* ack) {
  const RefKey ref = *lease.refinement;
  store::RefinementRow& row = job.refinements.at(ref);
  CellRow& cell = job.cells[key.second];
  const proto::CellResult& r = msg.result();
  const bool better = r.status() == proto::CELL_CONVERGED && may_improve(cell, r.cost());
  Store& store = out_.write();
  const ResultMeta meta{w.ready.worker_name(), w.ready.backend(), w.ready.gpu_name(), lease.n_seeds};
  // One group transaction: the row (only if better, checked again in SQL),
  // the refinement's outcome and the refinements the improvement queues.
  const bool improved =
      better && store.replace_result(job.id, key.second, lease.attempt, r, meta, unix_now(), kImprovement);
  store.finish_refinement(job.id, row, improved ? "improved" : "kept", &r);
  SweepCount& sweep = job.sweeps[row.sweep];
  ++sweep.done;
  if (improved) {
    ++sweep.improved;
    count_status(job, cell.status, -1);
    cell.status = r.status();
    cell.cost = r.cost();
    count_status(job, cell.status);
    queue_refinements(job, key.second, row.sweep);
  }
  row.state = "done";
  row.outcome = improved ? "improved" : "kept";
  ack->set_stored(improved);
  if (!improved) ack->set_reason("refinement kept the stored result (not better)");
  release_refinement(w, job, key, ref, /*to_pending=*/false);
}

void Scheduler::release_refinement(WorkerState& w, JobState& job, const CellKey& key, const RefKey& ref,
                                   bool to_pending) {
  leases_.erase(key);
  w.in_flight.erase(key);
  job.refining.erase(key.second);
  store::RefinementRow& row = job.refinements.at(ref);
  if (to_pending) {
    row.state = "pending";
    job.refine_pending.emplace(row.sweep, ref);
  }
  maybe_finish(job);
}

std::optional<RefKey> Scheduler::next_refinement(JobState& job) {
  for (auto it = job.refine_pending.begin(); it != job.refine_pending.end();) {
    const RefKey key = it->second;
    const auto [cell, seed_cell, seed_cost] = key;
    if (job.refining.count(cell) != 0) {
      ++it;
      continue;
    }
    it = job.refine_pending.erase(it);
    store::RefinementRow& row = job.refinements.at(key);
    // Stale: the seed cell has improved since (its new solution is queued
    // under its new cost).
    const CellRow& seed = job.cells[seed_cell];
    if (converged(seed) && seed.cost == seed_cost) return key;
    out_.write().finish_refinement(job.id, row, "skipped", nullptr);
    row.state = "done";
    row.outcome = "skipped";
    ++job.sweeps[row.sweep].done;
  }
  maybe_finish(job);
  return std::nullopt;
}

bool Scheduler::has_work(const JobState& job) const {
  if (!job.pending.empty()) return true;
  for (const auto& [sweep, key] : job.refine_pending) {
    if (job.refining.count(std::get<0>(key)) == 0) return true;
  }
  return false;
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
  if (job.state != "running" || !job.pending.empty() || job.n_leased != 0 || !job.refine_pending.empty() ||
      !job.refining.empty()) {
    return;
  }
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
  const bool over_budget =
      lost && w.results == 0 && unproven_losses_charged_ >= config_.unproven_loss_budget;
  if (over_budget) {
    spdlog::warn("worker {} lost before any result, loss budget spent: its {} cells are not charged",
                 w.ready.worker_name(), cells.size());
  } else if (lost && w.results == 0) {
    ++unproven_losses_charged_;
  }
  const bool charged = lost && !over_budget;
  Store& store = out_.write();
  std::vector<std::pair<CellKey, CellState>> outcome;
  std::vector<std::pair<CellKey, RefKey>> refinements;
  for (const CellKey& key : cells) {
    if (const std::optional<RefKey> ref = leases_.at(key).refinement) {
      JobState& job = jobs_.at(key.first);
      const bool abandoned = store.release_refinement(job.id, job.refinements.at(*ref), charged, config_.max_worker_losses);
      refinements.emplace_back(key, *ref);
      if (abandoned) {
        store::RefinementRow& row = job.refinements.at(*ref);
        row.state = "done";
        row.outcome = "abandoned";
        ++job.sweeps[row.sweep].done;
        spdlog::warn("job {} refinement of cell {} from cell {} abandoned after {} worker losses", key.first,
                     key.second, row.seed_cell, config_.max_worker_losses);
      } else {
        counters_.set_cells_reissued(counters_.cells_reissued() + 1);
      }
      continue;
    }
    if (!charged) {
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
    if (charged) ++job.cells[key.second].losses;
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
  for (const auto& [key, ref] : refinements) {
    JobState& job = jobs_.at(key.first);
    release_refinement(w, job, key, ref, job.refinements.at(ref).state != "done");
  }
}

JobState* Scheduler::next_job() {
  for (auto& [id, job] : jobs_) {
    if (job.state == "running" && has_work(job)) return &job;
  }
  return nullptr;
}

void Scheduler::dispatch() {
  struct Issue {
    std::string identity;
    proto::Envelope env;
    std::optional<RefKey> refinement;
  };
  std::vector<Issue> issues;
  // Round-robin over the workers with credits, one cell per worker per pass,
  // so credits are spread evenly.
  JobState* job = next_job();
  while (job && !workers_.hungry().empty()) {
    for (auto it = workers_.hungry().begin(); it != workers_.hungry().end() && job;) {
      const std::string& identity = *it;
      WorkerState& w = workers_.at(identity);
      if (job->pending.empty()) {
        // First-pass cells first; then the refinements, one per cell at a time.
        const std::optional<RefKey> ref = next_refinement(*job);
        if (!ref) {
          job = next_job();
          continue;
        }
        const std::int64_t cell_id = std::get<0>(*ref);
        CellRow& cell = job->cells[cell_id];
        cell.attempts += 1;
        job->refining.insert(cell_id);
        job->refinements.at(*ref).state = "leased";
        const CellKey key{job->id, cell_id};
        w.in_flight.insert(key);
        Issue issue{identity, {}, ref};
        proto::Cell* msg = issue.env.mutable_cell();
        msg->set_job_id(static_cast<std::uint64_t>(job->id));
        msg->set_cell_id(static_cast<std::uint64_t>(cell_id));
        msg->set_attempt(static_cast<std::uint32_t>(cell.attempts));
        msg->mutable_params()->Assign(cell.params.begin(), cell.params.end());
        msg->set_starts(proto::START_SEEDS_ONLY);
        for (auto& [c, seed] : out_.store().converged_splines(job->id, {std::get<1>(*ref)})) {
          proto::to_proto(seed, msg->add_seeds());
        }
        if (w.jobs_sent.insert(job->id).second) *msg->mutable_scenario() = job->scenario;
        leases_[key] = Lease{identity, cell.attempts, msg->seeds_size(), ref, {}};
        issues.push_back(std::move(issue));
        if (!has_work(*job)) job = next_job();
        it = workers_.spend_credit(it);
        continue;
      }
      const std::int64_t cell_id = job->pending.begin()->second;
      job->pending.erase(job->pending.begin());
      CellRow& cell = job->cells[cell_id];
      cell.state = CellState::kLeased;
      cell.attempts += 1;
      ++job->n_leased;
      const CellKey key{job->id, cell_id};
      w.in_flight.insert(key);
      Issue issue{identity, {}, std::nullopt};
      proto::Cell* msg = issue.env.mutable_cell();
      if (job->consistent) msg->set_starts(proto::START_ALL);
      msg->set_job_id(static_cast<std::uint64_t>(job->id));
      msg->set_cell_id(static_cast<std::uint64_t>(cell_id));
      msg->set_attempt(static_cast<std::uint32_t>(cell.attempts));
      msg->mutable_params()->Assign(cell.params.begin(), cell.params.end());
      std::vector<std::int64_t> neighbours;
      const int n_seeds = seeds_.add_seeds(out_.store(), job->id, job->grid, job->cells, cell_id, msg, &neighbours);
      if (w.jobs_sent.insert(job->id).second) *msg->mutable_scenario() = job->scenario;
      Lease lease{identity, cell.attempts, n_seeds, std::nullopt, {}};
      for (const std::int64_t n : neighbours) lease.seeded.emplace_back(n, job->cells[n].cost);
      leases_[key] = std::move(lease);
      issues.push_back(std::move(issue));
      if (!has_work(*job)) job = next_job();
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
    const auto job_id = static_cast<std::int64_t>(i.env.cell().job_id());
    const auto cell_id = static_cast<std::int64_t>(i.env.cell().cell_id());
    const int attempt = static_cast<int>(i.env.cell().attempt());
    if (i.refinement) {
      store.lease_refinement(job_id, jobs_.at(job_id).refinements.at(*i.refinement), attempt);
    } else {
      store.mark_leased(job_id, cell_id, attempt);
    }
  }
  for (Issue& i : issues) out_.send(i.identity, i.env);
}

}  // namespace trajlut::coordinator
