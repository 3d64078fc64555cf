#pragma once
// The coordinator as a library: what `trajlut-coordinator` runs as a daemon and
// what `trajlut run` starts in-process.  Protocol: proto/PROTOCOL.md.
//
// One event-loop thread owns the ROUTER socket and is the only thread that
// touches the SQLite file (the store's single writer); a second thread answers
// ZAP (CURVE allow-list) requests when CURVE is on.
#include <chrono>
#include <cstddef>
#include <memory>
#include <string>

namespace trajlut::coordinator {

struct CoordinatorConfig {
  // Any ZeroMQ endpoint; "tcp://127.0.0.1:*" picks a free port (read it back
  // with Coordinator::endpoint()).  Non-loopback tcp endpoints require CURVE.
  std::string endpoint = "tcp://127.0.0.1:5555";
  std::string db_path;  // SQLite file, created if missing (required)

  std::chrono::milliseconds heartbeat_interval{1000};
  int liveness = 3;           // a worker silent for liveness x interval is dead
  int max_worker_losses = 3;  // a cell whose worker died this often is marked failed
  // Losses of workers that never delivered a result (a crash on their first cell, or a
  // silent peer) charged to their cells, in this coordinator's lifetime; beyond it such a
  // worker's cells go back to pending uncharged, so a flood of dead peers fails no cell.
  int unproven_loss_budget = 16;
  // Seeds sent with a cell: converged axis neighbours and extrapolations along
  // an axis from two of them (coordinator/src/seed_policy.h).  12 holds all of
  // them for a 6-axis grid swept from the corner (6 neighbours before a cell,
  // 6 extrapolations); the worker ranks them by one evaluation each.
  int max_seeds = 12;
  // false: neighbours only, no extrapolated seeds (for A/B measurements).
  bool extrapolated_seeds = true;
  std::size_t max_message_bytes = 16u << 20;

  // CURVE: secret key file of the coordinator and the allow-list of worker /
  // client public keys (formats: trajlut/proto/curve_keys.h).  Both or neither.
  std::string curve_secret_key_file;
  std::string curve_allow_list_file;
  // Require CURVE even on loopback (tests; paranoid single-host setups).
  bool force_curve = false;

  // Send READY=1 / WATCHDOG=1 to systemd when NOTIFY_SOCKET is set.
  bool systemd_notify = false;
};

class Coordinator {
 public:
  // Validates the config, opens (and if needed creates or migrates) the store,
  // returns leased cells of a previous run to pending, binds, and starts the
  // event loop.  Throws std::runtime_error with a clear message: unopenable or
  // foreign database, newer schema, bind failure, non-loopback without CURVE; an SQLite
  // error while loading the jobs is a store::SqliteError naming the file.
  explicit Coordinator(const CoordinatorConfig& config);
  // Stops the loop (if still running) and closes everything.
  ~Coordinator();
  Coordinator(const Coordinator&) = delete;
  Coordinator& operator=(const Coordinator&) = delete;

  // The bound endpoint with the port resolved, e.g. "tcp://127.0.0.1:40123".
  const std::string& endpoint() const;
  // The CURVE public key (Z85) clients must use as server key; "" without CURVE.
  const std::string& curve_public_key() const;

  // Asks the loop to stop (thread- and async-signal-safe) and returns.
  void request_stop();
  // Blocks until the loop has stopped; rethrows if the loop died of an error.  An SQLite
  // error (full disk, corrupt page, read-only file) is rethrown as a store::SqliteError
  // whose message names the database file.
  void wait();
  // True once the loop has ended (stopped, or died of an error: wait() then rethrows it).
  bool stopped() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// True for endpoints that only the local host can reach: tcp on 127.0.0.0/8,
// ::1 or "localhost", and ipc:// / inproc://.
bool is_loopback_endpoint(const std::string& endpoint);

}  // namespace trajlut::coordinator
