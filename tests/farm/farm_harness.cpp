#include "farm_harness.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "trajlut/common/scenario.h"

extern char** environ;

namespace trajlut::farm_test {

std::string coordinator_bin() { return TRAJLUT_COORDINATOR_BIN; }
std::string worker_bin() { return TRAJLUT_WORKER_BIN; }
std::string cli_bin() { return TRAJLUT_CLI_BIN; }
std::string source_dir() { return TRAJLUT_SOURCE_DIR; }

Process::Process(const std::string& exe, const std::vector<std::string>& args,
                 const std::string& log_path, const std::map<std::string, std::string>& extra_env)
    : log_path_(log_path) {
  std::vector<std::string> argv_s{exe};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::vector<std::string> env_s;
  for (char** e = environ; *e; ++e) {
    const std::string kv = *e;
    const std::string key = kv.substr(0, kv.find('='));
    if (extra_env.count(key) == 0) env_s.push_back(kv);
  }
  for (const auto& [k, v] : extra_env) env_s.push_back(k + "=" + v);
  std::vector<char*> envp;
  for (std::string& e : env_s) envp.push_back(e.data());
  envp.push_back(nullptr);

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log_path.c_str(),
                                   O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  const int rc = posix_spawn(&pid_, exe.c_str(), &actions, nullptr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) throw std::runtime_error("posix_spawn " + exe + " failed");
}

Process::~Process() {
  if (!exited()) {
    kill(pid_, SIGKILL);
    kill(pid_, SIGCONT);  // a stopped child dies only once continued
    waitpid(pid_, &status_, 0);
  }
}

void Process::signal(int sig) const { kill(pid_, sig); }

bool Process::exited(int* status) {
  if (!reaped_) {
    const pid_t r = waitpid(pid_, &status_, WNOHANG);
    reaped_ = r == pid_;
  }
  if (reaped_ && status) *status = status_;
  return reaped_;
}

int Process::wait_for(std::chrono::milliseconds timeout) {
  int status = -1;
  wait_until([&] { return exited(&status); }, timeout);
  return exited() ? status : -1;
}

std::string Process::log() const {
  std::ifstream in(log_path_);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

bool wait_until(const std::function<bool()>& done, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return done();
}

TempDir::TempDir() {
  std::string tmpl = (std::filesystem::temp_directory_path() / "trajlut-farm-XXXXXX").string();
  if (!mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
  path_ = tmpl;
}

TempDir::~TempDir() {
  const auto* info = testing::UnitTest::GetInstance()->current_test_info();
  // Kept for inspection when the test failed, or on request (TRAJLUT_FARM_KEEP=1).
  if ((info && info->result()->Failed()) || std::getenv("TRAJLUT_FARM_KEEP")) {
    std::fprintf(stderr, "farm test files kept in %s\n", path_.c_str());
    return;
  }
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

void Farm::start_coordinator(const std::vector<std::string>& extra_args, int port) {
  if (db.empty()) db = dir.file("table.sqlite");
  const std::string bind = "tcp://127.0.0.1:" + (port > 0 ? std::to_string(port) : std::string("*"));
  std::vector<std::string> args{"--endpoint", bind, "--db", db, "--heartbeat-ms",
                                std::to_string(kHeartbeatMs), "--liveness",
                                std::to_string(kLiveness)};
  args.insert(args.end(), extra_args.begin(), extra_args.end());
  const std::string log = dir.file("coordinator-" + std::to_string(++coordinator_starts) + ".log");
  coordinator = std::make_unique<Process>(coordinator_bin(), args, log);
  // The daemon prints "endpoint tcp://127.0.0.1:PORT" once bound.
  std::string found;
  const bool ok = wait_until(
      [&] {
        std::istringstream in(coordinator->log());
        for (std::string line; std::getline(in, line);) {
          if (line.rfind("endpoint ", 0) == 0) {
            found = line.substr(9);
            return true;
          }
        }
        return coordinator->exited();
      },
      std::chrono::seconds(20));
  if (!ok || found.empty()) {
    throw std::runtime_error("coordinator did not start:\n" + coordinator->log());
  }
  endpoint = found;
}

Process& Farm::start_worker(const std::string& name, const std::vector<std::string>& extra_args,
                            const std::map<std::string, std::string>& env) {
  std::vector<std::string> args{"--endpoint", endpoint, "--name", name, "--threads", "1", "--cpu",
                                "--heartbeat-ms", std::to_string(kHeartbeatMs), "--liveness",
                                std::to_string(kLiveness), "--reconnect-initial-ms", "200",
                                "--reconnect-max-ms", "1600"};
  args.insert(args.end(), extra_args.begin(), extra_args.end());
  workers.push_back(std::make_unique<Process>(
      worker_bin(), args, dir.file("worker-" + name + "-" + std::to_string(workers.size()) + ".log"),
      env));
  return *workers.back();
}

coordinator::ControlClient Farm::client(const coordinator::ClientConfig& extra) const {
  coordinator::ClientConfig c = extra;
  c.endpoint = endpoint;
  return coordinator::ControlClient(c);
}

proto::StatusReply Farm::status(std::uint64_t job) const { return client().status(job); }

proto::JobSpec small_catch_job(int points_first_axis) {
  const std::string path = source_dir() + "/examples/catch.yaml";
  const trajlut::Scenario scenario = trajlut::load_scenario(path);
  std::vector<int> points(scenario.axes.size(), 1);
  for (std::size_t i = 0; i < points.size() && i < 3; ++i) points[i] = 2;
  if (!points.empty()) points[0] = points_first_axis;
  proto::JobSpec spec = coordinator::make_job_spec(path, points);
  // The farm's reliability tests count results and compare stored rows across
  // crashes: a single pass, whose rows are written once.  tests/farm/quality_test.cpp
  // covers the default, neighbour-consistent table.
  spec.set_table(proto::TABLE_SINGLE_PASS);
  return spec;
}

Db::Db(const std::string& path) : db_(path, SQLITE_OPEN_READONLY) {}

std::vector<std::vector<std::string>> Db::rows(const std::string& sql) const {
  store::Statement stmt(db_, sql);
  std::vector<std::vector<std::string>> out;
  while (stmt.step()) {
    std::vector<std::string> row;
    for (int c = 0; c < stmt.columns(); ++c) row.push_back(stmt.is_null(c) ? "NULL" : stmt.text(c));
    out.push_back(std::move(row));
  }
  return out;
}

std::int64_t Db::scalar(const std::string& sql) const { return std::stoll(text(sql)); }

std::string Db::text(const std::string& sql) const {
  const auto r = rows(sql);
  if (r.empty() || r[0].empty()) throw std::runtime_error("no rows: " + sql);
  return r[0][0];
}

}  // namespace trajlut::farm_test
