#include "run_command.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "control_commands.h"
#include "exit_codes.h"
#include "job_spec.h"
#include "progress.h"
#include "text_format.h"
#include "trajlut/coordinator/client.h"
#include "trajlut/coordinator/coordinator.h"
#include "trajlut/daemon/stop_signals.h"
#include "trajlut/gpu_collision/batch.h"
#include "trajlut/store/lookup_table.h"
#include "trajlut/store/sqlite.h"
#include "trajlut/worker/worker.h"

namespace trajlut::cli {
namespace {

struct RunOptions {
  JobFileOptions job;
  std::string db;
  std::string endpoint = "tcp://127.0.0.1:*";
  int workers = 0;  // 0: one per GPU, or one CPU worker when there is no GPU
  int threads = 0;  // 0: all cores, split over the workers
  bool cpu = false;
  int seeded_starts = -1;  // -1: the scenario's starts (worker::WorkerConfig::max_seeded_starts)
  int max_seeds = coordinator::CoordinatorConfig{}.max_seeds;
  double log_interval_s = 10;
  double heartbeat_s = 1;
  std::string log_level = "warn";
};

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

ProgressSnapshot snapshot(const proto::JobStatus& j, double elapsed_s) {
  ProgressSnapshot s;
  s.n_cells = j.n_cells();
  s.done = j.done() + j.failed();
  s.failed = j.failed() + j.solver_failed();
  s.infeasible = j.infeasible();
  s.elapsed_s = elapsed_s;
  s.refinements = format_refinements(j);
  return s;
}

Exit exit_for_sqlite(int code) {
  const int primary = code & 0xff;
  return primary == SQLITE_CORRUPT || primary == SQLITE_NOTADB ? Exit::kBadDatabase : Exit::kRuntime;
}

// The embedded coordinator's failure is this command's error, with the coordinator's
// message (which names the table for SQLite errors: full disk, corrupt page, read-only).
[[noreturn]] void fail_with_coordinator_error(coordinator::Coordinator& coord) {
  try {
    coord.wait();
  } catch (const store::SqliteError& e) {
    throw CliError(exit_for_sqlite(e.code()), e.what());
  }
  throw CliError(Exit::kRuntime, "the coordinator stopped before the job finished");
}

bool finished(const proto::JobStatus& j) {
  return j.state() != "running" || (j.done() + j.failed() >= j.n_cells() && j.refinements_pending() == 0 &&
                                    j.refinements_leased() == 0);
}

void run_embedded(const RunOptions& o) {
  // 1. Everything the user typed is checked before any file is created or opened for
  //    writing: a bad scenario or a foreign database leaves the disk as it was.
  const proto::JobSpec spec = make_job_spec(o.job, /*resume_existing=*/true);
  const lookup::TableFile existing = lookup::inspect_table_file(o.db);

  // One worker per GPU (worker i on GPU i mod n_gpus when --workers is given);
  // without a usable GPU, CPU workers, said so on stderr.
  const int n_gpus = o.cpu ? 0 : collision::cuda_device_count();
  const bool use_cuda = n_gpus > 0;
  const int n_workers = o.workers > 0 ? o.workers : std::max(1, n_gpus);
  const int cores = std::max(1u, std::thread::hardware_concurrency());
  const int threads = o.threads > 0 ? o.threads : std::max(1, cores / n_workers);

  // The daemons' info lines would break the progress line on a terminal: warnings only,
  // unless asked.
  spdlog::set_level(spdlog::level::from_str(o.log_level));
  daemon::install_stop_signals();
  const Clock::time_point t0 = Clock::now();

  // 2. The coordinator, in this process, on a loopback port of its own.
  coordinator::CoordinatorConfig cc;
  cc.endpoint = o.endpoint;
  cc.db_path = o.db;
  cc.max_seeds = o.max_seeds;
  cc.heartbeat_interval = std::chrono::milliseconds(static_cast<long>(o.heartbeat_s * 1000));
  const std::unique_ptr<coordinator::Coordinator> started = [&] {
    try {
      return std::make_unique<coordinator::Coordinator>(cc);
    } catch (const store::SqliteError& e) {
      throw CliError(exit_for_sqlite(e.code()), e.what());
    }
  }();
  coordinator::Coordinator& coord = *started;
  const std::string endpoint = coord.endpoint();

  coordinator::ClientConfig client_config;
  client_config.endpoint = endpoint;
  client_config.timeout = std::chrono::milliseconds(30000);
  coordinator::ControlClient client(client_config);
  // A call the coordinator cannot answer because its loop died reports why it died.
  const auto call = [&](const auto& request) {
    if (coord.stopped()) fail_with_coordinator_error(coord);
    try {
      return call_coordinator(endpoint, request);
    } catch (const CliError& e) {
      if (e.code() == Exit::kUnavailable && coord.stopped()) fail_with_coordinator_error(coord);
      throw;
    }
  };
  const proto::SubmitReply submitted = call([&] { return client.submit(spec); });
  const std::uint64_t job_id = submitted.job_id();
  const auto job_status = [&] {
    const proto::StatusReply reply = call([&] { return client.status(job_id); });
    if (reply.jobs_size() != 1) {
      throw CliError(Exit::kRuntime, "coordinator returned no status for job " + std::to_string(job_id));
    }
    return reply.jobs(0);
  };
  if (!submitted.note().empty()) std::fprintf(stderr, "trajlut run: note: %s\n", submitted.note().c_str());
  proto::JobStatus status = job_status();
  const std::uint64_t done_at_start = status.done() + status.failed();
  std::fprintf(stderr, "trajlut run: job %llu '%s' %s in %s: %llu cells, %llu stored already%s\n",
               static_cast<unsigned long long>(job_id), printable(status.name()).c_str(),
               submitted.resumed() ? "resumed" : "created", o.db.c_str(),
               static_cast<unsigned long long>(status.n_cells()),
               static_cast<unsigned long long>(done_at_start),
               existing == lookup::TableFile::kOlder ? " (schema migrated)" : "");

  // 3. Local workers, unless there is nothing left to compute.
  std::vector<std::unique_ptr<worker::Worker>> workers;
  if (!finished(status)) {
    std::string placement;
    for (int i = 0; i < n_workers; ++i) {
      worker::WorkerConfig wc;
      wc.endpoint = endpoint;
      wc.threads = threads;
      wc.force_cpu = !use_cuda;
      wc.max_seeded_starts = o.seeded_starts;
      if (use_cuda) wc.gpu = i % n_gpus;
      wc.heartbeat_interval = cc.heartbeat_interval;
      wc.name = "run-" + std::to_string(::getpid()) + "/" + std::to_string(i);
      workers.push_back(std::make_unique<worker::Worker>(wc));
      if (use_cuda) {
        placement += (i ? ", " : "") + std::string("worker ") + std::to_string(i) + " on GPU " +
                     std::to_string(wc.gpu) + " (" + workers.back()->gpu_name() + ")";
      }
    }
    if (use_cuda) {
      std::fprintf(stderr, "trajlut run: %d GPU(s); %d worker(s) x %d solver thread(s), CUDA collision: %s\n",
                   n_gpus, n_workers, threads, placement.c_str());
    } else {
      std::fprintf(stderr, "trajlut run: %s: %d CPU worker(s) x %d solver thread(s), CPU collision\n",
                   o.cpu ? "--cpu" : "no usable CUDA device", n_workers, threads);
    }
  }

  // 4. Progress until the table is complete or we are told to stop.
  const bool tty = ::isatty(STDERR_FILENO) == 1;
  ProgressReporter reporter(stderr, tty, o.log_interval_s, done_at_start);
  const auto poll = std::chrono::milliseconds(tty ? 250 : 500);
  while (!finished(status) && !daemon::stop_requested()) {
    reporter.update(snapshot(status, seconds_since(t0)));
    std::this_thread::sleep_for(poll);
    status = job_status();
  }
  reporter.finish(snapshot(status, seconds_since(t0)));

  // 5. Shut down: workers hand their cells in flight back, then the coordinator stops
  //    (cells still leased return to pending on the next start: resume).
  for (auto& w : workers) w->request_stop();
  for (auto& w : workers) w->wait();
  coord.request_stop();
  coord.wait();

  const std::uint64_t stored = status.done() + status.failed();
  if (daemon::stop_requested() && !finished(status)) {
    throw CliError(Exit::kInterrupted,
                   "interrupted: " + std::to_string(stored) + "/" + std::to_string(status.n_cells()) +
                       " cells stored in " + o.db + "; run the same command again to resume");
  }
  if (status.state() == "cancelled") {
    throw CliError(Exit::kRuntime, "job " + std::to_string(job_id) + " was cancelled");
  }
  std::printf("job %llu '%s': %llu cells in %s (converged %llu, feasible %llu, infeasible %llu, failed %llu); "
              "computed now %llu, already stored %llu; %.1f s\n",
              static_cast<unsigned long long>(job_id), printable(status.name()).c_str(),
              static_cast<unsigned long long>(status.n_cells()), o.db.c_str(),
              static_cast<unsigned long long>(status.converged()),
              static_cast<unsigned long long>(status.feasible()),
              static_cast<unsigned long long>(status.infeasible()),
              static_cast<unsigned long long>(status.solver_failed() + status.failed()),
              static_cast<unsigned long long>(stored - done_at_start),
              static_cast<unsigned long long>(done_at_start), seconds_since(t0));
}

}  // namespace

void add_run_command(CLI::App& app) {
  auto o = std::make_shared<RunOptions>();
  CLI::App* sub = app.add_subcommand(
      "run", "Compute a table on this machine (in-process coordinator + local workers)");
  sub->add_option("scenario", o->job.path, "Scenario YAML (see examples/)")->required();
  sub->add_option("--db", o->db, "SQLite file for the table (created, or resumed)")->required();
  sub->add_option("--grid-points", o->job.grid_points,
                  "Override the grid: N (every multi-point axis) or N1,N2,... (per axis)");
  sub->add_option("--name", o->job.name, "Job name (default: the scenario's name)");
  add_table_option(sub, &o->job);
  sub->add_option("--workers", o->workers,
                  "In-process workers, each with --threads solver threads (default: one per GPU, "
                  "worker i on GPU i mod the GPU count; one CPU worker when there is no GPU)")
      ->check(CLI::Range(1, 1024));
  sub->add_option("--threads", o->threads,
                  "Solver threads per worker (default: all cores split over the workers)")
      ->check(CLI::Range(0, 4096));
  sub->add_flag("--cpu", o->cpu, "CPU collision even when a GPU is available");
  sub->add_option("--seeded-starts", o->seeded_starts,
                  "Single-pass tables: starts of a cell that has seeds (at most max(1, N - 1) seeds, then "
                  "heuristic guesses; default: the scenario's starts, as for a cell without seeds)")
      ->check(CLI::Range(1, 1000));
  sub->add_option("--max-seeds", o->max_seeds,
                  "Seeds sent with a cell, as trajlut-coordinator --max-seeds (0: every cell from "
                  "cold starts, so the table does not depend on the order cells are solved in)")
      ->check(CLI::Range(0, 64))
      ->capture_default_str();
  sub->add_option("--endpoint", o->endpoint,
                  "Loopback endpoint of the in-process coordinator")
      ->capture_default_str();
  sub->add_option("--log-interval", o->log_interval_s,
                  "Seconds between progress lines when stderr is not a terminal")
      ->check(CLI::Range(0.0, 86400.0))
      ->capture_default_str();
  sub->add_option("--log-level", o->log_level,
                  "Coordinator/worker log level: trace, debug, info, warn, error, off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}))
      ->capture_default_str();
  sub->footer(
      "Progress (done / failed / rate / ETA) goes to stderr: one updating line on a\n"
      "terminal, a log line every --log-interval seconds otherwise; the summary goes to\n"
      "stdout.  Interrupted (Ctrl-C, exit 130) and re-run with the same scenario, grid and\n"
      "database, it resumes: stored cells are not recomputed.  GPUs: one in-process worker\n"
      "per CUDA device (CUDA_VISIBLE_DEVICES selects them); without a usable GPU the run\n"
      "says so on stderr and uses CPU workers.\n\n"
      "Examples:\n"
      "  trajlut run examples/capture.yaml --db capture.sqlite\n"
      "  trajlut run examples/catch.yaml --db catch.sqlite --grid-points 3 --threads 2\n"
      "  trajlut run examples/capture.yaml --db capture.sqlite --cpu 2> run.log\n");
  sub->callback([o] { run_embedded(*o); });
}

}  // namespace trajlut::cli
