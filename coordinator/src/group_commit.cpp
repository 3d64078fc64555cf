#include "group_commit.h"

#include <array>
#include <zmq_addon.hpp>

namespace trajlut::coordinator {

Store& GroupCommit::write() {
  if (!batch_) batch_.emplace(store_);
  return store_;
}

void GroupCommit::commit() {
  if (!batch_) return;
  batch_->commit();
  batch_.reset();
}

void GroupCommit::send(const std::string& identity, proto::Envelope& env) {
  outbox_.emplace_back(identity, proto::encode(env));
}

void GroupCommit::send_error(const std::string& identity, proto::ErrorCode code,
                             const std::string& reason) {
  proto::Envelope env = proto::make_error(code, reason);
  send(identity, env);
}

void GroupCommit::flush(zmq::socket_t& router) {
  commit();
  for (const auto& [identity, bytes] : outbox_) {
    std::array<zmq::const_buffer, 2> parts{zmq::buffer(identity), zmq::buffer(bytes)};
    // ROUTER without ROUTER_MANDATORY drops messages to vanished peers: fine,
    // a vanished worker is found by its expiry.
    zmq::send_multipart(router, parts, zmq::send_flags::dontwait);
  }
  outbox_.clear();
}

}  // namespace trajlut::coordinator
