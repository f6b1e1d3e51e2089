// Stop flag set by SIGINT/SIGTERM.
#include "common/SignalStop.hpp"

#include <csignal>

namespace staff::cli {
namespace {

volatile std::sig_atomic_t gStopSignal = 0;  // written by the handler only

extern "C" void onStopSignal(int sig) { gStopSignal = sig; }

}  // namespace

void installStopSignals() {
  struct sigaction sa {};
  sa.sa_handler = onStopSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool stopRequested() { return gStopSignal != 0; }
int stopSignal() { return static_cast<int>(gStopSignal); }

}  // namespace staff::cli
