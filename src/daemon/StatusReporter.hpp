// What staffd tells the outside about itself while it runs: the staff.status message every
// output.status_interval_s, systemd's notifications (READY, STOPPING, WATCHDOG, STATUS), the
// queue and memory metrics, publisher drops and failures.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <map>
#include <mutex>
#include <string>

#include "daemon/DaemonContext.hpp"
#include "daemon/DaemonQueues.hpp"
#include "daemon/IngestStage.hpp"
#include "ops/SystemdNotify.hpp"
#include "staff/v1/messages.pb.h"

namespace staff::transport {

// Stores the systemd notifier, the status thread's wake-up (a condition variable), the drops
// already logged per topic and the queues' peak since the last malloc_trim.
// Threads: threadMain() is the status thread (dropsLogged_, trimPeakBytes_ are its own); status(),
// statusLine(), notifyReady(), notifyStopping(), wake() and setInputDone() are thread-safe (the
// counters they read are atomics or snapshots under locks).
class StatusReporter {
 public:
  StatusReporter(DaemonContext& ctx, IngestStage& ingest,
                 std::map<int, SpacecraftChannel*> channels);

  // The status thread: until stopping or setInputDone().
  void threadMain();
  // Wakes the status thread (to see a stop).
  void wake();
  // Every input thread ended and everything was published: the status thread ends.
  void setInputDone();

  // One staff.status message (header.sequence taken from the run's sequencer).
  v1::Status status();
  // Publishes status() (the tag: valid for the journal's checkpoint when `tagged`).
  v1::Status publishStatus(bool tagged);
  // systemd's STATUS= line (`systemctl status staffd`).
  std::string statusLine();
  // READY=1 with the status line; logs a warning when not delivered.
  void notifyReady();
  // STOPPING=1, once: at stop() or at the end of a replay's input, whichever comes first.
  void notifyStopping();
  bool stoppingNotified() const { return stoppingNotified_.load(); }

 private:
  void logPublishDrops();
  void watchMemory();

  DaemonContext& ctx_;
  IngestStage& ingest_;
  std::map<int, SpacecraftChannel*> channels_;  // configured sc -> its channel (not owned)
  SystemdNotifier notifier_;                    // Type=notify: READY, STOPPING, WATCHDOG, STATUS
  std::atomic<bool> stoppingNotified_{false};
  std::atomic<bool> inputDone_{false};
  std::mutex mu_;  // with cv_: the status thread's wait
  std::condition_variable cv_;
  std::map<std::string, std::uint64_t> dropsLogged_;  // topic -> publish drops already logged
  std::size_t trimPeakBytes_ = 0;  // the queues' largest total since the last malloc_trim
};

}  // namespace staff::transport
