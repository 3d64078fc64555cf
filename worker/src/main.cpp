// trajlut-worker: the farm's solver daemon (systemd template unit in deploy/).
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <pthread.h>

#include <csignal>
#include <cstdlib>
#include <thread>

#include "trajlut/daemon/stop_signals.h"
#include "trajlut/worker/worker.h"

namespace {

trajlut::worker::Worker* g_worker = nullptr;

extern "C" void on_signal(int) {
  if (g_worker) g_worker->request_stop();
}

}  // namespace

int main(int argc, char** argv) {
  trajlut::worker::WorkerConfig config;
  CLI::App app{"trajlut-worker: solves table cells handed out by trajlut-coordinator "
               "(protocol: proto/PROTOCOL.md)"};
  int heartbeat_ms = static_cast<int>(config.heartbeat_interval.count());
  int reconnect_initial_ms = static_cast<int>(config.reconnect_initial.count());
  int reconnect_max_ms = static_cast<int>(config.reconnect_max.count());
  std::string log_level = "info";
  app.add_option("--endpoint", config.endpoint, "coordinator endpoint")->capture_default_str();
  app.add_option("--threads", config.threads, "solver threads (cells solved at once)")
      ->capture_default_str()->check(CLI::Range(1, 1024));
  CLI::Option* cpu = app.add_flag("--cpu", config.force_cpu, "CPU collision backend even when a GPU is available");
  app.add_option("--gpu", config.gpu,
                 "CUDA device index of this worker (one worker per GPU); an error when that GPU "
                 "is not usable. Default: GPU 0 when one is usable, else CPU (logged)")
      ->check(CLI::Range(0, 1023))
      ->excludes(cpu);
  app.add_option("--name", config.name, "worker name in status and the table (default host:pid)");
  app.add_option("--seeded-starts", config.max_seeded_starts,
                 "single-pass cells: starts of a cell that has seeds (at most max(1, N - 1) seeds, then "
                 "heuristic guesses); default: the scenario's starts, as for a cell without seeds")
      ->check(CLI::Range(1, 1000));
  app.add_option("--heartbeat-ms", heartbeat_ms, "heartbeat interval [ms]")
      ->capture_default_str()->check(CLI::Range(1, 600000));
  app.add_option("--liveness", config.liveness,
                 "heartbeats the coordinator may miss before we reconnect")
      ->capture_default_str()->check(CLI::Range(1, 1000));
  app.add_option("--reconnect-initial-ms", reconnect_initial_ms, "first reconnect delay [ms]")
      ->capture_default_str()->check(CLI::Range(1, 600000));
  app.add_option("--reconnect-max-ms", reconnect_max_ms, "reconnect delay cap (doubling) [ms]")
      ->capture_default_str()->check(CLI::Range(1, 3600000));
  app.add_option("--curve-server-key", config.curve_server_key_file,
                 "the coordinator's CURVE public key file (Z85)");
  app.add_option("--curve-secret-key", config.curve_secret_key_file,
                 "this worker's CURVE secret key file (Z85); its public key must be on the "
                 "coordinator's allow-list");
  app.add_option("--max-message-bytes", config.max_message_bytes, "largest accepted message")
      ->capture_default_str();
  app.add_option("--bench-fake-solver-ms", config.bench_fake_solver_ms,
                 "LOAD BENCHMARK ONLY: do not solve; sleep this long per cell and report a "
                 "failed result ('bench fake solver')")
      ->check(CLI::Range(0, 3600000));
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  spdlog::set_level(spdlog::level::from_str(log_level));
  config.heartbeat_interval = std::chrono::milliseconds(heartbeat_ms);
  config.reconnect_initial = std::chrono::milliseconds(reconnect_initial_ms);
  config.reconnect_max = std::chrono::milliseconds(reconnect_max_ms);
  config.systemd_notify = true;  // no-op without NOTIFY_SOCKET

  int code = EXIT_SUCCESS;
  try {
    // Created before the handlers are installed and never destroyed: on
    // SIGTERM the daemon exits once its cells are handed back, without waiting
    // for solves in progress (their results would be discarded anyway).
    trajlut::daemon::mask_stop_signals(true);
    auto* worker = new trajlut::worker::Worker(config);
    g_worker = worker;
    std::signal(SIGTERM, on_signal);
    std::signal(SIGINT, on_signal);
    trajlut::daemon::mask_stop_signals(false);
    while (!worker->handed_back()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    code = worker->failed() ? EXIT_FAILURE : EXIT_SUCCESS;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    code = EXIT_FAILURE;
  }
  spdlog::shutdown();
  std::_Exit(code);
}
