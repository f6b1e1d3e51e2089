// What the parts of staffd (IngestStage, SpacecraftWorker, StatusReporter) share: the services
// built once at start, the run's identity, and the run's stop and failure state.
#pragma once

#include <atomic>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "config/DaemonCalibrations.hpp"
#include "config/DaemonConfig.hpp"
#include "daemon/DaemonQueues.hpp"
#include "daemon/MonitorMetrics.hpp"
#include "daemon/RunMode.hpp"
#include "daemon/TopicSequencer.hpp"
#include "journal/InputJournal.hpp"
#include "net/Publisher.hpp"
#include "ops/Log.hpp"
#include "ops/Metrics.hpp"

namespace staff::transport {

// How this start relates to the journal's previous run (live with journal.directory only).
struct JournalStart {
  bool recovering = false;                    // this start continues a run from the journal
  std::map<int, std::uint64_t> reprimeUntil;  // sc -> deterministic messages already published
  std::string newRunReason;                   // a new run: why (the RUN_START event)
};

// Stores the services (built by the Daemon's constructor, in this order: mode, log, metrics,
// publisher, journal) and the run state. Thread-safety: the services are thread-safe themselves
// (Logger, Metrics, Publisher, InputJournal, TopicSequencer, RunMode's queries); the other members
// are written before the threads start and only read afterwards, except the stop and failure state
// (atomics, a mutex) and the once-only reports.
class DaemonContext {
 public:
  DaemonContext() = default;
  // The mode first: its sources' threads (a ZAP handler counts refusals in metrics) end before
  // the services they use are destroyed (members would go in reverse order: metrics before mode).
  ~DaemonContext();
  DaemonContext(const DaemonContext&) = delete;
  DaemonContext& operator=(const DaemonContext&) = delete;

  DaemonConfig config;
  std::string version;                         // staff_build_info, the status message
  std::function<void(int sc)> beforeWorkItem;  // tests only (DaemonOptions::beforeWorkItem)

  std::unique_ptr<RunMode> mode;
  std::unique_ptr<Logger> log;
  std::unique_ptr<Metrics> metrics;
  std::unique_ptr<MonitorMetrics> monitorMetrics;  // the science monitors' series (in metrics)
  std::unique_ptr<Publisher> publisher;
  std::unique_ptr<InputJournal> journal;  // live mode with journal.directory only

  std::string runId;                // random, or the journal's run when it continues
  TopicSequencer sequencer;         // header.sequence of every topic
  DaemonCalibrations calibrations;  // per spacecraft, with their ids
  JournalStart journalStart;
  SteadyClock::time_point started = SteadyClock::now();

  std::atomic<bool> pipelinesReady{false};  // every worker has prepared its pipeline (run())
  static constexpr std::chrono::seconds kWarnEvery{10};  // rate limit of repetitive warnings

  // --- Stop and failure (any thread).
  bool stopping() const { return stopping_.load(); }
  // Stops the sources and runs the stop hooks (wakes the status thread); what was received is
  // then published as at SIGTERM.
  void requestStop();
  // The run's failure (the first one given is kept; run() then returns 1), then requestStop().
  void fail(const std::string& why);
  bool failed() const;
  // The failure given to fail(); read it after the threads ended.
  const std::string& failure() const { return failure_; }
  // Set before the threads start.
  void addStopHook(std::function<void()> hook) { stopHooks_.push_back(std::move(hook)); }

  // Runs one thread's body (docs/architecture.md, "Errors"): an exception does not reach
  // std::terminate; it is logged naming the thread (and the spacecraft when sc > 0), becomes the
  // daemon's failure and stops the daemon as stop() does, so what was received before it is
  // still published.
  void guarded(const char* thread, int sc, const std::function<void()>& body) noexcept;

  // Publishes as the run mode says (waits for room in replay).
  bool publish(std::string topic, std::string payload, const PublishTag& tag) {
    return mode->publish(*publisher, std::move(topic), std::move(payload), tag);
  }

  // The publisher's sender stopped on a socket error (sticky): logged once, /healthz 503.
  void checkPublisher();
  // The sticky journal write failure, reported once: the log, the metric and /healthz.
  void checkJournal();

  // The combined calibration id of the configuration in force (staff_build_info, the status
  // header): calibrations.combinedId at start, a reload's afterwards. Any thread.
  std::string calibrationId() const;
  void setCalibrationId(std::string id);

 private:
  std::atomic<bool> stopping_{false};
  mutable std::mutex failureMu_;                  // guards failure_
  std::string failure_;                           // why run() returns 1; empty: no failure
  std::vector<std::function<void()>> stopHooks_;  // requestStop() runs them (set before threads)
  std::atomic<bool> publisherFailureReported_{false};  // checkPublisher() logged it
  std::atomic<bool> journalFailureReported_{false};    // checkJournal() logged it
  mutable std::mutex calibrationIdMu_;                 // guards calibrationId_
  std::string calibrationId_;                          // set at start, then by a reload
};

}  // namespace staff::transport
