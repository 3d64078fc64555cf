#pragma once
// SIGINT/SIGTERM for the long-running subcommands (`run`, `status --watch`): the handler
// only sets a flag (async-signal-safe); the command's loop polls it and shuts down cleanly.
namespace trajlut::cli {

// Installs the handlers (once); later calls are no-ops.
void install_stop_signals();
// True once SIGINT or SIGTERM arrived; stop_signal() says which (0 before).
bool stop_requested();
int stop_signal();

}  // namespace trajlut::cli
