#pragma once
// The ZAP handler (RFC 27) of the CURVE ROUTER: accepts a CURVE peer whose
// public key is on the allow-list, refuses every other peer and mechanism.
// Answers on a thread of its own until request_stop().
#include <atomic>
#include <cstdint>
#include <set>
#include <string>
#include <thread>
#include <zmq.hpp>

namespace trajlut::coordinator {

class ZapHandler {
 public:
  // Reads the allow-list (trajlut/proto/curve_keys.h) and binds the ZAP
  // endpoint of `ctx`.  Construct it before a socket of `ctx` enables CURVE,
  // so that no handshake passes unchecked.
  ZapHandler(zmq::context_t& ctx, const std::string& allow_list_file);
  // Stops the thread and waits for it.
  ~ZapHandler();
  ZapHandler(const ZapHandler&) = delete;
  ZapHandler& operator=(const ZapHandler&) = delete;

  // Thread- and async-signal-safe; the thread sees it within its poll bound.
  void request_stop() { stop_.store(true); }
  // Handshakes refused so far.
  std::uint64_t refused() const { return refused_.load(); }

 private:
  void loop();

  std::set<std::string> allowed_keys_;  // binary 32-byte public keys
  zmq::socket_t socket_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> refused_{0};
  std::thread thread_;
};

}  // namespace trajlut::coordinator
