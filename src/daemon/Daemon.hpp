// staffd's composition: packet sources -> telemetry front end -> one calibration pipeline per
// spacecraft -> Protobuf messages -> the publisher; metrics throughout.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "config/DaemonConfig.hpp"
#include "config/ReplayOptions.hpp"
#include "telemetry/RawInputCheck.hpp"

namespace staff::transport {

struct DaemonOptions {
  DaemonConfig config;
  std::optional<std::string>
      replayFile;  // --replay FILE: mode REPLAY, back-pressure, exit at the end
  ReplayOptions replay;
  telemetry::RawInputPolicy inputPolicy;  // --replay: when its file is wrong input (exit 1)
  std::string version;                    // for staff_build_info and the status message
  // Tests only (fault injection): spacecraft `sc`'s worker calls it before each item of its queue;
  // what it throws stands for what a failing pipeline would throw.
  std::function<void(int sc)> beforeWorkItem;
  // SIGHUP (reload()): how the configuration is read again (staffd: the --config file with the
  // same --preset). Unset: loadDaemonConfig(config.path).
  std::function<DaemonConfig()> reloadConfig;
};

// Parts (src/daemon): RunMode (LiveMode / ReplayMode: every live/replay difference), IngestStage
// (input and decode threads), SpacecraftWorker (one per spacecraft), StatusReporter, sharing a
// DaemonContext.
// Threads (docs/architecture.md):
//   one input thread per packet source  -> raw queue (bounded)
//   the decode thread: TelemetryFrontEnd, reorder timeout, routing -> a queue per spacecraft
//   (bounded) one worker per spacecraft: SpacecraftPipeline + MessageBuilder -> Publisher (its own
//   sender thread) the status thread: staff.status every status_interval_s the control thread
//   (control.endpoint): ControlServer, answering `staff control`; in a replay its requests go to
//   the ReplayController, applied by the input thread and obeyed by the workers' output hold
//   (docs/operations.md, "Replay control")
// Live input never blocks: a full queue drops the packet and counts it (status, log). Replay waits
// instead, so nothing is dropped. stop() (any thread, or a signal handler through a flag) stops the
// sources; everything already received is then decoded, calibrated (segments flushed: edge
// outputs), published, and the publisher closed before run() returns.
class Daemon {
 public:
  explicit Daemon(DaemonOptions options);  // loads tables, binds every socket; throws on failure
  ~Daemon();
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  // Runs until stop() or the end of a replay file; returns the exit status: 0 clean, 1 when a
  // replay's file was wrong input (telemetry::rawInputProblem), a journal re-run failed or a thread
  // failed (an exception in a worker, the decode, an input or the status thread: logged as
  // thread_failed naming it and the spacecraft, then the daemon stops as stop() does); failure()
  // then says why. The publisher's socket failing does not stop it: /healthz answers 503.
  int run();
  const std::string& failure() const;
  // Thread-safe; also safe to call before run().
  void stop();
  // SIGHUP: re-reads and validates the configuration and its transfer-function tables (as a start
  // does). Valid: the new calibration of each spacecraft whose calibration id changes applies from
  // its next segment start (CALIBRATION_CHANGE events, staff_calibration_info follows); settings
  // that cannot change live are logged (reload_not_live) and left as they were. Invalid: logged
  // with the file and line (reload_failed), the daemon keeps its configuration. Counted in
  // staff_config_reloads_total. Thread-safe (one reload at a time); returns whether it was valid.
  // With journal.directory a changed calibration is not applied (a restart's re-run must
  // reproduce what was published): restart to apply it.
  bool reload();

  std::string outputEndpoint() const;
  std::string controlEndpoint() const;  // as bound; empty without control.endpoint
  std::vector<std::string> inputEndpoints() const;
  std::uint16_t metricsPort() const;
  const std::string& runId() const;
  std::string calibrationId() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace staff::transport
