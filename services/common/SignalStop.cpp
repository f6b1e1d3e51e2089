// Stop flag set by SIGINT/SIGTERM.
#include "common/SignalStop.hpp"

#include <atomic>
#include <csignal>

namespace staff::cli {
namespace {

// Written by the handler, read by any thread. A lock-free atomic, not volatile sig_atomic_t: the
// reader is another thread (staffd's watcher), and a volatile object shared between threads is a
// data race (ThreadSanitizer reported it); a lock-free atomic is also async-signal-safe.
std::atomic<int> gStopSignal{0};
static_assert(std::atomic<int>::is_always_lock_free, "the signal handler needs a lock-free atomic");

extern "C" void onStopSignal(int sig) {
  gStopSignal.store(sig, std::memory_order_relaxed);
}

std::atomic<int> gReloads{0};  // SIGHUPs not yet taken (lock-free, as gStopSignal)
extern "C" void onReloadSignal(int) {
  gReloads.fetch_add(1, std::memory_order_relaxed);
}

}  // namespace

void installStopSignals() {
  struct sigaction sa {};
  sa.sa_handler = onStopSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

void installReloadSignal() {
  struct sigaction sa {};
  sa.sa_handler = onReloadSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;  // a reload interrupts nothing
  sigaction(SIGHUP, &sa, nullptr);
}

bool takeReloadRequest() {
  return gReloads.exchange(0, std::memory_order_relaxed) > 0;
}

bool stopRequested() {
  return gStopSignal.load(std::memory_order_relaxed) != 0;
}
int stopSignal() {
  return gStopSignal.load(std::memory_order_relaxed);
}

}  // namespace staff::cli
