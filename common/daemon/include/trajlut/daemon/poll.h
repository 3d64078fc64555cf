#pragma once
// zmq::poll that treats EINTR (a signal arrived, e.g. SIGTERM whose handler
// sets the stop flag) as "nothing ready" instead of throwing.
#include <cerrno>
#include <chrono>
#include <zmq.hpp>

namespace trajlut::daemon {

inline int poll_eintr_safe(zmq::pollitem_t* items, std::size_t n, std::chrono::milliseconds timeout) {
  try {
    return zmq::poll(items, n, timeout);
  } catch (const zmq::error_t& e) {
    if (e.num() == EINTR) return 0;
    throw;
  }
}

}  // namespace trajlut::daemon
