#include "control.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <exception>

#include "job_grid.h"
#include "trajlut/common/cell_result.h"

namespace trajlut::coordinator {

Control::Control(const CoordinatorConfig& config, GroupCommit& out, Scheduler& scheduler,
                 const WorkerRegistry& workers)
    : config_(config), out_(out), scheduler_(scheduler), workers_(workers) {}

void Control::on_submit(const std::string& identity, const proto::SubmitJob& submit) {
  NewJob job;
  try {
    job = build_job(submit.spec(), /*enumerate=*/false);
  } catch (const std::exception& e) {
    spdlog::warn("job rejected: {}", e.what());
    out_.send_error(identity, proto::ERROR_BAD_JOB, e.what());
    return;
  }
  proto::Envelope env;
  proto::SubmitReply* reply = env.mutable_submit_reply();
  Store& store = out_.store();
  if (submit.spec().resume_existing()) {
    for (Creation& c : creations_) {
      if (c.job.spec_hash == job.spec_hash) {
        c.waiters.push_back(identity);  // answered as resumed when it is complete
        return;
      }
    }
    if (const auto existing = store.find_running_job(job.spec_hash)) {
      const JobState& j = scheduler_.jobs().at(*existing);
      reply->set_job_id(static_cast<std::uint64_t>(j.id));
      reply->set_resumed(true);
      reply->set_n_cells(j.cells.size());
      spdlog::info("submit: resuming job {} '{}' ({} of {} cells done)", j.id, j.name, j.n_done + j.n_failed,
                   j.cells.size());
      out_.send(identity, env);
      return;
    }
    // A job of this scenario and grid from another planner version is not
    // resumed: say so (its cells stay as they are, under their own job id).
    for (int v = 1; v < kPlannerVersion; ++v) {
      if (const auto other = store.find_running_job(spec_hash(submit.spec(), v))) {
        reply->set_note("job " + std::to_string(*other) + " has the same scenario and grid but was started by " +
                        (v == 1 ? std::string("a trajlut build from before planner versions were recorded")
                                : "planner version " + std::to_string(v)) +
                        "; this build's planner (version " + std::to_string(kPlannerVersion) +
                        ") starts a new job, so one job never mixes two planners' results");
        spdlog::info("submit: {}", reply->note());
        break;
      }
    }
  }
  const double now = unix_now();
  const std::int64_t n_cells = n_cells_of(job.axes);
  // create_job and begin_job are their own transactions: end the iteration's first (its
  // messages still wait for the flush, after a commit either way).
  out_.commit();
  if (n_cells > kCellsPerIteration || !creations_.empty()) {
    Creation c;
    c.job_id = store.begin_job(job, now);
    c.job = std::move(job);
    c.job.cell_params.reserve(static_cast<std::size_t>(n_cells));
    c.n_cells = n_cells;
    c.created_at = now;
    c.waiters.push_back(identity);
    spdlog::info("job {} '{}': writing {} cells", c.job_id, c.job.name, n_cells);
    creations_.push_back(std::move(c));
    return;
  }
  job.cell_params = cell_params_of(job.axes, 0, n_cells);
  const std::int64_t id = store.create_job(job, now);
  const JobState& state = scheduler_.add_job(id, std::move(job), now);
  reply->set_job_id(static_cast<std::uint64_t>(id));
  reply->set_n_cells(state.cells.size());
  out_.send(identity, env);
}

void Control::advance() {
  if (creations_.empty()) return;
  Creation& c = creations_.front();
  const std::int64_t first = static_cast<std::int64_t>(c.job.cell_params.size());
  std::vector<std::vector<double>> batch =
      cell_params_of(c.job.axes, first, std::min(kCellsPerIteration, c.n_cells - first));
  Store& store = out_.write();
  store.insert_cells(c.job_id, first, batch);
  for (auto& p : batch) c.job.cell_params.push_back(std::move(p));
  if (static_cast<std::int64_t>(c.job.cell_params.size()) < c.n_cells) return;
  store.finish_job(c.job_id, c.n_cells);
  const JobState& state = scheduler_.add_job(c.job_id, std::move(c.job), c.created_at);
  for (std::size_t i = 0; i < c.waiters.size(); ++i) {
    proto::Envelope env;
    proto::SubmitReply* reply = env.mutable_submit_reply();
    reply->set_job_id(static_cast<std::uint64_t>(state.id));
    reply->set_n_cells(state.cells.size());
    reply->set_resumed(i > 0);
    out_.send(c.waiters[i], env);
  }
  creations_.pop_front();
}

void Control::on_status(const std::string& identity, const proto::StatusRequest& req, const ServerStatus& server) {
  proto::Envelope env;
  proto::StatusReply* s = env.mutable_status_reply();
  const std::map<std::int64_t, JobState>& jobs = scheduler_.jobs();
  if (req.job_id() != 0 && jobs.count(static_cast<std::int64_t>(req.job_id())) == 0) {
    out_.send_error(identity, proto::ERROR_NO_SUCH_JOB, "no job " + std::to_string(req.job_id()));
    return;
  }
  const Clock::time_point now = Clock::now();
  for (const auto& [id, job] : jobs) {
    if (req.job_id() != 0 && static_cast<std::uint64_t>(id) != req.job_id()) continue;
    proto::JobStatus* j = s->add_jobs();
    j->set_job_id(static_cast<std::uint64_t>(id));
    j->set_name(job.name);
    j->set_state(job.state);
    j->set_n_cells(job.cells.size());
    j->set_pending(job.pending.size());
    j->set_leased(job.n_leased);
    j->set_done(job.n_done);
    j->set_failed(job.n_failed);
    j->set_converged(job.n_converged);
    j->set_feasible(job.n_feasible);
    j->set_infeasible(job.n_infeasible);
    j->set_solver_failed(job.n_solver_failed);
    j->set_created_unix(job.created_at);
    j->set_finished_unix(job.finished_at);
    const double elapsed = std::chrono::duration<double>(now - job.loaded_at).count();
    // Guard the division: a job loaded this very instant has no rate yet.
    j->set_rate_cells_per_s(elapsed > 1e-3 ? static_cast<double>(job.stored_since_load) / elapsed : 0);
    j->set_table(job.consistent ? proto::TABLE_NEIGHBOUR_CONSISTENT : proto::TABLE_SINGLE_PASS);
    j->set_refinements_pending(job.refine_pending.size());
    j->set_refinements_leased(job.refining.size());
    for (const auto& [sweep, count] : job.sweeps) {
      proto::SweepStatus* sw = j->add_sweeps();
      sw->set_sweep(sweep);
      sw->set_queued(count.queued);
      sw->set_done(count.done);
      sw->set_improved(count.improved);
    }
    for (const AxisRow& a : job.axes) {
      proto::AxisInfo* ax = j->add_axes();
      ax->set_name(a.name);
      ax->set_min(a.min);
      ax->set_max(a.max);
      ax->set_points(a.points);
    }
  }
  for (const auto& [id, w] : workers_.all()) {
    proto::WorkerStatus* ws = s->add_workers();
    ws->set_identity(hex(id));
    ws->set_worker_name(w.ready.worker_name());
    ws->set_hostname(w.ready.hostname());
    ws->set_pid(w.ready.pid());
    ws->set_gpu_name(w.ready.gpu_name());
    ws->set_backend(w.ready.backend());
    ws->set_solver_slots(w.ready.solver_slots());
    ws->set_credits(w.credits);
    for (const CellKey& key : w.in_flight) {
      proto::CellRef* ref = ws->add_in_flight();
      ref->set_job_id(static_cast<std::uint64_t>(key.first));
      ref->set_cell_id(static_cast<std::uint64_t>(key.second));
      ref->set_attempt(static_cast<std::uint32_t>(scheduler_.lease(key).attempt));
    }
    ws->set_expires_in_s(std::chrono::duration<double>(w.expiry - now).count());
    ws->set_results(w.results);
  }
  *s->mutable_counters() = server.counters;
  s->mutable_counters()->set_curve_refused(server.curve_refused);
  s->set_endpoint(server.endpoint);
  s->set_db_path(config_.db_path);
  s->set_uptime_s(std::chrono::duration<double>(now - server.started_at).count());
  out_.send(identity, env);
}

void Control::on_cancel(const std::string& identity, const proto::CancelJob& req) {
  JobState* job = scheduler_.find_job(static_cast<std::int64_t>(req.job_id()));
  if (!job) {
    out_.send_error(identity, proto::ERROR_NO_SUCH_JOB, "no job " + std::to_string(req.job_id()));
    return;
  }
  scheduler_.cancel(*job);
  proto::Envelope env;
  env.mutable_cancel_reply()->set_job_id(req.job_id());
  env.mutable_cancel_reply()->set_state(job->state);
  out_.send(identity, env);
}

}  // namespace trajlut::coordinator
