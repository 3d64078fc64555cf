// trajlut-coordinator: the farm's coordinator daemon (systemd unit in deploy/).
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <pthread.h>

#include <csignal>
#include <cstdlib>

#include "trajlut/coordinator/coordinator.h"
#include "trajlut/daemon/stop_signals.h"
#include "trajlut/proto/curve_keys.h"

namespace {

trajlut::coordinator::Coordinator* g_coordinator = nullptr;

extern "C" void on_signal(int) {
  if (g_coordinator) g_coordinator->request_stop();
}

}  // namespace

int main(int argc, char** argv) {
  trajlut::coordinator::CoordinatorConfig config;
  CLI::App app{"trajlut-coordinator: hands out table cells to trajlut-worker daemons and stores "
               "their results in SQLite (protocol: proto/PROTOCOL.md)"};
  int heartbeat_ms = static_cast<int>(config.heartbeat_interval.count());
  std::string keypair_prefix;
  std::string log_level = "info";
  app.add_option("--endpoint", config.endpoint,
                 "ZeroMQ endpoint to bind; non-loopback addresses require CURVE")
      ->capture_default_str();
  app.add_option("--db", config.db_path, "SQLite table file (created if missing)");
  app.add_option("--heartbeat-ms", heartbeat_ms, "heartbeat interval [ms]")
      ->capture_default_str()->check(CLI::Range(1, 600000));
  app.add_option("--liveness", config.liveness,
                 "heartbeats a worker may miss before it is declared dead")
      ->capture_default_str()->check(CLI::Range(1, 1000));
  app.add_option("--max-worker-losses", config.max_worker_losses,
                 "worker losses after which a cell is marked failed")
      ->capture_default_str()->check(CLI::Range(1, 1000));
  app.add_option("--unproven-loss-budget", config.unproven_loss_budget,
                 "losses of workers lost before their first result that still count against cells")
      ->capture_default_str()->check(CLI::Range(0, 1000000));
  app.add_option("--max-seeds", config.max_seeds, "seeds sent with a cell (converged axis neighbours and extrapolations from two along an axis)")
      ->capture_default_str()->check(CLI::Range(0, 64));
  bool no_extrapolated_seeds = false;
  app.add_flag("--no-extrapolated-seeds", no_extrapolated_seeds,
               "seeds are the converged neighbours only (for A/B measurements of the extrapolation)");
  app.add_option("--max-message-bytes", config.max_message_bytes,
                 "largest accepted message; larger ones are rejected and counted")
      ->capture_default_str();
  app.add_option("--curve-secret-key", config.curve_secret_key_file,
                 "CURVE secret key file of this coordinator (Z85)");
  app.add_option("--curve-allow", config.curve_allow_list_file,
                 "file of allowed worker/client CURVE public keys, one Z85 key per line");
  app.add_flag("--force-curve", config.force_curve, "require CURVE even on loopback");
  app.add_option("--generate-keypair", keypair_prefix,
                 "write a new CURVE key pair to PREFIX.key (secret) and PREFIX.pub, then exit");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  spdlog::set_level(spdlog::level::from_str(log_level));

  try {
    if (!keypair_prefix.empty()) {
      trajlut::proto::write_curve_keypair(trajlut::proto::generate_curve_keypair(), keypair_prefix);
      spdlog::info("wrote {}.key and {}.pub", keypair_prefix, keypair_prefix);
      return EXIT_SUCCESS;
    }
    if (config.db_path.empty()) {
      spdlog::error("--db is required");
      return 2;
    }
    config.heartbeat_interval = std::chrono::milliseconds(heartbeat_ms);
    config.extrapolated_seeds = !no_extrapolated_seeds;
    config.systemd_notify = true;  // no-op without NOTIFY_SOCKET
    trajlut::daemon::mask_stop_signals(true);
    trajlut::coordinator::Coordinator coordinator(config);
    g_coordinator = &coordinator;
    std::signal(SIGTERM, on_signal);
    std::signal(SIGINT, on_signal);
    trajlut::daemon::mask_stop_signals(false);
    // Tests and scripts read the resolved endpoint from this line on stdout.
    std::printf("endpoint %s\n", coordinator.endpoint().c_str());
    std::fflush(stdout);
    coordinator.wait();
    g_coordinator = nullptr;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return EXIT_FAILURE;
  }
  return EXIT_SUCCESS;
}
