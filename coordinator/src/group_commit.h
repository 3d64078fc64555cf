#pragma once
// The event loop's group commit.  Every write of one poll iteration (results,
// leases, losses, job states) goes into one BEGIN IMMEDIATE transaction, and
// every outgoing message of the iteration waits in the outbox until that
// transaction has committed: a RESULT_ACK is never sent before its result is
// durable, nor a CELL before its lease (and attempt number) is.  One fsync per
// iteration instead of one per result and one per dispatch.
#include <optional>
#include <string>
#include <utility>
#include <vector>
#include <zmq.hpp>

#include "job_grid.h"
#include "trajlut/proto/wire.h"

namespace trajlut::coordinator {

class GroupCommit {
 public:
  explicit GroupCommit(Store& store) : store_(store) {}

  // The store for reads and for writes that are their own transaction.
  Store& store() { return store_; }
  // The store inside the iteration's transaction, opened on its first write.
  Store& write();
  // Ends the iteration's transaction, if one is open.
  void commit();

  // Queues; flush() sends after the iteration's commit.  All replies wait,
  // not only acknowledgements, so each peer sees its replies in order.
  void send(const std::string& identity, proto::Envelope& env);
  void send_error(const std::string& identity, proto::ErrorCode code, const std::string& reason);
  // Commits (durable first), then sends every queued message on `router`.
  void flush(zmq::socket_t& router);

 private:
  Store& store_;
  std::optional<Store::Transaction> batch_;
  std::vector<std::pair<std::string, std::string>> outbox_;  // (identity, encoded envelope)
};

}  // namespace trajlut::coordinator
