// trajlut-bench-farm: sustained dispatch and result-commit rate of the coordinator.
//
// An in-process trajlut::coordinator::Coordinator (the real one: ROUTER, scheduler, SQLite
// store in WAL mode, commit before ack) serves N simulated workers on loopback.  The
// simulated workers are light DEALER clients in this program that speak the real protocol
// (proto/PROTOCOL.md): READY, REQUEST credits, CELL -> RESULT + REQUEST{1} at once,
// HEARTBEAT every interval, RESULT_ACK counted.  No solver runs, so the numbers are the
// farm's own ceiling: cells dispatched, results validated, committed and acknowledged per
// second.  Each result is a realistic converged CellResult (7 joints x 5 control points,
// 30 via points; ~2.3 KB on the wire), so the coordinator also ships neighbour seeds.
//
//   trajlut-bench-farm [--run WORKERSxSLOTS]... [--cells 20000] [--client-threads 2]
//                      [--scenario examples/catch.yaml] [--db-dir /tmp] [--heartbeat-ms 1000]
//                      [--planner-version V] [--help]
// A benchmark, not a test: it prints a table and asserts nothing about speed.  It fails
// (exit 1) only if the run is wrong: not every cell stored exactly once, errors, or a
// simulated worker refused by the coordinator (ERROR_VERSION_MISMATCH).
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>
#include <zmq.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "trajlut/common/cell_result.h"
#include "trajlut/common/scenario.h"
#include "trajlut/coordinator/client.h"
#include "trajlut/coordinator/coordinator.h"
#include "trajlut/proto/wire.h"

namespace {

using Clock = std::chrono::steady_clock;
namespace proto = trajlut::proto;
namespace fs = std::filesystem;

struct Config {
  int workers = 200;
  int slots = 2;  // credits each simulated worker offers (its "solver threads")
  long cells = 20000;
  int client_threads = 2;
  int heartbeat_ms = 1000;
  int planner_version = trajlut::kPlannerVersion;  // what the simulated workers announce in READY
  std::string scenario = "examples/catch.yaml";  // relative to the working directory
  std::string db_dir = fs::temp_directory_path().string();
  std::vector<std::string> runs;  // "WORKERSxSLOTS" per table row
};

// Set by the first client thread whose worker the coordinator refuses to register: the run
// cannot make progress, so it ends with that reason instead of retrying.
class Refusal {
 public:
  void set(const std::string& reason) {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (!refused_.load()) reason_ = reason;
    refused_ = true;
  }
  bool refused() const { return refused_.load(std::memory_order_relaxed); }
  std::string reason() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    return reason_;
  }

 private:
  mutable std::mutex mutex_;
  std::atomic<bool> refused_{false};
  std::string reason_;
};

// Per-thread tallies, merged after the run.
struct Tally {
  long cells_received = 0;
  long re_registered = 0;  // ERROR_UNKNOWN_WORKER answered with READY again (protocol rule)
  long acks_stored = 0;
  long acks_discarded = 0;
  long errors = 0;
  std::vector<double> latency_ms;  // CELL received -> its RESULT_ACK received
};

proto::CellResult make_result() {
  proto::CellResult r;
  r.set_status(proto::CELL_CONVERGED);
  r.set_reason("bench: simulated");
  r.set_cost(12.5);
  r.set_max_violation(1e-7);
  r.set_t(0.6);
  const int n_joints = 7, n_ctrl = 5, n_via = 30;
  r.set_n_joints(n_joints);
  r.set_n_ctrl(n_ctrl);
  for (int i = 0; i < n_joints * n_ctrl; ++i) r.add_coefficients(0.01 * i - 0.3);
  r.set_n_via(n_via);
  for (int i = 0; i < n_via; ++i) {
    r.add_t_via(0.6 * i / (n_via - 1));
    for (int j = 0; j < n_joints; ++j) r.add_q_via(0.001 * i * (j + 1));
  }
  r.set_min_signed_distance(0.05);
  r.set_iterations(40);
  r.set_evaluations(60);
  r.set_starts(4);
  r.set_best_start(0);
  r.mutable_time()->set_wall_s(0.5);
  return r;
}

// One simulated worker session.
struct SimWorker {
  zmq::socket_t socket;
  std::string name;
  Clock::time_point next_heartbeat;
  // cell_id -> time its CELL arrived, for the ack latency (cells in flight are few).
  std::vector<std::pair<std::uint64_t, Clock::time_point>> in_flight;
};

void send(zmq::socket_t& s, proto::Envelope& env) {
  const std::string bytes = proto::encode(env);
  s.send(zmq::buffer(bytes), zmq::send_flags::none);
}

// READY, then REQUEST{credits = slots}: a fresh session (cells held before are gone).
void register_worker(SimWorker& w, int slots, int planner_version) {
  w.in_flight.clear();
  proto::Envelope ready;
  ready.mutable_ready()->set_worker_name(w.name);
  ready.mutable_ready()->set_hostname("bench");
  ready.mutable_ready()->set_pid(::getpid());
  ready.mutable_ready()->set_backend("cpu");
  ready.mutable_ready()->set_solver_slots(slots);
  // The coordinator registers only workers of its own planner version (PROTOCOL.md).
  ready.mutable_ready()->set_planner_version(planner_version);
  send(w.socket, ready);
  proto::Envelope request;
  request.mutable_request()->set_credits(slots);
  send(w.socket, request);
}

// Runs `count` simulated workers from one thread until `stop`.
void client_thread(zmq::context_t& ctx, const std::string& endpoint, int first, int count,
                   const Config& config, const proto::CellResult& result_template,
                   const std::atomic<bool>& stop, Refusal& refusal, Tally& tally) {
  std::vector<SimWorker> workers(static_cast<std::size_t>(count));
  std::vector<zmq::pollitem_t> items;
  for (int i = 0; i < count; ++i) {
    SimWorker& w = workers[static_cast<std::size_t>(i)];
    w.socket = zmq::socket_t(ctx, zmq::socket_type::dealer);
    w.socket.set(zmq::sockopt::linger, 0);
    w.socket.connect(endpoint);
    w.name = "sim-" + std::to_string(first + i);
    register_worker(w, config.slots, config.planner_version);
    w.next_heartbeat = Clock::now() + std::chrono::milliseconds(config.heartbeat_ms);
    items.push_back({w.socket.handle(), 0, ZMQ_POLLIN, 0});
  }
  proto::Envelope result_env;
  *result_env.mutable_result()->mutable_result() = result_template;
  proto::Envelope credit_env;
  credit_env.mutable_request()->set_credits(1);
  proto::Envelope heartbeat_env;
  heartbeat_env.mutable_heartbeat();

  while (!stop.load(std::memory_order_relaxed) && !refusal.refused()) {
    // Never an infinite timeout: heartbeats and the stop flag are checked every 50 ms.
    zmq::poll(items.data(), items.size(), std::chrono::milliseconds(50));
    const Clock::time_point now = Clock::now();
    for (std::size_t i = 0; i < workers.size(); ++i) {
      SimWorker& w = workers[i];
      if (items[i].revents & ZMQ_POLLIN) {
        zmq::message_t msg;
        while (w.socket.recv(msg, zmq::recv_flags::dontwait)) {
          const proto::Decoded d = proto::decode(msg.data(), msg.size(), proto::kDefaultMaxMessageBytes);
          if (d.status != proto::DecodeStatus::kOk) {
            ++tally.errors;
            continue;
          }
          const proto::Envelope& env = d.envelope;
          if (env.has_cell()) {
            ++tally.cells_received;
            w.in_flight.emplace_back(env.cell().cell_id(), Clock::now());
            proto::Result* r = result_env.mutable_result();
            r->set_job_id(env.cell().job_id());
            r->set_cell_id(env.cell().cell_id());
            r->set_attempt(env.cell().attempt());
            send(w.socket, result_env);
            send(w.socket, credit_env);
          } else if (env.has_result_ack()) {
            const proto::ResultAck& ack = env.result_ack();
            (ack.stored() ? tally.acks_stored : tally.acks_discarded)++;
            const auto it = std::find_if(w.in_flight.begin(), w.in_flight.end(),
                                         [&](const auto& p) { return p.first == ack.cell_id(); });
            if (it != w.in_flight.end()) {
              tally.latency_ms.push_back(
                  std::chrono::duration<double, std::milli>(Clock::now() - it->second).count());
              w.in_flight.erase(it);
            }
          } else if (env.has_error() && env.error().code() == proto::ERROR_VERSION_MISMATCH) {
            // Not registered, and READY again would be refused again: the run ends.
            refusal.set(w.name + " refused by the coordinator: " + env.error().reason());
            break;
          } else if (env.has_error() && env.error().code() == proto::ERROR_UNKNOWN_WORKER) {
            // The coordinator lost us (e.g. the host stalled past the liveness window):
            // register again, as PROTOCOL.md asks.  Counted, and the row is flagged.
            ++tally.re_registered;
            register_worker(w, config.slots, config.planner_version);
          } else if (env.has_error()) {
            ++tally.errors;
            std::fprintf(stderr, "%s: error from coordinator: %s\n", w.name.c_str(),
                         env.error().reason().c_str());
          }
          // HEARTBEAT and JOB_SCENARIO need no answer: any message keeps us alive.
        }
      }
      if (now >= w.next_heartbeat) {
        send(w.socket, heartbeat_env);
        w.next_heartbeat = now + std::chrono::milliseconds(config.heartbeat_ms);
      }
    }
  }
  for (SimWorker& w : workers) {
    proto::Envelope bye;
    bye.mutable_disconnect()->set_reason("bench done");
    send(w.socket, bye);
  }
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t i = static_cast<std::size_t>(std::min<double>(v.size() - 1, p * (v.size() - 1) + 0.5));
  return v[i];
}

struct RowResult {
  int workers = 0, slots = 0;
  long cells = 0;
  double wall_s = 0;
  long stored = 0;
  double p50 = 0, p99 = 0;
  long re_registered = 0;
  proto::Counters counters;
  bool ok = false;
};

RowResult run_once(const Config& base, int workers, int slots) {
  Config config = base;
  config.workers = workers;
  config.slots = slots;
  const fs::path db = fs::path(config.db_dir) /
                      ("trajlut-bench-farm-" + std::to_string(::getpid()) + "-" +
                       std::to_string(workers) + "x" + std::to_string(slots) + ".sqlite");
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(db.string() + suffix);

  trajlut::coordinator::CoordinatorConfig cc;
  cc.endpoint = "tcp://127.0.0.1:*";
  cc.db_path = db.string();
  cc.heartbeat_interval = std::chrono::milliseconds(config.heartbeat_ms);
  trajlut::coordinator::Coordinator coordinator(cc);

  // A cube-ish grid over the scenario's axes with at least `cells` cells.
  trajlut::coordinator::ClientConfig client_config;
  client_config.endpoint = coordinator.endpoint();
  client_config.timeout = std::chrono::milliseconds(60000);
  trajlut::coordinator::ControlClient client(client_config);
  const int n_axes = static_cast<int>(trajlut::load_scenario(config.scenario).axes.size());
  const int per_axis = static_cast<int>(std::ceil(std::pow(static_cast<double>(config.cells), 1.0 / n_axes)));
  const std::vector<int> grid(static_cast<std::size_t>(n_axes), per_axis);
  const proto::SubmitReply job = client.submit(trajlut::coordinator::make_job_spec(config.scenario, grid));

  zmq::context_t ctx(2);
  std::atomic<bool> stop{false};
  Refusal refusal;
  const proto::CellResult result_template = make_result();
  const int threads = std::max(1, std::min(config.client_threads, workers));
  std::vector<Tally> tallies(static_cast<std::size_t>(threads));
  std::vector<std::thread> pool;
  const Clock::time_point t0 = Clock::now();
  int first = 0;
  for (int t = 0; t < threads; ++t) {
    const int count = workers / threads + (t < workers % threads ? 1 : 0);
    pool.emplace_back(client_thread, std::ref(ctx), coordinator.endpoint(), first, count,
                      std::cref(config), std::cref(result_template), std::cref(stop),
                      std::ref(refusal), std::ref(tallies[static_cast<std::size_t>(t)]));
    first += count;
  }
  // Done when every cell's result is stored (the coordinator's own count, from SQLite).
  RowResult row;
  row.workers = workers;
  row.slots = slots;
  row.cells = static_cast<long>(job.n_cells());
  proto::JobStatus status;
  while (true) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    status = client.status(job.job_id()).jobs(0);
    if (status.done() + status.failed() >= status.n_cells()) break;
    if (refusal.refused()) break;
    if (std::chrono::duration<double>(Clock::now() - t0).count() > 600) break;  // give up: 10 min
  }
  row.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  stop = true;
  for (std::thread& t : pool) t.join();
  if (refusal.refused()) {
    coordinator.request_stop();
    coordinator.wait();
    for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(db.string() + suffix);
    throw std::runtime_error(refusal.reason());
  }
  const proto::StatusReply final_status = client.status(job.job_id());
  row.counters = final_status.counters();
  row.stored = static_cast<long>(final_status.jobs(0).done());
  std::vector<double> latency;
  long errors = 0;
  for (const Tally& t : tallies) {
    latency.insert(latency.end(), t.latency_ms.begin(), t.latency_ms.end());
    errors += t.errors;
    row.re_registered += t.re_registered;
  }
  row.p50 = percentile(latency, 0.50);
  row.p99 = percentile(latency, 0.99);
  row.ok = row.stored == row.cells && final_status.jobs(0).failed() == 0 && errors == 0 &&
           row.counters.invalid_results() == 0;
  coordinator.request_stop();
  coordinator.wait();
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(db.string() + suffix);
  return row;
}

}  // namespace

int main(int argc, char** argv) {
  Config config;
  CLI::App app{"trajlut-bench-farm: coordinator dispatch + commit rate with simulated workers"};
  app.add_option("--cells", config.cells, "cells per run (rounded up to a cube-ish grid)")
      ->capture_default_str();
  app.add_option("--client-threads", config.client_threads,
                 "threads driving the simulated workers")->capture_default_str();
  app.add_option("--scenario", config.scenario,
                 "scenario whose axes the grid uses (default: examples/catch.yaml of the working directory)")
      ->check(CLI::ExistingFile);
  app.add_option("--db-dir", config.db_dir, "directory of the benchmark's SQLite files")
      ->capture_default_str();
  app.add_option("--heartbeat-ms", config.heartbeat_ms, "heartbeat interval")->capture_default_str();
  app.add_option("--planner-version", config.planner_version,
                 "planner version the simulated workers announce (another than this build's is refused)")
      ->capture_default_str();
  app.add_option("--run", config.runs, "WORKERSxSLOTS per table row (default 200x1 200x2 400x2)");
  CLI11_PARSE(app, argc, argv);
  // The coordinator logs every worker's READY/DISCONNECT at info: noise at 200+ workers.
  spdlog::set_level(spdlog::level::warn);
  if (config.runs.empty()) config.runs = {"200x1", "200x2", "400x2"};
  if (!fs::is_regular_file(config.scenario)) {
    std::fprintf(stderr, "trajlut-bench-farm: scenario %s not found (run from the repository root, or pass --scenario)\n",
                 config.scenario.c_str());
    return 2;
  }

  char host[256] = {};
  ::gethostname(host, sizeof host - 1);
  std::printf("trajlut farm load: in-process coordinator (SQLite WAL, commit before ack), "
              "simulated DEALER workers on loopback, protocol v%u\n",
              proto::kProtocolVersion);
  std::printf("host %s, %u hardware threads, %d client threads, db in %s, scenario %s\n\n", host,
              std::thread::hardware_concurrency(), config.client_threads, config.db_dir.c_str(),
              config.scenario.c_str());
  std::printf("%8s %6s %8s %8s %10s %12s %12s %6s %6s %8s %6s %4s\n", "workers", "slots",
              "cells", "wall_s", "cells/s", "ack_p50_ms", "ack_p99_ms", "late", "dup", "invalid",
              "re-reg", "ok");
  bool all_ok = true;
  for (const std::string& run : config.runs) {
    int workers = 0, slots = 0;
    if (std::sscanf(run.c_str(), "%dx%d", &workers, &slots) != 2 || workers < 1 || slots < 1) {
      std::fprintf(stderr, "--run %s: expected WORKERSxSLOTS, e.g. 200x2\n", run.c_str());
      return 2;
    }
    RowResult r;
    try {
      r = run_once(config, workers, slots);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "trajlut-bench-farm: %s\n", e.what());
      return 1;
    }
    std::printf("%8d %6d %8ld %8.2f %10.0f %12.2f %12.2f %6llu %6llu %8llu %6ld %4s\n",
                r.workers, r.slots, r.cells, r.wall_s, r.stored / r.wall_s, r.p50, r.p99,
                static_cast<unsigned long long>(r.counters.late_results_discarded()),
                static_cast<unsigned long long>(r.counters.duplicate_results_discarded()),
                static_cast<unsigned long long>(r.counters.invalid_results()), r.re_registered,
                r.ok ? "yes" : "NO");
    std::fflush(stdout);
    all_ok = all_ok && r.ok;
  }
  std::printf("\ncells/s: results stored (committed to SQLite, then acknowledged) per second of "
              "wall time, from the first READY to the last commit.\nack_p50/p99: CELL received -> "
              "its RESULT_ACK received, per cell.  re-reg: sessions re-registered after "
              "ERROR_UNKNOWN_WORKER (a stalled host); ok: every cell stored exactly once, no "
              "errors.\n");
  return all_ok ? 0 : 1;
}
