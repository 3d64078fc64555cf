#include "trajlut/coordinator/coordinator.h"

#include <fcntl.h>
#include <spdlog/spdlog.h>
#include <systemd/sd-daemon.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <exception>
#include <optional>
#include <thread>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "control.h"
#include "group_commit.h"
#include "scheduler.h"
#include "trajlut/daemon/poll.h"
#include "trajlut/proto/curve_keys.h"
#include "trajlut/proto/wire.h"
#include "worker_registry.h"
#include "zap_handler.h"

namespace trajlut::coordinator {

namespace {

// Most messages handled per poll wake-up before housekeeping (expiry,
// heartbeats) and the group commit: bounds one transaction and the delay of
// the acknowledgements waiting for it.
constexpr int kMaxMessagesPerWake = 1000;
// Hard cap handed to libzmq: payloads up to 4x max_message_bytes still reach
// us and are counted as oversized; beyond that libzmq drops the connection.
constexpr std::int64_t kHardCapFactor = 4;

const CoordinatorConfig& validated(const CoordinatorConfig& config) {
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
  return config;
}

// The self-pipe that wakes the loop's poll on request_stop().
class WakePipe {
 public:
  WakePipe() {
    if (pipe2(fds_.data(), O_NONBLOCK | O_CLOEXEC) != 0) throw std::runtime_error("coordinator: pipe2 failed");
  }
  ~WakePipe() {
    close(fds_[0]);
    close(fds_[1]);
  }
  WakePipe(const WakePipe&) = delete;
  WakePipe& operator=(const WakePipe&) = delete;

  int read_end() const { return fds_[0]; }
  // write() is async-signal-safe; a full pipe already holds a wake-up.
  void wake() const {
    const char byte = 1;
    [[maybe_unused]] const ssize_t n = write(fds_[1], &byte, 1);
  }

 private:
  std::array<int, 2> fds_{-1, -1};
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

// The event loop: receives, hands each message to the part that owns it
// (WorkerRegistry, Scheduler, Control), keeps the workers' liveness, the
// heartbeats and the systemd watchdog, and ends every iteration with the
// group commit (GroupCommit::flush).
struct Coordinator::Impl {
  CoordinatorConfig config;
  Store store;
  GroupCommit out{store};
  proto::Counters counters;
  WorkerRegistry workers{config.heartbeat_interval * config.liveness, out, counters};
  Scheduler scheduler{config, out, counters, workers};
  Control control{config, out, scheduler, workers};
  WakePipe wake_pipe;
  zmq::context_t ctx;
  std::optional<ZapHandler> zap;
  zmq::socket_t router;
  std::string endpoint;
  std::string curve_public;
  std::atomic<bool> stop{false};
  std::atomic<bool> loop_ended{false};
  std::thread loop_thread;
  std::exception_ptr loop_error;
  Clock::time_point started_at = Clock::now();
  Clock::time_point next_heartbeat;
  Clock::time_point next_watchdog;
  std::chrono::microseconds watchdog_period{0};

  // Validates the config, opens the store, loads its jobs, starts the ZAP
  // handler (with CURVE) and binds; the loop starts in Coordinator's constructor.
  explicit Impl(const CoordinatorConfig& c) : config(validated(c)), store(config.db_path) {
    try {
      scheduler.load_jobs();
    } catch (const store::SqliteError& e) {
      throw naming_the_file(e);
    }
    if (!config.curve_secret_key_file.empty()) zap.emplace(ctx, config.curve_allow_list_file);
    bind();
  }

  void bind() {
    router = zmq::socket_t(ctx, zmq::socket_type::router);
    router.set(zmq::sockopt::linger, 0);
    router.set(zmq::sockopt::maxmsgsize, static_cast<std::int64_t>(config.max_message_bytes) * kHardCapFactor);
    if (!config.curve_secret_key_file.empty()) {
      const std::string secret = proto::read_curve_key_file(config.curve_secret_key_file);
      curve_public = proto::curve_public_from_secret(secret);
      router.set(zmq::sockopt::zap_domain, "trajlut");
      router.set(zmq::sockopt::curve_server, true);
      router.set(zmq::sockopt::curve_secretkey, secret);
    }
    if (config.endpoint.find("tcp://[") == 0) router.set(zmq::sockopt::ipv6, true);
    // ZeroMQ binds to addresses and interface names, not host names: localhost (which
    // is_loopback_endpoint accepts) is bound as 127.0.0.1.
    const std::string localhost = "tcp://localhost:";
    const std::string address = config.endpoint.rfind(localhost, 0) == 0
                                    ? "tcp://127.0.0.1:" + config.endpoint.substr(localhost.size())
                                    : config.endpoint;
    try {
      router.bind(address);
    } catch (const zmq::error_t& e) {
      throw std::runtime_error("coordinator: cannot bind " + config.endpoint + ": " + e.what());
    }
    endpoint = router.get(zmq::sockopt::last_endpoint);
  }

  store::SqliteError naming_the_file(const store::SqliteError& e) const {
    const std::string what = e.what();
    const std::string prefix = "sqlite: ";
    return store::SqliteError(e.code(), "database '" + config.db_path + "'",
                              what.rfind(prefix, 0) == 0 ? what.substr(prefix.size()) : what, "");
  }

  // Thread- and async-signal-safe.
  void request_stop() {
    stop.store(true);
    if (zap) zap->request_stop();
    wake_pipe.wake();
  }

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
      spdlog::info("coordinator listening on {} (db {}, heartbeat {} ms x {}{})", endpoint, config.db_path,
                   config.heartbeat_interval.count(), config.liveness, curve_public.empty() ? "" : ", CURVE on");
      while (!stop.load()) {
        std::array<zmq::pollitem_t, 2> items{zmq::pollitem_t{router.handle(), 0, ZMQ_POLLIN, 0},
                                             zmq::pollitem_t{nullptr, wake_pipe.read_end(), ZMQ_POLLIN, 0}};
        daemon::poll_eintr_safe(items.data(), items.size(), poll_timeout());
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
        control.advance();
        scheduler.dispatch();
        out.flush(router);
      }
      if (config.systemd_notify) sd_notify(0, "STOPPING=1");
      spdlog::info("coordinator stopped");
    } catch (const store::SqliteError& e) {
      loop_error = std::make_exception_ptr(naming_the_file(e));
      spdlog::critical("coordinator loop failed: {}", naming_the_file(e).what());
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
    if (control.creating()) return std::chrono::milliseconds(0);
    const Clock::time_point now = Clock::now();
    Clock::time_point next = std::min(next_heartbeat, now + config.heartbeat_interval);
    if (const auto expiry = workers.next_expiry()) next = std::min(next, *expiry);
    if (watchdog_period.count() > 0) next = std::min(next, next_watchdog);
    const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(next - now);
    return std::max(ms, std::chrono::milliseconds(0)) + std::chrono::milliseconds(1);
  }

  void handle(std::vector<zmq::message_t>& frames) {
    if (frames.empty()) return;
    const std::string identity = frames[0].to_string();
    if (frames.size() != 2) {
      counters.set_malformed_frames(counters.malformed_frames() + 1);
      out.send_error(identity, proto::ERROR_MALFORMED,
                     "expected exactly one frame per message, got " + std::to_string(frames.size() - 1));
      return;
    }
    proto::Decoded d = proto::decode(frames[1].data(), frames[1].size(), config.max_message_bytes);
    if (d.status != proto::DecodeStatus::kOk) {
      count_rejected(d.status);
      spdlog::warn("rejected message from {}: {}", hex(identity), d.reason);
      out.send_error(identity, proto::error_code_for(d.status), d.reason);
      return;
    }
    proto::Envelope& env = d.envelope;
    WorkerState* w = workers.find(identity);
    if (w) workers.refresh(*w);  // any message counts as a heartbeat
    switch (env.body_case()) {
      case proto::Envelope::kReady: workers.on_ready(identity, env.ready()); break;
      case proto::Envelope::kRequest: workers.on_request(identity, env.request()); break;
      case proto::Envelope::kResult: scheduler.on_result(identity, env.result()); break;
      case proto::Envelope::kDisconnect: on_disconnect(identity, env.disconnect()); break;
      case proto::Envelope::kScenarioRequest:
        if (WorkerState* r = workers.registered(identity)) scheduler.on_scenario_request(*r, env.scenario_request());
        break;
      case proto::Envelope::kHeartbeat:
        if (!w) workers.unknown_worker(identity);
        break;
      case proto::Envelope::kSubmit: control.on_submit(identity, env.submit()); break;
      case proto::Envelope::kStatusRequest:
        control.on_status(identity, env.status_request(),
                          ServerStatus{counters, zap ? zap->refused() : 0, endpoint, started_at});
        break;
      case proto::Envelope::kCancel: control.on_cancel(identity, env.cancel()); break;
      default:
        counters.set_unknown_commands(counters.unknown_commands() + 1);
        out.send_error(identity, proto::ERROR_UNKNOWN_COMMAND,
                       "not a command the coordinator accepts (field " +
                           std::to_string(static_cast<int>(env.body_case())) + ")");
        break;
    }
  }

  void count_rejected(proto::DecodeStatus status) {
    switch (status) {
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
  }

  void on_disconnect(const std::string& identity, const proto::Disconnect& msg) {
    WorkerState* w = workers.find(identity);
    if (!w) return;  // already purged: nothing to hand back
    spdlog::info("worker {} disconnecting ({}), handing back {} cells", w->ready.worker_name(), msg.reason(),
                 w->in_flight.size());
    drop_worker(*w, /*lost=*/false);
  }

  // Unregisters a worker after releasing its cells (Scheduler::release_all).
  void drop_worker(WorkerState& w, bool lost) {
    scheduler.release_all(w, lost);
    workers.remove(w.identity);
  }

  void purge_expired(Clock::time_point now) {
    while (WorkerState* w = workers.first_expired(now)) {
      counters.set_worker_losses(counters.worker_losses() + 1);
      spdlog::warn("worker {} ({}) silent for {} ms: lost, {} cells in flight", w->ready.worker_name(),
                   hex(w->identity),
                   std::chrono::duration_cast<std::chrono::milliseconds>(workers.lifetime()).count(),
                   w->in_flight.size());
      drop_worker(*w, /*lost=*/true);
    }
  }

  void send_heartbeats() {
    proto::Envelope env;
    env.mutable_heartbeat();
    for (const auto& [identity, w] : workers.all()) out.send(identity, env);
  }
};

Coordinator::Coordinator(const CoordinatorConfig& config) : impl_(std::make_unique<Impl>(config)) {
  Impl& m = *impl_;
  m.loop_thread = std::thread([&m] {
    m.run();
    m.loop_ended.store(true);
  });
}

Coordinator::~Coordinator() {
  request_stop();
  if (impl_->loop_thread.joinable()) impl_->loop_thread.join();
}

const std::string& Coordinator::endpoint() const { return impl_->endpoint; }
const std::string& Coordinator::curve_public_key() const { return impl_->curve_public; }

void Coordinator::request_stop() { impl_->request_stop(); }

bool Coordinator::stopped() const { return impl_->loop_ended.load(); }

void Coordinator::wait() {
  if (impl_->loop_thread.joinable()) impl_->loop_thread.join();
  if (impl_->loop_error) std::rethrow_exception(impl_->loop_error);
}

}  // namespace trajlut::coordinator
