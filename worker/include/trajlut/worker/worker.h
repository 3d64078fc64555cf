#pragma once
// The worker as a library: what `trajlut-worker` runs as a daemon and what
// `trajlut run` starts in-process (one per GPU, or CPU workers).
//
// Threads: one I/O thread owns the DEALER socket (READY, credits, heartbeats
// — also while every solver is busy on a long cell — reconnects with backoff);
// N solver threads each own a planner::CellSolver per job.
#include <chrono>
#include <cstddef>
#include <memory>
#include <string>

namespace trajlut::worker {

struct WorkerConfig {
  std::string endpoint = "tcp://127.0.0.1:5555";
  int threads = 1;          // solver threads = credits this worker offers
  bool force_cpu = false;   // CPU collision backend even when CUDA is available
  // CUDA device index of this worker (one worker per GPU): every solver thread
  // makes it its current device before creating its evaluator.  -1: device 0
  // when a GPU is usable, else the CPU backend (logged as such).  >= 0: that
  // GPU or a construction error (never a silent CPU fallback); not with
  // force_cpu.
  int gpu = -1;
  std::string name;         // "" -> hostname:pid
  // Starts of a cell that comes with seeds (planner::SolverConfig::max_seeded_starts);
  // -1: the scenario's starts, as a cell without seeds.
  int max_seeded_starts = -1;

  std::chrono::milliseconds heartbeat_interval{1000};
  int liveness = 3;  // coordinator silent for liveness x interval: reconnect
  std::chrono::milliseconds reconnect_initial{1000};
  std::chrono::milliseconds reconnect_max{32000};  // backoff doubles up to this

  // CURVE: the coordinator's public key file and this worker's secret key file.
  std::string curve_server_key_file;
  std::string curve_secret_key_file;

  std::size_t max_message_bytes = 16u << 20;

  // LOAD BENCHMARK ONLY (bench/farm): instead of solving, sleep this many ms
  // and return a failed result with reason "bench fake solver".  0 = off.
  // Never used by tests.
  int bench_fake_solver_ms = 0;

  bool systemd_notify = false;  // READY=1 / WATCHDOG=1 when NOTIFY_SOCKET is set
};

// Fault-injection hook for tests/farm (documented in proto/PROTOCOL.md):
// when the environment variable TRAJLUT_TEST_CRASH_ON_CELL=<cell id> is set,
// a worker that is handed that cell (any job) kills itself with SIGKILL before
// solving it.  Read once at Worker construction.
inline constexpr const char* kTestCrashOnCellEnv = "TRAJLUT_TEST_CRASH_ON_CELL";

class Worker {
 public:
  // Starts the I/O and solver threads; connects in the background.  Throws
  // std::runtime_error for a bad config (e.g. unreadable key files).
  explicit Worker(const WorkerConfig& config);
  // request_stop() then joins every thread (waits for solves in progress to end).
  ~Worker();
  Worker(const Worker&) = delete;
  Worker& operator=(const Worker&) = delete;

  // Stop taking cells; hand the ones in flight back to the coordinator
  // (DISCONNECT with their ids).  Thread- and async-signal-safe, returns at once.
  void request_stop();
  // True once the DISCONNECT has been sent (or no coordinator was reachable)
  // after request_stop(); the daemon may then exit without waiting for solves.
  bool handed_back() const;
  // Blocks until every thread has ended.
  void wait();
  // True when the worker gave up (protocol version refused, fatal socket
  // error); the reason was logged.
  bool failed() const;

  std::string backend() const;   // "cuda" or "cpu"
  std::string gpu_name() const;  // "" on the CPU backend

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace trajlut::worker
