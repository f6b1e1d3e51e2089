// SIGINT/SIGTERM handling for the long-running subcommands: the handler only sets a flag that the
// command's loop polls (every few hundred milliseconds).
#pragma once

namespace staff::cli {

// Installs handlers for SIGINT and SIGTERM (SA_RESTART off, so blocking calls return EINTR).
void installStopSignals();
// True once SIGINT or SIGTERM arrived.
bool stopRequested();
// The signal that asked to stop (0: none).
int stopSignal();
// Installs a handler for SIGHUP (staffd: reload the configuration) that only counts it.
void installReloadSignal();
// Whether SIGHUP arrived since the last call (several count as one).
bool takeReloadRequest();

}  // namespace staff::cli
