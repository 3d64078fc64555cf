#pragma once
// The registered workers: what each announced (READY), its credits (cells it
// asked for: free solver slots), its cells in flight, and its liveness.  Any
// message of a worker pushes its expiry one lifetime (heartbeat interval x
// liveness) ahead; the registry keeps the workers ordered by expiry, so the
// loop finds the lost ones without a scan, and the workers with credits apart,
// in dispatch order.
#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>

#include "group_commit.h"
#include "trajlut/proto/messages.pb.h"

namespace trajlut::coordinator {

using Clock = std::chrono::steady_clock;
using CellKey = std::pair<std::int64_t, std::int64_t>;  // (job, cell)

// A routing id (binary) as logs and status show it: lowercase hex.
std::string hex(const std::string& bytes);

struct WorkerState {
  std::string identity;
  proto::Ready ready;
  int credits = 0;  // granted: cells the dispatcher may hand it now
  int wanted = 0;   // asked for beyond its lease limit, granted as the limit grows
  std::set<CellKey> in_flight;
  Clock::time_point expiry;
  std::set<std::int64_t> jobs_sent;  // scenarios already shipped
  std::uint64_t results = 0;
};

class WorkerRegistry {
 public:
  using HungryIterator = std::set<std::string>::const_iterator;

  // Errors go to `out`; refusals are counted in `counters`.
  WorkerRegistry(Clock::duration lifetime, GroupCommit& out, proto::Counters& counters);

  // How long a silent worker stays registered.
  Clock::duration lifetime() const { return lifetime_; }

  // nullptr when `identity` is not registered.
  WorkerState* find(const std::string& identity);
  // As find, but answers ERROR_UNKNOWN_WORKER to a worker that is not registered.
  WorkerState* registered(const std::string& identity);
  // Answers ERROR_UNKNOWN_WORKER: the worker must send READY.
  void unknown_worker(const std::string& identity);
  // A message arrived from `w`: it lives one lifetime more.
  void refresh(WorkerState& w);

  // READY: registers the worker (or again, with its credits reset), or
  // refuses it (slot count out of range, another planner version).
  void on_ready(const std::string& identity, const proto::Ready& ready);
  // REQUEST: asks for cells; leases in flight plus credits asked for stay within two per
  // declared solver slot.  Credits are granted up to the worker's lease limit.
  void on_request(const std::string& identity, const proto::Request& request);
  // Leases a worker may hold at once: what it declared (two per solver slot), but at first
  // kInitialLeases, growing by two per stored result.  A peer that claims thousands of slots
  // and delivers nothing holds a handful of cells, not the job.
  static int lease_limit(const WorkerState& w);
  static constexpr int kInitialLeases = 4;

  // A registered worker whose lifetime ended by `now`; nullptr when none.
  WorkerState* first_expired(Clock::time_point now);
  // The earliest expiry of a registered worker.
  std::optional<Clock::time_point> next_expiry() const;
  // Unregisters; its cells in flight must have been released.
  void remove(const std::string& identity);

  // The workers with credits, in dispatch order.
  const std::set<std::string>& hungry() const { return hungry_; }
  // Spends one credit of the hungry worker at `it` and returns the next
  // hungry one; a worker leaves hungry() at zero credits.
  HungryIterator spend_credit(HungryIterator it);

  WorkerState& at(const std::string& identity) { return workers_.at(identity); }
  const std::map<std::string, WorkerState>& all() const { return workers_; }

 private:
  Clock::duration lifetime_;
  GroupCommit& out_;
  proto::Counters& counters_;
  std::map<std::string, WorkerState> workers_;
  std::set<std::string> hungry_;  // registered workers with credits > 0
  std::set<std::pair<Clock::time_point, std::string>> by_expiry_;
};

}  // namespace trajlut::coordinator
