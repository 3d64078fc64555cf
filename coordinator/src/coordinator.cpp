#include "trajlut/coordinator/coordinator.h"

#include <fcntl.h>
#include <spdlog/spdlog.h>
#include <systemd/sd-daemon.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cstring>
#include <exception>
#include <map>
#include <optional>
#include <set>
#include <thread>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "job_grid.h"
#include "trajlut/store/store.h"
#include "trajlut/proto/convert.h"
#include "trajlut/proto/curve_keys.h"
#include "trajlut/proto/poll.h"
#include "trajlut/proto/wire.h"

namespace trajlut::coordinator {

namespace {

using Clock = std::chrono::steady_clock;
using CellKey = std::pair<std::int64_t, std::int64_t>;  // (job, cell)

double unix_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::string hex(const std::string& bytes) {
  static const char* digits = "0123456789abcdef";
  std::string out;
  for (const unsigned char c : bytes) {
    out += digits[c >> 4];
    out += digits[c & 15];
  }
  return out;
}

// The ZAP handler's inproc endpoint is fixed by RFC 27.
constexpr const char* kZapEndpoint = "inproc://zeromq.zap.01";
// Most messages handled per poll wake-up before housekeeping (expiry,
// heartbeats) and the group commit: bounds one transaction and the delay of
// the acknowledgements waiting for it.
constexpr int kMaxMessagesPerWake = 1000;
// Hard cap handed to libzmq: payloads up to 4x max_message_bytes still reach
// us and are counted as oversized; beyond that libzmq drops the connection.
constexpr std::int64_t kHardCapFactor = 4;

struct JobState {
  std::int64_t id = 0;
  std::string name, state;
  proto::ScenarioSource scenario;
  std::vector<AxisRow> axes;
  Grid grid{{}};
  std::vector<CellRow> cells;                              // index = cell id
  std::set<std::pair<std::int64_t, std::int64_t>> pending;  // (rank, cell)
  std::uint64_t n_leased = 0, n_done = 0, n_failed = 0;
  std::uint64_t n_converged = 0, n_infeasible = 0, n_solver_failed = 0;
  double created_at = 0, finished_at = 0;
  Clock::time_point loaded_at;
  std::uint64_t stored_since_load = 0;
};

struct WorkerState {
  std::string identity;
  proto::Ready ready;
  int credits = 0;
  std::set<CellKey> in_flight;
  Clock::time_point expiry;
  std::set<std::int64_t> jobs_sent;  // scenarios already shipped
  std::uint64_t results = 0;
};

struct Lease {
  std::string identity;
  int attempt = 0;
  int n_seeds = 0;
};

}  // namespace

bool is_loopback_endpoint(const std::string& endpoint) {
  if (endpoint.rfind("ipc://", 0) == 0 || endpoint.rfind("inproc://", 0) == 0) return true;
  if (endpoint.rfind("tcp://", 0) != 0) return false;
  std::string host = endpoint.substr(6);
  // tcp://[::1]:port or tcp://host:port
  if (!host.empty() && host[0] == '[') {
    const auto close = host.find(']');
    return close != std::string::npos && host.substr(1, close - 1) == "::1";
  }
  const auto colon = host.rfind(':');
  if (colon == std::string::npos) return false;
  host = host.substr(0, colon);
  if (host == "localhost") return true;
  // 127.0.0.0/8, written as a dotted quad.
  if (host.rfind("127.", 0) != 0) return false;
  int dots = 0;
  for (const char c : host) {
    if (c == '.') {
      ++dots;
    } else if (c < '0' || c > '9') {
      return false;
    }
  }
  return dots == 3;
}

struct Coordinator::Impl {
  CoordinatorConfig config;
  std::string endpoint;
  std::string curve_public;
  std::unique_ptr<Store> store;
  zmq::context_t ctx;
  zmq::socket_t router;
  std::array<int, 2> wake_pipe{-1, -1};
  std::atomic<bool> stop{false};
  std::thread loop_thread;
  std::thread zap_thread;
  std::exception_ptr loop_error;
  std::atomic<std::uint64_t> curve_refused{0};
  std::set<std::string> allowed_keys;  // binary 32-byte public keys

  std::map<std::int64_t, JobState> jobs;
  std::map<std::string, WorkerState> workers;
  std::set<std::string> hungry;  // registered workers with credits > 0 (dispatch order)
  std::set<std::pair<Clock::time_point, std::string>> by_expiry;
  std::map<CellKey, Lease> leases;
  proto::Counters counters;
  Clock::time_point started_at = Clock::now();
  Clock::time_point next_heartbeat;
  Clock::time_point next_watchdog;
  std::chrono::microseconds watchdog_period{0};
  // Group commit.  Every write of one poll iteration (results, leases, losses,
  // job states) goes into one BEGIN IMMEDIATE transaction, and every outgoing
  // message of the iteration waits in `outbox` until that transaction has
  // committed: a RESULT_ACK is never sent before its result is durable, nor a
  // CELL before its lease (and attempt number) is.  One fsync per iteration
  // instead of one per result and one per dispatch.
  std::optional<Store::Transaction> batch;
  std::vector<std::pair<std::string, std::string>> outbox;  // (identity, encoded envelope)

  explicit Impl(const CoordinatorConfig& c) : config(c) {}

  Clock::duration worker_lifetime() const { return config.heartbeat_interval * config.liveness; }

  // ---- setup ----------------------------------------------------------------

  void validate_config() {
    if (config.db_path.empty()) throw std::runtime_error("coordinator: --db is required");
    if (config.heartbeat_interval.count() <= 0 || config.liveness < 1) {
      throw std::runtime_error("coordinator: heartbeat interval must be > 0 and liveness >= 1");
    }
    if (config.max_worker_losses < 1) {
      throw std::runtime_error("coordinator: max worker losses must be >= 1");
    }
    const bool have_secret = !config.curve_secret_key_file.empty();
    const bool have_allow = !config.curve_allow_list_file.empty();
    if (have_secret != have_allow) {
      throw std::runtime_error(
          "coordinator: CURVE needs both a secret key file (--curve-secret-key) and an "
          "allow-list of public keys (--curve-allow)");
    }
    if (!have_secret && (config.force_curve || !is_loopback_endpoint(config.endpoint))) {
      throw std::runtime_error(
          "coordinator: refusing to listen on " + config.endpoint +
          " without CURVE: a non-loopback endpoint needs --curve-secret-key and --curve-allow "
          "(generate keys with trajlut-coordinator --generate-keypair PREFIX), or bind "
          "tcp://127.0.0.1:PORT");
    }
  }

  void load_jobs() {
    const int reset = store->reset_leased();
    if (reset > 0) spdlog::info("store: {} cells in flight at the last stop are pending again", reset);
    for (JobRow& row : store->load_jobs()) {
      JobState job;
      job.id = row.job_id;
      job.name = row.name;
      job.state = row.state;
      job.scenario = std::move(row.scenario);
      job.axes = row.axes;
      std::vector<int> points;
      for (const AxisRow& a : row.axes) points.push_back(a.points);
      job.grid = Grid(points);
      job.created_at = row.created_at;
      job.finished_at = row.finished_at;
      job.cells = store->load_cells(row.job_id);
      if (static_cast<std::int64_t>(job.cells.size()) != row.n_cells ||
          job.grid.n_cells() != row.n_cells) {
        throw std::runtime_error("store: job " + std::to_string(row.job_id) +
                                 " has an inconsistent cell count");
      }
      index_cells(job);
      job.loaded_at = Clock::now();
      spdlog::info("job {} '{}' ({}): {} cells, {} done, {} failed, {} pending", job.id, job.name,
                   job.state, job.cells.size(), job.n_done, job.n_failed, job.pending.size());
      jobs.emplace(job.id, std::move(job));
    }
  }

  void index_cells(JobState& job) {
    for (const CellRow& c : job.cells) {
      switch (c.state) {
        case CellState::kPending:
        case CellState::kLeased:  // none after reset_leased
          job.pending.emplace(job.grid.rank(c.cell_id), c.cell_id);
          break;
        case CellState::kDone:
          ++job.n_done;
          count_status(job, c.status);
          break;
        case CellState::kFailed: ++job.n_failed; break;
      }
    }
  }

  static void count_status(JobState& job, int status) {
    if (status == proto::CELL_CONVERGED) ++job.n_converged;
    if (status == proto::CELL_INFEASIBLE) ++job.n_infeasible;
    if (status == proto::CELL_FAILED) ++job.n_solver_failed;
  }

  void start_zap() {
    for (const std::string& z85 : proto::read_curve_allow_list(config.curve_allow_list_file)) {
      std::array<std::uint8_t, 32> key{};
      zmq_z85_decode(key.data(), z85.c_str());
      allowed_keys.emplace(reinterpret_cast<const char*>(key.data()), key.size());
    }
    // Bound before the ROUTER enables CURVE, so no handshake passes unchecked.
    auto zap = std::make_shared<zmq::socket_t>(ctx, zmq::socket_type::rep);
    zap->set(zmq::sockopt::linger, 0);
    zap->bind(kZapEndpoint);
    zap_thread = std::thread([this, zap] { zap_loop(*zap); });
  }

  void zap_loop(zmq::socket_t& zap) {
    while (!stop.load()) {
      std::vector<zmq::message_t> req;
      zmq::pollitem_t item{zap.handle(), 0, ZMQ_POLLIN, 0};
      // Bounded wait so a stop request is seen.
      proto::poll_eintr_safe(&item, 1, std::chrono::milliseconds(100));
      if (!(item.revents & ZMQ_POLLIN)) continue;
      if (!zmq::recv_multipart(zap, std::back_inserter(req))) continue;
      // RFC 27: version, request id, domain, address, routing id, mechanism, credentials...
      const std::string request_id = req.size() > 1 ? req[1].to_string() : "";
      const std::string mechanism = req.size() > 5 ? req[5].to_string() : "";
      const std::string address = req.size() > 3 ? req[3].to_string() : "?";
      bool ok = false;
      std::string text = "client key not on the allow-list";
      if (mechanism != "CURVE") {
        text = "mechanism " + mechanism + " refused: CURVE required";
      } else if (req.size() > 6 && allowed_keys.count(req[6].to_string()) != 0) {
        ok = true;
        text = "OK";
      }
      if (!ok) {
        curve_refused.fetch_add(1);
        spdlog::warn("CURVE: refused connection from {}: {}", address, text);
      }
      std::array<zmq::const_buffer, 6> reply{
          zmq::str_buffer("1.0"), zmq::buffer(request_id),
          zmq::buffer(std::string_view(ok ? "200" : "400")), zmq::buffer(text),
          zmq::str_buffer(""), zmq::str_buffer("")};
      zmq::send_multipart(zap, reply);
    }
  }

  void bind() {
    router = zmq::socket_t(ctx, zmq::socket_type::router);
    router.set(zmq::sockopt::linger, 0);
    router.set(zmq::sockopt::maxmsgsize,
               static_cast<std::int64_t>(config.max_message_bytes) * kHardCapFactor);
    if (!config.curve_secret_key_file.empty()) {
      const std::string secret = proto::read_curve_key_file(config.curve_secret_key_file);
      curve_public = proto::curve_public_from_secret(secret);
      router.set(zmq::sockopt::zap_domain, "trajlut");
      router.set(zmq::sockopt::curve_server, true);
      router.set(zmq::sockopt::curve_secretkey, secret);
    }
    if (config.endpoint.find("tcp://[") == 0) router.set(zmq::sockopt::ipv6, true);
    try {
      router.bind(config.endpoint);
    } catch (const zmq::error_t& e) {
      throw std::runtime_error("coordinator: cannot bind " + config.endpoint + ": " + e.what());
    }
    endpoint = router.get(zmq::sockopt::last_endpoint);
  }

  // ---- sending --------------------------------------------------------------

  // Queues; flush() sends after the iteration's commit.  All replies wait,
  // not only acknowledgements, so each peer sees its replies in order.
  void send_to(const std::string& identity, proto::Envelope& env) {
    outbox.emplace_back(identity, proto::encode(env));
  }

  // The iteration's transaction, opened on its first write.
  void write_batch() {
    if (!batch) batch.emplace(*store);
  }

  void commit_batch() {
    if (!batch) return;
    batch->commit();
    batch.reset();
  }

  void flush() {
    commit_batch();  // durable first, then acknowledged
    for (const auto& [identity, bytes] : outbox) {
      std::array<zmq::const_buffer, 2> parts{zmq::buffer(identity), zmq::buffer(bytes)};
      // ROUTER without ROUTER_MANDATORY drops messages to vanished peers: fine,
      // a vanished worker is found by its expiry.
      zmq::send_multipart(router, parts, zmq::send_flags::dontwait);
    }
    outbox.clear();
  }

  void send_error(const std::string& identity, proto::ErrorCode code, const std::string& reason) {
    proto::Envelope env = proto::make_error(code, reason);
    send_to(identity, env);
  }

  // ---- the loop -------------------------------------------------------------

  void run() {
    try {
      next_heartbeat = Clock::now() + config.heartbeat_interval;
      std::uint64_t usec = 0;
      if (config.systemd_notify && sd_watchdog_enabled(0, &usec) > 0) {
        // Ping at half the watchdog period (systemd's recommendation).
        watchdog_period = std::chrono::microseconds(usec / 2);
        next_watchdog = Clock::now();
      }
      if (config.systemd_notify) sd_notify(0, "READY=1");
      spdlog::info("coordinator listening on {} (db {}, heartbeat {} ms x {}{})", endpoint,
                   config.db_path, config.heartbeat_interval.count(), config.liveness,
                   curve_public.empty() ? "" : ", CURVE on");
      while (!stop.load()) {
        std::array<zmq::pollitem_t, 2> items{
            zmq::pollitem_t{router.handle(), 0, ZMQ_POLLIN, 0},
            zmq::pollitem_t{nullptr, wake_pipe[0], ZMQ_POLLIN, 0}};
        proto::poll_eintr_safe(items.data(), items.size(), poll_timeout());
        if (items[0].revents & ZMQ_POLLIN) {
          for (int i = 0; i < kMaxMessagesPerWake; ++i) {
            std::vector<zmq::message_t> frames;
            if (!zmq::recv_multipart(router, std::back_inserter(frames), zmq::recv_flags::dontwait)) {
              break;
            }
            handle(frames);
          }
        }
        const Clock::time_point now = Clock::now();
        purge_expired(now);
        if (now >= next_heartbeat) {
          send_heartbeats();
          next_heartbeat = now + config.heartbeat_interval;
        }
        if (watchdog_period.count() > 0 && now >= next_watchdog) {
          sd_notify(0, "WATCHDOG=1");
          next_watchdog = now + watchdog_period;
        }
        dispatch();
        flush();
      }
      if (config.systemd_notify) sd_notify(0, "STOPPING=1");
      spdlog::info("coordinator stopped");
    } catch (...) {
      loop_error = std::current_exception();
      try {
        std::rethrow_exception(loop_error);
      } catch (const std::exception& e) {
        spdlog::critical("coordinator loop failed: {}", e.what());
      }
    }
  }

  // Never infinite: at most one heartbeat interval, less when a worker expires
  // or a heartbeat is due sooner.
  std::chrono::milliseconds poll_timeout() const {
    const Clock::time_point now = Clock::now();
    Clock::time_point next = std::min(next_heartbeat, now + config.heartbeat_interval);
    if (!by_expiry.empty()) next = std::min(next, by_expiry.begin()->first);
    if (watchdog_period.count() > 0) next = std::min(next, next_watchdog);
    const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(next - now);
    return std::max(ms, std::chrono::milliseconds(0)) + std::chrono::milliseconds(1);
  }

  void handle(std::vector<zmq::message_t>& frames) {
    if (frames.empty()) return;
    const std::string identity = frames[0].to_string();
    if (frames.size() != 2) {
      counters.set_malformed_frames(counters.malformed_frames() + 1);
      send_error(identity, proto::ERROR_MALFORMED,
                 "expected exactly one frame per message, got " + std::to_string(frames.size() - 1));
      return;
    }
    proto::Decoded d = proto::decode(frames[1].data(), frames[1].size(), config.max_message_bytes);
    if (d.status != proto::DecodeStatus::kOk) {
      switch (d.status) {
        case proto::DecodeStatus::kOversized:
          counters.set_oversized_messages(counters.oversized_messages() + 1);
          break;
        case proto::DecodeStatus::kMalformed:
          counters.set_malformed_messages(counters.malformed_messages() + 1);
          break;
        case proto::DecodeStatus::kVersionMismatch:
          counters.set_version_mismatches(counters.version_mismatches() + 1);
          break;
        case proto::DecodeStatus::kUnknownCommand:
          counters.set_unknown_commands(counters.unknown_commands() + 1);
          break;
        case proto::DecodeStatus::kOk: break;
      }
      spdlog::warn("rejected message from {}: {}", hex(identity), d.reason);
      send_error(identity, proto::error_code_for(d.status), d.reason);
      return;
    }
    proto::Envelope& env = d.envelope;
    auto w = workers.find(identity);
    if (w != workers.end()) refresh(w->second);  // any message counts as a heartbeat
    switch (env.body_case()) {
      case proto::Envelope::kReady: on_ready(identity, env.ready()); break;
      case proto::Envelope::kRequest: on_request(identity, env.request()); break;
      case proto::Envelope::kResult: on_result(identity, env.result()); break;
      case proto::Envelope::kDisconnect: on_disconnect(identity, env.disconnect()); break;
      case proto::Envelope::kScenarioRequest: on_scenario_request(identity, env.scenario_request()); break;
      case proto::Envelope::kHeartbeat:
        if (w == workers.end()) unknown_worker(identity);
        break;
      case proto::Envelope::kSubmit: on_submit(identity, env.submit()); break;
      case proto::Envelope::kStatusRequest: on_status(identity, env.status_request()); break;
      case proto::Envelope::kCancel: on_cancel(identity, env.cancel()); break;
      default:
        counters.set_unknown_commands(counters.unknown_commands() + 1);
        send_error(identity, proto::ERROR_UNKNOWN_COMMAND,
                   "not a command the coordinator accepts (field " +
                       std::to_string(static_cast<int>(env.body_case())) + ")");
        break;
    }
  }

  void refresh(WorkerState& w) {
    by_expiry.erase({w.expiry, w.identity});
    w.expiry = Clock::now() + worker_lifetime();
    by_expiry.emplace(w.expiry, w.identity);
  }

  void unknown_worker(const std::string& identity) {
    counters.set_unknown_worker_messages(counters.unknown_worker_messages() + 1);
    send_error(identity, proto::ERROR_UNKNOWN_WORKER,
               "worker not registered (coordinator restarted or lease expired): send READY");
  }

  WorkerState* registered(const std::string& identity) {
    auto it = workers.find(identity);
    if (it == workers.end()) {
      unknown_worker(identity);
      return nullptr;
    }
    return &it->second;
  }

  void on_ready(const std::string& identity, const proto::Ready& ready) {
    if (ready.solver_slots() < 1 || ready.solver_slots() > 4096) {
      send_error(identity, proto::ERROR_MALFORMED, "ready.solver_slots: must be in [1, 4096]");
      return;
    }
    // The name logs and errors use: the worker's own, else host:pid.
    const std::string name =
        ready.worker_name().empty() ? ready.hostname() + ":" + std::to_string(ready.pid()) : ready.worker_name();
    if (ready.planner_version() != kPlannerVersion) {
      // Its results would mix with this build's in one table (cell_result.h).
      counters.set_version_mismatches(counters.version_mismatches() + 1);
      const std::string theirs = ready.planner_version() == 0
                                     ? std::string("no planner version (a build from before they were recorded)")
                                     : "planner version " + std::to_string(ready.planner_version());
      const std::string reason = "worker " + name + " runs " + theirs + ", this coordinator's is " +
                                 std::to_string(kPlannerVersion) + ": run workers of the same trajlut build";
      spdlog::warn("refused worker: {}", reason);
      send_error(identity, proto::ERROR_VERSION_MISMATCH, reason);
      return;
    }
    auto [it, fresh] = workers.try_emplace(identity);
    WorkerState& w = it->second;
    w.identity = identity;
    w.ready = ready;
    w.ready.set_worker_name(name);
    // A READY resets the credit count (the worker follows with a REQUEST for its
    // free slots); leases it still holds stay, it is still solving them.
    w.credits = 0;
    hungry.erase(identity);
    refresh(w);
    spdlog::info("worker {} {} ({}, backend {}{}{}, {} slots)", w.ready.worker_name(),
                 fresh ? "ready" : "ready again", hex(identity), ready.backend(),
                 ready.gpu_name().empty() ? "" : ", ", ready.gpu_name(), ready.solver_slots());
  }

  void on_request(const std::string& identity, const proto::Request& request) {
    WorkerState* w = registered(identity);
    if (!w) return;
    const int max_credits = w->ready.solver_slots() * 2;  // one queued per slot at most
    if (request.credits() < 1 || w->credits + request.credits() > max_credits) {
      send_error(identity, proto::ERROR_MALFORMED,
                 "request.credits: " + std::to_string(request.credits()) + " would exceed " +
                     std::to_string(max_credits) + " outstanding credits");
      return;
    }
    w->credits += request.credits();
    hungry.insert(identity);
  }

  void on_result(const std::string& identity, const proto::Result& msg) {
    const CellKey key{static_cast<std::int64_t>(msg.job_id()), static_cast<std::int64_t>(msg.cell_id())};
    proto::Envelope ack_env;
    proto::ResultAck* ack = ack_env.mutable_result_ack();
    ack->set_job_id(msg.job_id());
    ack->set_cell_id(msg.cell_id());
    ack->set_attempt(msg.attempt());
    auto lease = leases.find(key);
    if (lease == leases.end() || lease->second.identity != identity ||
        lease->second.attempt != static_cast<int>(msg.attempt())) {
      // Duplicate: the attempt whose result is stored, arriving again.  Late:
      // any other attempt (its lease expired or was handed back / re-issued).
      const auto job = jobs.find(key.first);
      const bool duplicate = job != jobs.end() && key.second >= 0 &&
                             key.second < static_cast<std::int64_t>(job->second.cells.size()) &&
                             job->second.cells[key.second].state == CellState::kDone &&
                             job->second.cells[key.second].attempts == static_cast<int>(msg.attempt());
      if (duplicate) {
        counters.set_duplicate_results_discarded(counters.duplicate_results_discarded() + 1);
        ack->set_reason("cell already has a stored result");
      } else {
        counters.set_late_results_discarded(counters.late_results_discarded() + 1);
        ack->set_reason("no live lease for this attempt (lease expired or re-issued)");
      }
      spdlog::info("discarded result job {} cell {} attempt {} from {}: {}", key.first, key.second,
                   msg.attempt(), hex(identity), ack->reason());
      ack->set_stored(false);
      send_to(identity, ack_env);
      return;
    }
    WorkerState* w = &workers.at(identity);  // a lease implies a registered worker
    JobState& job = jobs.at(key.first);
    const std::string invalid = proto::validate(msg.result());
    if (!invalid.empty()) {
      counters.set_invalid_results(counters.invalid_results() + 1);
      spdlog::warn("invalid result job {} cell {} from {}: {}", key.first, key.second,
                   w->ready.worker_name(), invalid);
      write_batch();
      store->return_to_pending(key.first, key.second);
      release(*w, job, key, CellState::kPending);
      counters.set_cells_reissued(counters.cells_reissued() + 1);
      send_error(identity, proto::ERROR_INVALID_RESULT, "result." + invalid);
      return;
    }
    ResultMeta meta{w->ready.worker_name(), w->ready.backend(), w->ready.gpu_name(),
                    lease->second.n_seeds};
    write_batch();
    // Committed before the acknowledgement below is sent (flush()).
    const bool stored = store->store_result(key.first, key.second, static_cast<int>(msg.attempt()),
                                            msg.result(), meta, unix_now());
    if (!stored) {
      throw std::runtime_error("store: cell " + std::to_string(key.second) + " of job " +
                               std::to_string(key.first) + " is leased in memory but not on disk");
    }
    job.cells[key.second].status = msg.result().status();
    count_status(job, msg.result().status());
    ++job.stored_since_load;
    ++w->results;
    counters.set_results_stored(counters.results_stored() + 1);
    release(*w, job, key, CellState::kDone);
    ack->set_stored(true);
    send_to(identity, ack_env);
  }

  // Ends a lease: the cell goes to `to` (pending, done or failed).
  void release(WorkerState& w, JobState& job, const CellKey& key, CellState to) {
    leases.erase(key);
    w.in_flight.erase(key);
    CellRow& cell = job.cells[key.second];
    --job.n_leased;
    cell.state = to;
    if (to == CellState::kPending) job.pending.emplace(job.grid.rank(key.second), key.second);
    if (to == CellState::kDone) ++job.n_done;
    if (to == CellState::kFailed) ++job.n_failed;
    maybe_finish(job);
  }

  void maybe_finish(JobState& job) {
    if (job.state != "running" || !job.pending.empty() || job.n_leased != 0) return;
    job.state = "done";
    job.finished_at = unix_now();
    write_batch();
    store->set_job_state(job.id, job.state, job.finished_at);
    spdlog::info("job {} '{}' done: {} results ({} converged, {} infeasible, {} solver failed), "
                 "{} cells failed",
                 job.id, job.name, job.n_done, job.n_converged, job.n_infeasible,
                 job.n_solver_failed, job.n_failed);
  }

  void on_disconnect(const std::string& identity, const proto::Disconnect& msg) {
    auto it = workers.find(identity);
    if (it == workers.end()) return;  // already purged: nothing to hand back
    spdlog::info("worker {} disconnecting ({}), handing back {} cells", it->second.ready.worker_name(),
                 msg.reason(), it->second.in_flight.size());
    drop_worker(it, /*lost=*/false);
  }

  // Removes a worker; its cells go back to pending (a hand-back) or count a
  // loss each (a dead worker), failing those lost max_worker_losses times.
  void drop_worker(std::map<std::string, WorkerState>::iterator it, bool lost) {
    WorkerState& w = it->second;
    const std::vector<CellKey> cells(w.in_flight.begin(), w.in_flight.end());
    if (!cells.empty()) {
      write_batch();
      std::vector<std::pair<CellKey, CellState>> outcome;
      for (const CellKey& key : cells) {
        if (!lost) {
          store->return_to_pending(key.first, key.second);
          outcome.emplace_back(key, CellState::kPending);
          continue;
        }
        const std::string reason = "abandoned: " + std::to_string(config.max_worker_losses) +
                                   " workers lost while solving this cell (last " +
                                   w.ready.worker_name() + ")";
        const bool failed = store->record_loss(key.first, key.second, config.max_worker_losses,
                                               reason, unix_now());
        outcome.emplace_back(key, failed ? CellState::kFailed : CellState::kPending);
      }
      for (const auto& [key, to] : outcome) {
        JobState& job = jobs.at(key.first);
        if (lost) ++job.cells[key.second].losses;
        if (to == CellState::kFailed) {
          counters.set_cells_abandoned(counters.cells_abandoned() + 1);
          job.cells[key.second].status = proto::CELL_FAILED;
          spdlog::warn("job {} cell {} marked failed after {} worker losses", key.first, key.second,
                       config.max_worker_losses);
        } else {
          counters.set_cells_reissued(counters.cells_reissued() + 1);
        }
        release(w, job, key, to);
      }
    }
    by_expiry.erase({w.expiry, w.identity});
    hungry.erase(w.identity);
    workers.erase(it);
  }

  void purge_expired(Clock::time_point now) {
    while (!by_expiry.empty() && by_expiry.begin()->first <= now) {
      const std::string identity = by_expiry.begin()->second;
      auto it = workers.find(identity);
      if (it == workers.end()) {
        by_expiry.erase(by_expiry.begin());
        continue;
      }
      counters.set_worker_losses(counters.worker_losses() + 1);
      spdlog::warn("worker {} ({}) silent for {} ms: lost, {} cells in flight",
                   it->second.ready.worker_name(), hex(identity),
                   std::chrono::duration_cast<std::chrono::milliseconds>(worker_lifetime()).count(),
                   it->second.in_flight.size());
      drop_worker(it, /*lost=*/true);
    }
  }

  void send_heartbeats() {
    proto::Envelope env;
    env.mutable_heartbeat();
    for (const auto& [identity, w] : workers) send_to(identity, env);
  }

  void on_scenario_request(const std::string& identity, const proto::ScenarioRequest& req) {
    WorkerState* w = registered(identity);
    if (!w) return;
    const auto job = jobs.find(static_cast<std::int64_t>(req.job_id()));
    if (job == jobs.end()) {
      send_error(identity, proto::ERROR_NO_SUCH_JOB, "no job " + std::to_string(req.job_id()));
      return;
    }
    proto::Envelope env;
    env.mutable_job_scenario()->set_job_id(req.job_id());
    *env.mutable_job_scenario()->mutable_scenario() = job->second.scenario;
    w->jobs_sent.insert(job->first);
    send_to(identity, env);
  }

  // ---- handing out cells ----------------------------------------------------

  JobState* next_job() {
    for (auto& [id, job] : jobs) {
      if (job.state == "running" && !job.pending.empty()) return &job;
    }
    return nullptr;
  }

  void dispatch() {
    struct Issue {
      std::string identity;
      proto::Envelope env;
    };
    std::vector<Issue> issues;
    // Round-robin over the workers with credits, one cell per worker per pass,
    // so credits are spread evenly; a worker leaves `hungry` at zero credits.
    JobState* job = next_job();
    while (job && !hungry.empty()) {
      for (auto it = hungry.begin(); it != hungry.end() && job;) {
        const std::string& identity = *it;
        WorkerState& w = workers.at(identity);
        const std::int64_t cell_id = job->pending.begin()->second;
        job->pending.erase(job->pending.begin());
        CellRow& cell = job->cells[cell_id];
        cell.state = CellState::kLeased;
        cell.attempts += 1;
        ++job->n_leased;
        const CellKey key{job->id, cell_id};
        w.in_flight.insert(key);
        Issue issue{identity, {}};
        proto::Cell* msg = issue.env.mutable_cell();
        msg->set_job_id(static_cast<std::uint64_t>(job->id));
        msg->set_cell_id(static_cast<std::uint64_t>(cell_id));
        msg->set_attempt(static_cast<std::uint32_t>(cell.attempts));
        msg->mutable_params()->Assign(cell.params.begin(), cell.params.end());
        const int n_seeds = add_seeds(*job, cell_id, msg);
        if (w.jobs_sent.insert(job->id).second) *msg->mutable_scenario() = job->scenario;
        leases[key] = Lease{identity, cell.attempts, n_seeds};
        issues.push_back(std::move(issue));
        if (job->pending.empty()) job = next_job();
        if (--w.credits == 0) {
          it = hungry.erase(it);
        } else {
          ++it;
        }
      }
    }
    if (issues.empty()) return;
    // Leases are written, not only kept in memory: the attempt number must
    // survive a restart so that an attempt issued before a crash can never be
    // issued again (its late result would then match a new lease).  Inside the
    // group transaction this is one UPDATE, no fsync of its own.
    write_batch();
    for (const Issue& i : issues) {
      store->mark_leased(static_cast<std::int64_t>(i.env.cell().job_id()),
                         static_cast<std::int64_t>(i.env.cell().cell_id()),
                         static_cast<int>(i.env.cell().attempt()));
    }
    for (Issue& i : issues) send_to(i.identity, i.env);
  }

  // Seeds for a cell, at most max_seeds, per axis and direction (axis order,
  // -1 first): the linear extrapolation 2 x(near) - x(far) along the axis when
  // the neighbour and the cell beyond it are both converged, then the
  // neighbour itself.  Along the attitude axes the extrapolation starts much
  // nearer the cell's grasp orientation than the neighbour's spline does and
  // takes fewer SLSQP iterations (trajlut-bench-planner seeds shows both);
  // docs/planner.md.
  // Across a change of local optimum it is worse than the
  // neighbour, so both go: the worker evaluates every seed once at the cell
  // and runs the least violating first (CellSolver::solve).
  int add_seeds(JobState& job, std::int64_t cell_id, proto::Cell* msg) {
    if (config.max_seeds <= 0) return 0;
    const auto converged = [&](std::int64_t c) {
      return c >= 0 && job.cells[c].state == CellState::kDone && job.cells[c].status == proto::CELL_CONVERGED;
    };
    struct Candidate {
      std::int64_t near, far;  // far = -1: the neighbour itself
    };
    std::vector<Candidate> candidates;
    std::vector<std::int64_t> solved;
    for (const Grid::AxisRay& ray : job.grid.rays(cell_id)) {
      if (!converged(ray.near)) continue;
      solved.push_back(ray.near);
      if (config.extrapolated_seeds && converged(ray.far)) {
        solved.push_back(ray.far);
        candidates.push_back({ray.near, ray.far});
      }
      candidates.push_back({ray.near, -1});
    }
    if (candidates.empty()) return 0;
    std::sort(solved.begin(), solved.end());
    solved.erase(std::unique(solved.begin(), solved.end()), solved.end());
    std::map<std::int64_t, trajlut::Seed> splines;
    for (auto& [c, seed] : store->converged_splines(job.id, solved)) splines.emplace(c, std::move(seed));
    int n = 0;
    for (const Candidate& cand : candidates) {
      if (n == config.max_seeds) break;
      const auto near = splines.find(cand.near);
      if (near == splines.end()) continue;
      if (cand.far < 0) {
        proto::to_proto(near->second, msg->add_seeds());
        ++n;
        continue;
      }
      const auto far = splines.find(cand.far);
      if (far == splines.end() || far->second.coefficients.size() != near->second.coefficients.size()) continue;
      trajlut::Seed ex;
      ex.T = 2.0 * near->second.T - far->second.T;  // may leave [T_min, T_max]: the worker clamps every seed
      ex.coefficients.resize(near->second.coefficients.size());
      for (std::size_t i = 0; i < ex.coefficients.size(); ++i) {
        ex.coefficients[i] = 2.0 * near->second.coefficients[i] - far->second.coefficients[i];
      }
      proto::to_proto(ex, msg->add_seeds());
      ++n;
    }
    return n;
  }

  // ---- control --------------------------------------------------------------

  void on_submit(const std::string& identity, const proto::SubmitJob& submit) {
    NewJob job;
    try {
      job = build_job(submit.spec());
    } catch (const std::exception& e) {
      spdlog::warn("job rejected: {}", e.what());
      send_error(identity, proto::ERROR_BAD_JOB, e.what());
      return;
    }
    proto::Envelope env;
    proto::SubmitReply* reply = env.mutable_submit_reply();
    if (submit.spec().resume_existing()) {
      if (const auto existing = store->find_running_job(job.spec_hash)) {
        const JobState& j = jobs.at(*existing);
        reply->set_job_id(static_cast<std::uint64_t>(j.id));
        reply->set_resumed(true);
        reply->set_n_cells(j.cells.size());
        spdlog::info("submit: resuming job {} '{}' ({} of {} cells done)", j.id, j.name,
                     j.n_done + j.n_failed, j.cells.size());
        send_to(identity, env);
        return;
      }
      // A job of this scenario and grid from another planner version is not
      // resumed: say so (its cells stay as they are, under their own job id).
      for (int v = 1; v < kPlannerVersion; ++v) {
        if (const auto other = store->find_running_job(spec_hash(submit.spec(), v))) {
          reply->set_note("job " + std::to_string(*other) + " has the same scenario and grid but was started by " +
                          (v == 1 ? std::string("a trajlut build from before planner versions were recorded")
                                  : "planner version " + std::to_string(v)) +
                          "; this build's planner (version " + std::to_string(kPlannerVersion) +
                          ") starts a new job, so one job never mixes two planners' results");
          spdlog::info("submit: {}", reply->note());
          break;
        }
      }
    }
    const double now = unix_now();
    // create_job is its own transaction: end the iteration's first (its
    // messages still wait for flush(), after a commit either way).
    commit_batch();
    const std::int64_t id = store->create_job(job, now);
    JobState state;
    state.id = id;
    state.name = job.name;
    state.state = "running";
    state.scenario = job.scenario;
    state.axes = job.axes;
    std::vector<int> points;
    for (const AxisRow& a : job.axes) points.push_back(a.points);
    state.grid = Grid(points);
    state.cells.resize(job.cell_params.size());
    for (std::size_t c = 0; c < job.cell_params.size(); ++c) {
      state.cells[c].cell_id = static_cast<std::int64_t>(c);
      state.cells[c].params = std::move(job.cell_params[c]);
    }
    state.created_at = now;
    state.loaded_at = Clock::now();
    index_cells(state);
    spdlog::info("job {} '{}' submitted: {} cells", id, state.name, state.cells.size());
    reply->set_job_id(static_cast<std::uint64_t>(id));
    reply->set_n_cells(state.cells.size());
    jobs.emplace(id, std::move(state));
    maybe_finish(jobs.at(id));  // (a job always has >= 1 cell; kept for symmetry)
    send_to(identity, env);
  }

  void on_status(const std::string& identity, const proto::StatusRequest& req) {
    proto::Envelope env;
    proto::StatusReply* s = env.mutable_status_reply();
    if (req.job_id() != 0 && jobs.count(static_cast<std::int64_t>(req.job_id())) == 0) {
      send_error(identity, proto::ERROR_NO_SUCH_JOB, "no job " + std::to_string(req.job_id()));
      return;
    }
    const Clock::time_point now = Clock::now();
    for (const auto& [id, job] : jobs) {
      if (req.job_id() != 0 && static_cast<std::uint64_t>(id) != req.job_id()) continue;
      proto::JobStatus* j = s->add_jobs();
      j->set_job_id(static_cast<std::uint64_t>(id));
      j->set_name(job.name);
      j->set_state(job.state);
      j->set_n_cells(job.cells.size());
      j->set_pending(job.pending.size());
      j->set_leased(job.n_leased);
      j->set_done(job.n_done);
      j->set_failed(job.n_failed);
      j->set_converged(job.n_converged);
      j->set_infeasible(job.n_infeasible);
      j->set_solver_failed(job.n_solver_failed);
      j->set_created_unix(job.created_at);
      j->set_finished_unix(job.finished_at);
      const double elapsed = std::chrono::duration<double>(now - job.loaded_at).count();
      // Guard the division: a job loaded this very instant has no rate yet.
      j->set_rate_cells_per_s(elapsed > 1e-3 ? static_cast<double>(job.stored_since_load) / elapsed : 0);
      for (const AxisRow& a : job.axes) {
        proto::AxisInfo* ax = j->add_axes();
        ax->set_name(a.name);
        ax->set_min(a.min);
        ax->set_max(a.max);
        ax->set_points(a.points);
      }
    }
    for (const auto& [id, w] : workers) {
      proto::WorkerStatus* ws = s->add_workers();
      ws->set_identity(hex(id));
      ws->set_worker_name(w.ready.worker_name());
      ws->set_hostname(w.ready.hostname());
      ws->set_pid(w.ready.pid());
      ws->set_gpu_name(w.ready.gpu_name());
      ws->set_backend(w.ready.backend());
      ws->set_solver_slots(w.ready.solver_slots());
      ws->set_credits(w.credits);
      for (const CellKey& key : w.in_flight) {
        proto::CellRef* ref = ws->add_in_flight();
        ref->set_job_id(static_cast<std::uint64_t>(key.first));
        ref->set_cell_id(static_cast<std::uint64_t>(key.second));
        ref->set_attempt(static_cast<std::uint32_t>(leases.at(key).attempt));
      }
      ws->set_expires_in_s(std::chrono::duration<double>(w.expiry - now).count());
      ws->set_results(w.results);
    }
    *s->mutable_counters() = counters;
    s->mutable_counters()->set_curve_refused(curve_refused.load());
    s->set_endpoint(endpoint);
    s->set_db_path(config.db_path);
    s->set_uptime_s(std::chrono::duration<double>(now - started_at).count());
    send_to(identity, env);
  }

  void on_cancel(const std::string& identity, const proto::CancelJob& req) {
    auto it = jobs.find(static_cast<std::int64_t>(req.job_id()));
    if (it == jobs.end()) {
      send_error(identity, proto::ERROR_NO_SUCH_JOB, "no job " + std::to_string(req.job_id()));
      return;
    }
    JobState& job = it->second;
    if (job.state == "running") {
      // Pending cells stay pending (and are no longer handed out); results of
      // cells already in flight are still stored when they arrive.
      job.state = "cancelled";
      job.finished_at = unix_now();
      write_batch();
      store->set_job_state(job.id, job.state, job.finished_at);
      spdlog::info("job {} '{}' cancelled ({} cells pending)", job.id, job.name, job.pending.size());
    }
    proto::Envelope env;
    env.mutable_cancel_reply()->set_job_id(req.job_id());
    env.mutable_cancel_reply()->set_state(job.state);
    send_to(identity, env);
  }
};

Coordinator::Coordinator(const CoordinatorConfig& config) : impl_(std::make_unique<Impl>(config)) {
  Impl& m = *impl_;
  m.validate_config();
  m.store = std::make_unique<Store>(config.db_path);
  m.load_jobs();
  if (pipe2(m.wake_pipe.data(), O_NONBLOCK | O_CLOEXEC) != 0) {
    throw std::runtime_error("coordinator: pipe2 failed");
  }
  try {
    if (!config.curve_secret_key_file.empty()) m.start_zap();
    m.bind();
  } catch (...) {
    m.stop.store(true);
    if (m.zap_thread.joinable()) m.zap_thread.join();
    close(m.wake_pipe[0]);
    close(m.wake_pipe[1]);
    throw;
  }
  m.loop_thread = std::thread([&m] { m.run(); });
}

Coordinator::~Coordinator() {
  request_stop();
  if (impl_->loop_thread.joinable()) impl_->loop_thread.join();
  if (impl_->zap_thread.joinable()) impl_->zap_thread.join();
  impl_->router.close();
  close(impl_->wake_pipe[0]);
  close(impl_->wake_pipe[1]);
}

const std::string& Coordinator::endpoint() const { return impl_->endpoint; }
const std::string& Coordinator::curve_public_key() const { return impl_->curve_public; }

void Coordinator::request_stop() {
  impl_->stop.store(true);
  const char byte = 1;
  // write() is async-signal-safe; a full pipe already holds a wake-up.
  [[maybe_unused]] const ssize_t n = write(impl_->wake_pipe[1], &byte, 1);
}

void Coordinator::wait() {
  if (impl_->loop_thread.joinable()) impl_->loop_thread.join();
  if (impl_->loop_error) std::rethrow_exception(impl_->loop_error);
}

}  // namespace trajlut::coordinator
