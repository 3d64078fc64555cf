#pragma once
// SIGTERM/SIGINT handling of the long-running programs: the daemons' mains
// and the CLI's long-running subcommands (`run`, `status --watch`).
#include <pthread.h>

#include <csignal>

namespace trajlut::daemon {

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

// A stop flag for a polling loop: the handler only records the signal
// (async-signal-safe); the loop polls stop_requested() and shuts down cleanly.
// Installs the handlers of SIGINT and SIGTERM (once); later calls are no-ops.
void install_stop_signals();
// True once SIGINT or SIGTERM arrived; stop_signal() says which (0 before).
bool stop_requested();
int stop_signal();

}  // namespace trajlut::daemon
