#pragma once
// SIGTERM/SIGINT handling shared by the daemons' mains.
#include <pthread.h>

#include <csignal>

namespace trajlut::proto {

// Blocks (block=true) or unblocks SIGTERM and SIGINT in the calling thread.
// Blocked while a daemon's threads are created, so they inherit the mask and
// only the main thread ever runs the handler.
inline void mask_stop_signals(bool block) {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGINT);
  pthread_sigmask(block ? SIG_BLOCK : SIG_UNBLOCK, &set, nullptr);
}

}  // namespace trajlut::proto
