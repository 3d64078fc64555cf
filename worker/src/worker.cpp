#include "trajlut/worker/worker.h"

#include <fcntl.h>
#include <spdlog/spdlog.h>
#include <systemd/sd-daemon.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <condition_variable>
#include <csignal>
#include <cstdlib>
#include <deque>
#include <exception>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <thread>
#include <zmq.hpp>

#include "trajlut/common/scenario.h"
#include "trajlut/daemon/poll.h"
#include "trajlut/gpu_collision/batch.h"
#include "trajlut/planner/cell_solver.h"
#include "trajlut/proto/convert.h"
#include "trajlut/proto/curve_keys.h"
#include "trajlut/proto/wire.h"

namespace trajlut::worker {

namespace {

using Clock = std::chrono::steady_clock;

struct Task {
  std::uint64_t job_id = 0;
  std::uint64_t cell_id = 0;
  std::uint32_t attempt = 0;
  std::vector<double> params;
  std::vector<trajlut::Seed> seeds;
  planner::StartPolicy starts = planner::StartPolicy::kConfigured;
  std::shared_ptr<const trajlut::Scenario> scenario;
};

planner::StartPolicy start_policy(proto::StartPolicy p) {
  switch (p) {
    case proto::START_ALL: return planner::StartPolicy::kAll;
    case proto::START_SEEDS_ONLY: return planner::StartPolicy::kSeedsOnly;
    default: return planner::StartPolicy::kConfigured;
  }
}

struct Done {
  std::uint64_t job_id = 0;
  std::uint64_t cell_id = 0;
  std::uint32_t attempt = 0;
  trajlut::CellResult result;
};

std::string hostname() {
  std::array<char, 256> buf{};
  if (gethostname(buf.data(), buf.size() - 1) != 0) return "unknown-host";
  return buf.data();
}

// The name of CUDA device `device`, queried on a thread of its own: the
// current device is per thread, and the constructing thread (e.g. `trajlut
// run`'s main thread, which makes one worker per GPU) keeps its own.
std::string cuda_device_name(int device) {
  std::string name;
  std::exception_ptr error;
  std::thread([&] {
    try {
      collision::set_cuda_device(device);
      name = collision::cuda_device_name();
    } catch (...) {
      error = std::current_exception();
    }
  }).join();
  if (error) std::rethrow_exception(error);
  return name;
}

std::optional<std::uint64_t> crash_cell_from_env() {
  const char* v = std::getenv(kTestCrashOnCellEnv);
  if (!v || !*v) return std::nullopt;
  char* end = nullptr;
  const unsigned long long id = std::strtoull(v, &end, 10);
  if (*end != '\0') {
    throw std::runtime_error(std::string(kTestCrashOnCellEnv) + "=" + v + ": not a cell id");
  }
  spdlog::warn("fault injection: this worker kills itself when handed cell {} ({})", id,
               kTestCrashOnCellEnv);
  return id;
}

}  // namespace

struct Worker::Impl {
  WorkerConfig config;
  std::string name;
  collision::Backend backend = collision::Backend::kCpu;
  int device = -1;  // CUDA device of every solver thread (kCuda only)
  std::string gpu;
  std::optional<std::uint64_t> crash_on_cell;
  std::string curve_server_key, curve_secret_key;

  zmq::context_t ctx{1};
  std::array<int, 2> wake_pipe{-1, -1};  // solver threads and request_stop() -> I/O thread
  std::atomic<bool> stop{false};
  std::atomic<bool> handed_back{false};
  std::atomic<bool> fatal{false};

  // Tasks for the solver threads, and what they finished.
  std::mutex mutex;
  std::condition_variable task_cv;
  std::deque<Task> tasks;
  std::deque<Done> done;

  std::thread io_thread;
  std::vector<std::thread> solver_threads;

  explicit Impl(const WorkerConfig& c) : config(c) {
    if (config.threads < 1) throw std::runtime_error("worker: --threads must be >= 1");
    if (config.heartbeat_interval.count() <= 0 || config.liveness < 1) {
      throw std::runtime_error("worker: heartbeat interval must be > 0 and liveness >= 1");
    }
    if (config.curve_server_key_file.empty() != config.curve_secret_key_file.empty()) {
      throw std::runtime_error(
          "worker: CURVE needs both --curve-server-key (the coordinator's public key) and "
          "--curve-secret-key (this worker's secret key)");
    }
    if (!config.curve_server_key_file.empty()) {
      curve_server_key = proto::read_curve_key_file(config.curve_server_key_file);
      curve_secret_key = proto::read_curve_key_file(config.curve_secret_key_file);
    }
    name = config.name.empty() ? hostname() + ":" + std::to_string(getpid()) : config.name;
    if (config.gpu >= 0 && config.force_cpu) {
      throw std::runtime_error("worker: --gpu " + std::to_string(config.gpu) +
                               " and --cpu contradict each other (choose one backend)");
    }
    if (config.gpu >= 0) {
      // An explicit device is that device or an error: set_cuda_device names
      // the device count (0 on a machine or build without CUDA).
      device = config.gpu;
      backend = collision::Backend::kCuda;
      gpu = cuda_device_name(device);
    } else if (!config.force_cpu) {
      if (collision::cuda_available()) {
        device = 0;
        backend = collision::Backend::kCuda;
        gpu = cuda_device_name(device);
      } else {
        spdlog::warn("worker: no usable CUDA device ({} found): CPU collision backend",
                     collision::cuda_device_count());
      }
    }
    crash_on_cell = crash_cell_from_env();
    if (pipe2(wake_pipe.data(), O_NONBLOCK | O_CLOEXEC) != 0) {
      throw std::runtime_error("worker: pipe2 failed");
    }
  }

  ~Impl() {
    close(wake_pipe[0]);
    close(wake_pipe[1]);
  }

  void wake() {
    const char byte = 1;
    [[maybe_unused]] const ssize_t n = write(wake_pipe[1], &byte, 1);
  }

  void drain_pipe() {
    std::array<char, 64> buf{};
    while (read(wake_pipe[0], buf.data(), buf.size()) > 0) {
    }
  }

  // ---- solver threads ---------------------------------------------------------

  void solver_loop(int index) {
    std::uint64_t solver_job = 0;
    std::unique_ptr<planner::CellSolver> solver;
    if (backend == collision::Backend::kCuda) {
      try {
        collision::set_cuda_device(device);
      } catch (const std::exception& e) {
        // The constructor already used this device on another thread: only a
        // broken driver gets here; the worker stops (no silent CPU fallback).
        fatal_error(std::string("solver thread: ") + e.what());
        wake();
        return;
      }
    }
    while (true) {
      Task task;
      {
        std::unique_lock<std::mutex> lock(mutex);
        task_cv.wait(lock, [this] { return stop.load() || !tasks.empty(); });
        if (stop.load()) return;  // cells not started are handed back by the I/O thread
        task = std::move(tasks.front());
        tasks.pop_front();
      }
      Done d{task.job_id, task.cell_id, task.attempt, {}};
      const auto t0 = Clock::now();
      try {
        if (config.bench_fake_solver_ms > 0) {
          // LOAD BENCHMARK ONLY: no planner, a fixed sleep (WorkerConfig).
          std::this_thread::sleep_for(std::chrono::milliseconds(config.bench_fake_solver_ms));
          d.result.status = CellStatus::kFailed;
          d.result.reason = "bench fake solver";
        } else {
          if (!solver || solver_job != task.job_id) {
            planner::SolverConfig sc;
            sc.backend = backend;
            sc.max_seeded_starts = config.max_seeded_starts;
            solver.reset();
            solver = std::make_unique<planner::CellSolver>(task.scenario, sc);
            solver_job = task.job_id;
          }
          d.result = solver->solve(task.params, task.seeds, task.starts);
        }
      } catch (const std::exception& e) {
        // Not a crash: a result the table records (status failed, with the reason).
        solver.reset();
        d.result = trajlut::CellResult{};
        d.result.status = CellStatus::kFailed;
        d.result.reason = std::string("worker: ") + e.what();
        d.result.time.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
      }
      spdlog::debug("solver {}: job {} cell {} -> {} ({:.3f} s)", index, d.job_id, d.cell_id,
                    static_cast<int>(d.result.status), d.result.time.wall_s);
      {
        std::lock_guard<std::mutex> lock(mutex);
        done.push_back(std::move(d));
      }
      wake();
    }
  }

  // ---- I/O thread -------------------------------------------------------------

  struct Session {
    zmq::socket_t socket;
    Clock::time_point last_received;
    Clock::time_point next_heartbeat;
  };

  // Cells handed to us and not yet reported, keyed by (job, cell).
  std::map<std::pair<std::uint64_t, std::uint64_t>, std::uint32_t> in_flight;
  std::map<std::uint64_t, std::shared_ptr<const trajlut::Scenario>> scenarios;
  std::map<std::uint64_t, std::vector<proto::Cell>> waiting_for_scenario;

  void send(Session& s, proto::Envelope& env) {
    const std::string bytes = proto::encode(env);
    // DEALER queues while disconnected; dontwait so a full queue never blocks
    // heartbeats (a dropped message is recovered by the lease protocol).
    if (!s.socket.send(zmq::buffer(bytes), zmq::send_flags::dontwait)) {
      spdlog::warn("send queue full: message dropped");
    }
  }

  Session connect() {
    Session s{zmq::socket_t(ctx, zmq::socket_type::dealer), Clock::now(), Clock::now()};
    s.socket.set(zmq::sockopt::linger, 1000);  // DISCONNECT gets out on close
    s.socket.set(zmq::sockopt::maxmsgsize,
                 static_cast<std::int64_t>(config.max_message_bytes) * 4);
    if (!curve_server_key.empty()) {
      s.socket.set(zmq::sockopt::curve_serverkey, curve_server_key);
      s.socket.set(zmq::sockopt::curve_secretkey, curve_secret_key);
      s.socket.set(zmq::sockopt::curve_publickey, proto::curve_public_from_secret(curve_secret_key));
    }
    if (config.endpoint.find("tcp://[") == 0) s.socket.set(zmq::sockopt::ipv6, true);
    s.socket.connect(config.endpoint);
    send_ready(s);
    return s;
  }

  void send_ready(Session& s) {
    proto::Envelope env;
    proto::Ready* r = env.mutable_ready();
    r->set_worker_name(name);
    r->set_hostname(hostname());
    r->set_pid(getpid());
    r->set_gpu_name(gpu);
    r->set_backend(backend == collision::Backend::kCuda ? "cuda" : "cpu");
    r->set_solver_slots(config.threads);
    r->set_planner_version(kPlannerVersion);
    send(s, env);
    const int free_slots = config.threads - static_cast<int>(in_flight.size());
    if (free_slots > 0) send_request(s, free_slots);
  }

  void send_request(Session& s, int credits) {
    proto::Envelope env;
    env.mutable_request()->set_credits(credits);
    send(s, env);
  }

  void io_loop() {
    std::chrono::milliseconds backoff = config.reconnect_initial;
    const auto lifetime = config.heartbeat_interval * config.liveness;
    Session s = connect();
    if (config.systemd_notify) sd_notify(0, "READY=1");
    std::uint64_t watchdog_usec = 0;
    const bool watchdog = config.systemd_notify && sd_watchdog_enabled(0, &watchdog_usec) > 0;
    Clock::time_point next_watchdog = Clock::now();
    Clock::time_point previous_pass = Clock::now();
    while (!fatal.load()) {
      std::array<zmq::pollitem_t, 2> items{zmq::pollitem_t{s.socket.handle(), 0, ZMQ_POLLIN, 0},
                                           zmq::pollitem_t{nullptr, wake_pipe[0], ZMQ_POLLIN, 0}};
      const auto until = std::max(s.next_heartbeat - Clock::now(), Clock::duration::zero());
      // Never infinite: at most one heartbeat interval.
      daemon::poll_eintr_safe(items.data(), items.size(),
                std::chrono::duration_cast<std::chrono::milliseconds>(until) +
                    std::chrono::milliseconds(1));
      if (items[1].revents & ZMQ_POLLIN) drain_pipe();
      // Checked before results go out: from a stop request on, cells in flight
      // are handed back, not reported.
      if (stop.load()) {
        hand_back(s);
        return;
      }
      // The backoff starts afresh once a session hears from the coordinator.
      if (items[0].revents & ZMQ_POLLIN && receive_all(s)) backoff = config.reconnect_initial;
      send_results(s);
      const Clock::time_point now = Clock::now();
      if (now >= s.next_heartbeat) {
        proto::Envelope hb;
        hb.mutable_heartbeat();
        send(s, hb);
        s.next_heartbeat = now + config.heartbeat_interval;
      }
      if (watchdog && now >= next_watchdog) {
        sd_notify(0, "WATCHDOG=1");
        next_watchdog = now + std::chrono::microseconds(watchdog_usec / 2);
      }
      // Silence counts only while this loop runs: a pass far longer than the poll's
      // bound (one interval) means the process was stopped (SIGSTOP, a suspended
      // Slurm job, which Slurm resumes right before its SIGTERM), and what the
      // coordinator sent meanwhile may not have passed ZeroMQ's I/O thread yet.
      if (now - previous_pass > 2 * config.heartbeat_interval) {
        s.last_received = std::min(now, s.last_received + (now - previous_pass));
      }
      previous_pass = now;
      // Messages may be waiting that this pass did not read (e.g. the process
      // was stopped between the poll and here): silence only if there are none.
      if (now - s.last_received > lifetime && !receive_all(s)) {
        spdlog::warn("coordinator at {} silent for {} ms: reconnecting in {} ms", config.endpoint,
                     std::chrono::duration_cast<std::chrono::milliseconds>(lifetime).count(),
                     backoff.count());
        s.socket.set(zmq::sockopt::linger, 0);
        s.socket.close();
        if (!sleep_interruptibly(backoff)) {
          hand_back(s);  // on a fresh socket: the coordinator may be back
          return;
        }
        backoff = std::min(backoff * 2, config.reconnect_max);
        s = connect();
      }
    }
  }

  // Handles every message waiting on the socket; true if there was any.
  bool receive_all(Session& s) {
    bool any = false;
    zmq::message_t msg;
    while (!fatal.load() && s.socket.recv(msg, zmq::recv_flags::dontwait)) {
      any = true;
      s.last_received = Clock::now();
      handle(s, msg);
    }
    return any;
  }

  // Sleeps, unless request_stop() comes first; returns false then.
  bool sleep_interruptibly(std::chrono::milliseconds d) {
    const Clock::time_point end = Clock::now() + d;
    while (!stop.load() && Clock::now() < end) {
      zmq::pollitem_t item{nullptr, wake_pipe[0], ZMQ_POLLIN, 0};
      daemon::poll_eintr_safe(&item, 1, std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now()) +
                              std::chrono::milliseconds(1));
      drain_pipe();  // results finished meanwhile wait in `done` for the next session
    }
    return !stop.load();
  }

  void hand_back(Session& s) {
    if (!s.socket) s = connect_for_goodbye();
    proto::Envelope env;
    proto::Disconnect* msg = env.mutable_disconnect();
    msg->set_reason("worker stopping");
    for (const auto& [key, attempt] : in_flight) {
      proto::CellRef* ref = msg->add_handed_back();
      ref->set_job_id(key.first);
      ref->set_cell_id(key.second);
      ref->set_attempt(attempt);
    }
    send(s, env);
    spdlog::info("stopping: handed back {} cells", in_flight.size());
    s.socket.close();
    // Terminating the context blocks until the DISCONNECT is on the wire (or
    // the 1 s linger has passed): the daemon exits right after handed_back.
    ctx.close();
    handed_back.store(true);
  }

  Session connect_for_goodbye() {
    Session s{zmq::socket_t(ctx, zmq::socket_type::dealer), Clock::now(), Clock::now()};
    s.socket.set(zmq::sockopt::linger, 1000);
    if (!curve_server_key.empty()) {
      s.socket.set(zmq::sockopt::curve_serverkey, curve_server_key);
      s.socket.set(zmq::sockopt::curve_secretkey, curve_secret_key);
      s.socket.set(zmq::sockopt::curve_publickey, proto::curve_public_from_secret(curve_secret_key));
    }
    s.socket.connect(config.endpoint);
    return s;
  }

  void send_results(Session& s) {
    std::deque<Done> finished;
    {
      std::lock_guard<std::mutex> lock(mutex);
      finished.swap(done);
    }
    for (Done& d : finished) {
      in_flight.erase({d.job_id, d.cell_id});
      proto::Envelope env;
      proto::Result* r = env.mutable_result();
      r->set_job_id(d.job_id);
      r->set_cell_id(d.cell_id);
      r->set_attempt(d.attempt);
      proto::to_proto(d.result, r->mutable_result());
      // Sent even after a reconnect: the coordinator decides whether the lease
      // is still live (and counts it as late if not).
      send(s, env);
      if (!stop.load()) send_request(s, 1);
    }
  }

  void handle(Session& s, const zmq::message_t& msg) {
    proto::Decoded d = proto::decode(msg.data(), msg.size(), config.max_message_bytes);
    if (d.status != proto::DecodeStatus::kOk) {
      spdlog::warn("ignoring bad message from coordinator: {}", d.reason);
      if (d.status == proto::DecodeStatus::kVersionMismatch) fatal_error(d.reason);
      return;
    }
    proto::Envelope& env = d.envelope;
    switch (env.body_case()) {
      case proto::Envelope::kHeartbeat: break;
      case proto::Envelope::kCell: on_cell(s, env.cell()); break;
      case proto::Envelope::kJobScenario: on_job_scenario(s, env.job_scenario()); break;
      case proto::Envelope::kResultAck:
        if (!env.result_ack().stored()) {
          spdlog::info("coordinator discarded our result for job {} cell {}: {}",
                       env.result_ack().job_id(), env.result_ack().cell_id(),
                       env.result_ack().reason());
        }
        break;
      case proto::Envelope::kError: on_error(s, env.error()); break;
      default: spdlog::warn("ignoring unexpected message {} from coordinator", static_cast<int>(env.body_case()));
    }
  }

  void fatal_error(const std::string& reason) {
    spdlog::critical("worker cannot continue: {}", reason);
    fatal.store(true);
  }

  void on_error(Session& s, const proto::Error& e) {
    switch (e.code()) {
      case proto::ERROR_UNKNOWN_WORKER:
        spdlog::info("coordinator does not know us ({}): registering again", e.reason());
        send_ready(s);
        break;
      case proto::ERROR_VERSION_MISMATCH: fatal_error(e.reason()); break;  // names the versions (protocol or planner)
      default:
        spdlog::warn("coordinator error {}: {}", proto::ErrorCode_Name(e.code()), e.reason());
    }
  }

  void on_cell(Session& s, const proto::Cell& cell) {
    if (crash_on_cell && cell.cell_id() == *crash_on_cell) {
      spdlog::critical("fault injection ({}): killing this worker on cell {}", kTestCrashOnCellEnv,
                       cell.cell_id());
      std::raise(SIGKILL);
    }
    in_flight[{cell.job_id(), cell.cell_id()}] = cell.attempt();
    if (cell.has_scenario()) cache_scenario(cell.job_id(), cell.scenario());
    if (config.bench_fake_solver_ms == 0 && scenarios.count(cell.job_id()) == 0) {
      const bool first = waiting_for_scenario[cell.job_id()].empty();
      waiting_for_scenario[cell.job_id()].push_back(cell);
      if (first) {
        proto::Envelope env;
        env.mutable_scenario_request()->set_job_id(cell.job_id());
        send(s, env);
      }
      return;
    }
    enqueue(cell);
  }

  void on_job_scenario(Session&, const proto::JobScenario& js) {
    cache_scenario(js.job_id(), js.scenario());
    auto it = waiting_for_scenario.find(js.job_id());
    if (it == waiting_for_scenario.end()) return;
    std::vector<proto::Cell> cells = std::move(it->second);
    waiting_for_scenario.erase(it);
    for (const proto::Cell& c : cells) enqueue(c);
  }

  void cache_scenario(std::uint64_t job_id, const proto::ScenarioSource& src) {
    if (scenarios.count(job_id) != 0) return;
    try {
      scenarios[job_id] =
          std::make_shared<const trajlut::Scenario>(trajlut::parse_scenario(proto::from_proto(src)));
      spdlog::info("job {}: scenario '{}' loaded", job_id, src.name());
    } catch (const std::exception& e) {
      // The coordinator parsed it successfully, so this is a version skew; the
      // cells get failed results naming the reason (solve() with no scenario).
      spdlog::error("job {}: cannot parse scenario: {}", job_id, e.what());
      scenarios[job_id] = nullptr;
      scenario_errors[job_id] = e.what();
    }
  }
  std::map<std::uint64_t, std::string> scenario_errors;

  void enqueue(const proto::Cell& cell) {
    Task t;
    t.job_id = cell.job_id();
    t.cell_id = cell.cell_id();
    t.attempt = cell.attempt();
    t.params.assign(cell.params().begin(), cell.params().end());
    for (const proto::Seed& seed : cell.seeds()) t.seeds.push_back(proto::from_proto(seed));
    t.starts = start_policy(cell.starts());
    const auto sc = scenarios.find(cell.job_id());
    if (sc != scenarios.end()) t.scenario = sc->second;
    if (config.bench_fake_solver_ms == 0 && !t.scenario) {
      Done d{t.job_id, t.cell_id, t.attempt, {}};
      d.result.status = CellStatus::kFailed;
      d.result.reason = "worker: cannot parse the job's scenario: " + scenario_errors[cell.job_id()];
      std::lock_guard<std::mutex> lock(mutex);
      done.push_back(std::move(d));
      wake();
      return;
    }
    {
      std::lock_guard<std::mutex> lock(mutex);
      tasks.push_back(std::move(t));
    }
    task_cv.notify_one();
  }
};

Worker::Worker(const WorkerConfig& config) : impl_(std::make_unique<Impl>(config)) {
  Impl& m = *impl_;
  if (m.backend == collision::Backend::kCuda) {
    spdlog::info("worker {} -> {}: {} solver threads, backend cuda on GPU {} ({})", m.name,
                 config.endpoint, config.threads, m.device, m.gpu);
  } else {
    spdlog::info("worker {} -> {}: {} solver threads, backend cpu{}", m.name, config.endpoint,
                 config.threads, config.force_cpu ? " (--cpu)" : "");
  }
  if (config.bench_fake_solver_ms > 0) {
    spdlog::warn("LOAD BENCHMARK MODE: cells are not solved, each sleeps {} ms",
                 config.bench_fake_solver_ms);
  }
  for (int i = 0; i < config.threads; ++i) m.solver_threads.emplace_back([&m, i] { m.solver_loop(i); });
  m.io_thread = std::thread([&m] {
    try {
      m.io_loop();
    } catch (const std::exception& e) {
      m.fatal_error(e.what());
    }
    // Whatever ended the I/O loop ends the solvers too.
    m.stop.store(true);
    m.task_cv.notify_all();
  });
}

Worker::~Worker() {
  request_stop();
  wait();
}

void Worker::request_stop() {
  impl_->stop.store(true);
  impl_->wake();
}

bool Worker::handed_back() const { return impl_->handed_back.load() || impl_->fatal.load(); }

void Worker::wait() {
  if (impl_->io_thread.joinable()) impl_->io_thread.join();
  impl_->task_cv.notify_all();
  for (std::thread& t : impl_->solver_threads) {
    if (t.joinable()) t.join();
  }
}

bool Worker::failed() const { return impl_->fatal.load(); }

std::string Worker::backend() const {
  return impl_->backend == collision::Backend::kCuda ? "cuda" : "cpu";
}
std::string Worker::gpu_name() const { return impl_->gpu; }

}  // namespace trajlut::worker
