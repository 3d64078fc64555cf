#include "control_commands.h"

#include <google/protobuf/util/json_util.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <sstream>
#include <thread>

#include "job_id.h"
#include "job_spec.h"
#include "progress.h"
#include "text_format.h"
#include "trajlut/daemon/stop_signals.h"

namespace trajlut::cli {
namespace {

struct ConnectionOptions {
  std::string endpoint;
  std::string curve_server_key;
  std::string curve_secret_key;
  double timeout_s = 5;
};

// Defaults from the environment, so cluster users set them once (e.g. in
// /etc/trajlut/client.conf sourced by their shell).
std::string env_or(const char* name, const char* fallback) {
  const char* v = std::getenv(name);
  return v && *v ? v : fallback;
}

void add_connection_options(CLI::App* sub, ConnectionOptions* c) {
  c->endpoint = env_or("TRAJLUT_ENDPOINT", "tcp://127.0.0.1:5555");
  c->curve_server_key = env_or("TRAJLUT_CURVE_SERVER_KEY", "");
  c->curve_secret_key = env_or("TRAJLUT_CURVE_SECRET_KEY", "");
  sub->add_option("--endpoint,-e", c->endpoint,
                  "Coordinator endpoint (env TRAJLUT_ENDPOINT)")
      ->capture_default_str();
  sub->add_option("--curve-server-key", c->curve_server_key,
                  "Coordinator's CURVE public key file (env TRAJLUT_CURVE_SERVER_KEY)");
  sub->add_option("--curve-secret-key", c->curve_secret_key,
                  "This client's CURVE secret key file (env TRAJLUT_CURVE_SECRET_KEY)");
  sub->add_option("--timeout", c->timeout_s, "Seconds to wait for each reply")
      ->check(CLI::Range(0.1, 3600.0))
      ->capture_default_str();
}

std::unique_ptr<coordinator::ControlClient> connect(const ConnectionOptions& c) {
  if (c.curve_server_key.empty() != c.curve_secret_key.empty()) {
    throw CliError(Exit::kUsage,
                   "--curve-server-key and --curve-secret-key go together (both or neither)");
  }
  coordinator::ClientConfig config;
  config.endpoint = c.endpoint;
  config.timeout = std::chrono::milliseconds(static_cast<long>(c.timeout_s * 1000));
  config.curve_server_key_file = c.curve_server_key;
  config.curve_secret_key_file = c.curve_secret_key;
  return call_coordinator(c.endpoint, [&] {
    try {
      return std::make_unique<coordinator::ControlClient>(config);
    } catch (const coordinator::ClientError&) {
      throw;
    } catch (const std::exception& e) {
      // Bad endpoint syntax, unreadable key file: the user's input.
      throw CliError(Exit::kUsage, e.what());
    }
  });
}

// ---- submit ------------------------------------------------------------------------------

struct SubmitOptions {
  JobFileOptions job;
  ConnectionOptions connection;
  bool resume = false;
};

void run_submit(const SubmitOptions& o) {
  // Validated locally first: a bad job file never reaches the coordinator.
  const proto::JobSpec spec = make_job_spec(o.job, o.resume);
  auto client = connect(o.connection);
  const proto::SubmitReply reply =
      call_coordinator(o.connection.endpoint, [&] { return client->submit(spec); });
  std::printf("job %llu %s: %llu cells\n", static_cast<unsigned long long>(reply.job_id()),
              reply.resumed() ? "resumed" : "submitted",
              static_cast<unsigned long long>(reply.n_cells()));
  if (!reply.note().empty()) std::fprintf(stderr, "trajlut submit: note: %s\n", reply.note().c_str());
}

// ---- status ------------------------------------------------------------------------------

struct StatusOptions {
  ConnectionOptions connection;
  std::uint64_t job_id = 0;
  bool watch = false;
  bool json = false;
  double interval_s = 2;
};

void run_status(const StatusOptions& o) {
  auto client = connect(o.connection);
  const bool tty = ::isatty(STDOUT_FILENO) == 1;
  if (o.watch) daemon::install_stop_signals();
  while (true) {
    const proto::StatusReply reply =
        call_coordinator(o.connection.endpoint, [&] { return client->status(o.job_id); });
    if (o.json) {
      // --watch --json: one JSON object per line (NDJSON), for `jq` or a log.
      std::cout << status_json(reply, !o.watch) << std::endl;
    } else {
      if (o.watch && tty) std::cout << "\033[H\033[2J";  // redraw the screen in place
      std::cout << format_status(reply) << std::flush;
    }
    if (!o.watch) return;
    // Sleep in small steps so Ctrl-C ends the watch promptly (exit 0: that is how one stops).
    const auto until = std::chrono::steady_clock::now() +
                       std::chrono::milliseconds(static_cast<long>(o.interval_s * 1000));
    while (std::chrono::steady_clock::now() < until) {
      if (daemon::stop_requested()) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    if (daemon::stop_requested()) return;
  }
}

// ---- cancel ------------------------------------------------------------------------------

struct CancelOptions {
  ConnectionOptions connection;
  std::uint64_t job_id = 0;
};

void run_cancel(const CancelOptions& o) {
  auto client = connect(o.connection);
  const proto::CancelReply reply =
      call_coordinator(o.connection.endpoint, [&] { return client->cancel(o.job_id); });
  std::printf("job %llu: %s\n", static_cast<unsigned long long>(reply.job_id()),
              reply.state().c_str());
}

}  // namespace

std::string format_status(const proto::StatusReply& reply) {
  std::ostringstream out;
  out << "coordinator " << reply.endpoint() << "  db " << reply.db_path() << "  up "
      << format_duration(reply.uptime_s()) << '\n';
  char line[256];
  std::snprintf(line, sizeof line, "%-5s %-20s %-10s %21s %7s %7s %9s %8s\n", "JOB", "NAME",
                "STATE", "DONE/CELLS", "FAILED", "INFEAS", "CELLS/S", "ETA");
  out << line;
  for (const proto::JobStatus& j : reply.jobs()) {
    const std::uint64_t finished = j.done() + j.failed();
    const std::uint64_t remaining = j.n_cells() > finished ? j.n_cells() - finished : 0;
    // ETA only while running and with a measured rate; never a division by zero.
    const double eta = (j.state() == "running" && j.rate_cells_per_s() > 0)
                           ? static_cast<double>(remaining) / j.rate_cells_per_s()
                           : -1;
    const double percent =
        j.n_cells() == 0 ? 100.0 : 100.0 * static_cast<double>(finished) / j.n_cells();
    char done[64];
    std::snprintf(done, sizeof done, "%llu/%llu (%.1f%%)",
                  static_cast<unsigned long long>(finished),
                  static_cast<unsigned long long>(j.n_cells()), percent);
    std::snprintf(line, sizeof line, "%-5llu %-20.20s %-10s %21s %7llu %7llu %9.2f %8s\n",
                  static_cast<unsigned long long>(j.job_id()), printable(j.name()).c_str(),
                  j.state().c_str(), done,
                  static_cast<unsigned long long>(j.failed() + j.solver_failed()),
                  static_cast<unsigned long long>(j.infeasible()), j.rate_cells_per_s(),
                  format_duration(eta).c_str());
    out << line;
    const std::string refinements = format_refinements(j);
    if (!refinements.empty()) out << "      " << refinements << '\n';
  }
  std::size_t in_flight = 0;
  std::size_t cuda = 0;
  for (const proto::WorkerStatus& w : reply.workers()) {
    in_flight += static_cast<std::size_t>(w.in_flight_size());
    if (w.backend() == "cuda") ++cuda;
  }
  out << "workers " << reply.workers_size() << " (cuda " << cuda << ", cpu "
      << reply.workers_size() - static_cast<int>(cuda) << "), cells in flight " << in_flight
      << '\n';
  const proto::Counters& c = reply.counters();
  out << "results stored " << c.results_stored() << ", worker losses " << c.worker_losses()
      << ", re-issued " << c.cells_reissued() << ", abandoned " << c.cells_abandoned()
      << "; rejected: malformed " << c.malformed_frames() + c.malformed_messages()
      << ", oversized " << c.oversized_messages() << ", version " << c.version_mismatches()
      << ", unknown " << c.unknown_commands() + c.unknown_worker_messages() << ", late "
      << c.late_results_discarded() << ", duplicate " << c.duplicate_results_discarded()
      << ", invalid " << c.invalid_results() << ", curve refused " << c.curve_refused() << '\n';
  return out.str();
}

std::string format_refinements(const proto::JobStatus& job) {
  if (job.table() == proto::TABLE_SINGLE_PASS) return "";
  std::string text = "refinements left " + std::to_string(job.refinements_pending() + job.refinements_leased()) +
                     ", improved per sweep";
  if (job.sweeps().empty()) text += " -";
  for (const proto::SweepStatus& s : job.sweeps()) text += " " + std::to_string(s.improved());
  return text;
}

std::string status_json(const proto::StatusReply& reply, bool pretty) {
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = pretty;
  options.always_print_primitive_fields = true;
  options.preserve_proto_field_names = true;
  std::string json;
  const auto status = google::protobuf::util::MessageToJsonString(reply, &json, options);
  if (!status.ok()) throw CliError(Exit::kRuntime, "status as JSON: " + status.ToString());
  return json;
}

void add_control_commands(CLI::App& app) {
  auto submit = std::make_shared<SubmitOptions>();
  CLI::App* s = app.add_subcommand("submit", "Submit a job (a scenario YAML) to a coordinator");
  s->add_option("job", submit->job.path, "Job file: a scenario YAML (see examples/)")->required();
  s->add_option("--name", submit->job.name, "Job name (default: the scenario's name)");
  s->add_option("--grid-points", submit->job.grid_points,
                "Override the grid: N (every multi-point axis) or N1,N2,... (per axis)");
  add_table_option(s, &submit->job);
  s->add_flag("--resume", submit->resume,
              "Return the existing job with the same scenario and grid instead of a new one");
  add_connection_options(s, &submit->connection);
  s->footer(
      "The file is validated here first; a bad field is reported with its YAML path and\n"
      "nothing is sent.\n\n"
      "Examples:\n"
      "  trajlut submit examples/capture.yaml --endpoint tcp://head01:5555\n"
      "  trajlut submit job.yaml --grid-points 5,5,5 --name coarse-pass\n"
      "  TRAJLUT_ENDPOINT=tcp://head01:5555 trajlut submit job.yaml --resume\n");
  s->callback([submit] { run_submit(*submit); });

  auto status = std::make_shared<StatusOptions>();
  CLI::App* st = app.add_subcommand("status", "Jobs, workers and counters of a coordinator");
  st->add_option("--job", status->job_id, "Only this job (default: all)")->check(job_id_check());
  st->add_flag("--watch,-w", status->watch, "Refresh until Ctrl-C");
  st->add_option("--interval", status->interval_s, "Seconds between refreshes with --watch")
      ->check(CLI::Range(0.1, 3600.0))
      ->capture_default_str();
  st->add_flag("--json", status->json,
               "The StatusReply as JSON (proto field names); with --watch one object per line");
  add_connection_options(st, &status->connection);
  st->footer(
      "Examples:\n"
      "  trajlut status\n"
      "  trajlut status --watch --interval 5\n"
      "  trajlut status --json | jq '.jobs[] | {job_id, done, n_cells}'\n");
  st->callback([status] { run_status(*status); });

  auto cancel = std::make_shared<CancelOptions>();
  CLI::App* c = app.add_subcommand("cancel", "Cancel a job (stored results stay in the table)");
  c->add_option("job", cancel->job_id, "Job id (see trajlut status)")->required()->check(job_id_check());
  add_connection_options(c, &cancel->connection);
  c->footer(
      "Examples:\n"
      "  trajlut cancel 3\n"
      "  trajlut cancel 3 --endpoint tcp://head01:5555\n");
  c->callback([cancel] { run_cancel(*cancel); });
}

}  // namespace trajlut::cli
