#include "worker_registry.h"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "trajlut/common/cell_result.h"

namespace trajlut::coordinator {

std::string hex(const std::string& bytes) {
  static const char* digits = "0123456789abcdef";
  std::string out;
  for (const unsigned char c : bytes) {
    out += digits[c >> 4];
    out += digits[c & 15];
  }
  return out;
}

WorkerRegistry::WorkerRegistry(Clock::duration lifetime, GroupCommit& out, proto::Counters& counters)
    : lifetime_(lifetime), out_(out), counters_(counters) {}

WorkerState* WorkerRegistry::find(const std::string& identity) {
  const auto it = workers_.find(identity);
  return it == workers_.end() ? nullptr : &it->second;
}

WorkerState* WorkerRegistry::registered(const std::string& identity) {
  WorkerState* w = find(identity);
  if (!w) unknown_worker(identity);
  return w;
}

void WorkerRegistry::unknown_worker(const std::string& identity) {
  counters_.set_unknown_worker_messages(counters_.unknown_worker_messages() + 1);
  out_.send_error(identity, proto::ERROR_UNKNOWN_WORKER,
                  "worker not registered (coordinator restarted or lease expired): send READY");
}

void WorkerRegistry::refresh(WorkerState& w) {
  by_expiry_.erase({w.expiry, w.identity});
  w.expiry = Clock::now() + lifetime_;
  by_expiry_.emplace(w.expiry, w.identity);
}

void WorkerRegistry::on_ready(const std::string& identity, const proto::Ready& ready) {
  if (ready.solver_slots() < 1 || ready.solver_slots() > 4096) {
    out_.send_error(identity, proto::ERROR_MALFORMED, "ready.solver_slots: must be in [1, 4096]");
    return;
  }
  // The name logs and errors use: the worker's own, else host:pid.
  const std::string name =
      ready.worker_name().empty() ? ready.hostname() + ":" + std::to_string(ready.pid()) : ready.worker_name();
  if (ready.planner_version() != kPlannerVersion) {
    // Its results would mix with this build's in one table (cell_result.h).
    counters_.set_version_mismatches(counters_.version_mismatches() + 1);
    const std::string theirs = ready.planner_version() == 0
                                   ? std::string("no planner version (a build from before they were recorded)")
                                   : "planner version " + std::to_string(ready.planner_version());
    const std::string reason = "worker " + name + " runs " + theirs + ", this coordinator's is " +
                               std::to_string(kPlannerVersion) + ": run workers of the same trajlut build";
    spdlog::warn("refused worker: {}", reason);
    out_.send_error(identity, proto::ERROR_VERSION_MISMATCH, reason);
    return;
  }
  auto [it, fresh] = workers_.try_emplace(identity);
  WorkerState& w = it->second;
  w.identity = identity;
  w.ready = ready;
  w.ready.set_worker_name(name);
  // A READY resets the credit count (the worker follows with a REQUEST for its
  // free slots); leases it still holds stay, it is still solving them.
  w.credits = 0;
  w.wanted = 0;
  hungry_.erase(identity);
  refresh(w);
  spdlog::info("worker {} {} ({}, backend {}{}{}, {} slots)", w.ready.worker_name(),
               fresh ? "ready" : "ready again", hex(identity), ready.backend(),
               ready.gpu_name().empty() ? "" : ", ", ready.gpu_name(), ready.solver_slots());
}

void WorkerRegistry::on_request(const std::string& identity, const proto::Request& request) {
  WorkerState* w = registered(identity);
  if (!w) return;
  const long long max_credits = w->ready.solver_slots() * 2LL;  // one queued per slot at most
  const long long outstanding =
      static_cast<long long>(w->in_flight.size()) + w->credits + w->wanted;
  if (request.credits() < 1 || outstanding + request.credits() > max_credits) {
    out_.send_error(identity, proto::ERROR_MALFORMED,
                    "request.credits: " + std::to_string(request.credits()) + " would exceed " +
                        std::to_string(max_credits) + " cells in flight and asked for");
    return;
  }
  w->wanted += request.credits();
  const int room = lease_limit(*w) - static_cast<int>(w->in_flight.size()) - w->credits;
  const int grant = std::max(0, std::min(room, w->wanted));
  w->wanted -= grant;
  w->credits += grant;
  if (w->credits > 0) hungry_.insert(identity);
}

int WorkerRegistry::lease_limit(const WorkerState& w) {
  const long long earned = kInitialLeases + 2LL * static_cast<long long>(w.results);
  return static_cast<int>(std::min<long long>(w.ready.solver_slots() * 2LL, earned));
}

WorkerState* WorkerRegistry::first_expired(Clock::time_point now) {
  while (!by_expiry_.empty() && by_expiry_.begin()->first <= now) {
    WorkerState* w = find(by_expiry_.begin()->second);
    if (w) return w;
    by_expiry_.erase(by_expiry_.begin());
  }
  return nullptr;
}

std::optional<Clock::time_point> WorkerRegistry::next_expiry() const {
  if (by_expiry_.empty()) return std::nullopt;
  return by_expiry_.begin()->first;
}

void WorkerRegistry::remove(const std::string& identity) {
  const auto it = workers_.find(identity);
  if (it == workers_.end()) return;
  by_expiry_.erase({it->second.expiry, identity});
  hungry_.erase(identity);
  workers_.erase(it);
}

WorkerRegistry::HungryIterator WorkerRegistry::spend_credit(HungryIterator it) {
  if (--workers_.at(*it).credits == 0) return hungry_.erase(it);
  return std::next(it);
}

}  // namespace trajlut::coordinator
