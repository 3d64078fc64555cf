#pragma once
// Test harness for tests/farm: the real daemons as child processes on
// tcp://127.0.0.1 (coordinator port chosen by the OS and read back), a real
// SQLite file per test, and the real control client.
#include <sys/types.h>

#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "trajlut/coordinator/client.h"
#include "trajlut/store/sqlite.h"

namespace trajlut::farm_test {

// A child process (posix_spawn), stdout+stderr to a log file.  Killed with
// SIGKILL on destruction if still running.
class Process {
 public:
  Process(const std::string& exe, const std::vector<std::string>& args, const std::string& log_path,
          const std::map<std::string, std::string>& extra_env = {});
  ~Process();
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  pid_t pid() const { return pid_; }
  void signal(int sig) const;
  // Non-blocking: true (and the exit status) once the child has ended.
  bool exited(int* status = nullptr);
  // Waits up to `timeout`; returns the wait status or -1 on timeout.
  int wait_for(std::chrono::milliseconds timeout);
  const std::string& log_path() const { return log_path_; }
  std::string log() const;

 private:
  pid_t pid_ = -1;
  bool reaped_ = false;
  int status_ = 0;
  std::string log_path_;
};

// Polls `done` every 20 ms until it is true or `timeout` passes; returns `done()`'s last value.
bool wait_until(const std::function<bool()>& done, std::chrono::milliseconds timeout);

// A fresh directory under $TMPDIR, removed at destruction unless the test
// failed or TRAJLUT_FARM_KEEP is set.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  const std::string& path() const { return path_; }
  std::string file(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

// Farm timing used by every test: 250 ms x 4 = a worker is declared dead 1 s
// after its last message.  Short for fast tests, yet 4 missed heartbeats, so a
// worker starved of CPU for a moment on a loaded 2-core machine is not taken
// for dead (which would add losses the tests count exactly).
inline constexpr int kHeartbeatMs = 250;
inline constexpr int kLiveness = 4;

struct Farm {
  explicit Farm(const TempDir& dir) : dir(dir) {}
  const TempDir& dir;
  std::string db;
  std::string endpoint;
  std::unique_ptr<Process> coordinator;
  std::vector<std::unique_ptr<Process>> workers;
  int coordinator_starts = 0;

  // Starts trajlut-coordinator (db in dir unless set; port "*" unless `port` given).
  void start_coordinator(const std::vector<std::string>& extra_args = {}, int port = 0);
  Process& start_worker(const std::string& name, const std::vector<std::string>& extra_args = {},
                        const std::map<std::string, std::string>& env = {});
  coordinator::ControlClient client(const coordinator::ClientConfig& extra = {}) const;
  proto::StatusReply status(std::uint64_t job = 0) const;
};

// The small real job every test runs: examples/catch.yaml on a 2 x 2 x 2 grid
// (first three axes, any further axes at one point) = 8 cells, a single-pass table.
proto::JobSpec small_catch_job(int points_first_axis = 2);

// Read-only SQLite access (what sqlite3 or Python would do).
class Db {
 public:
  explicit Db(const std::string& path);
  std::int64_t scalar(const std::string& sql) const;
  std::string text(const std::string& sql) const;
  std::vector<std::vector<std::string>> rows(const std::string& sql) const;

 private:
  store::Database db_;
};

std::string coordinator_bin();
std::string worker_bin();
std::string cli_bin();
std::string source_dir();

}  // namespace trajlut::farm_test
