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

#include "telemetry/RawInputCheck.hpp"
#include "config/DaemonConfig.hpp"
#include "config/ReplayOptions.hpp"

namespace staff::transport {

struct DaemonOptions {
  DaemonConfig config;
  std::optional<std::string> replayFile;  // --replay FILE: mode REPLAY, back-pressure, exit at the end
  ReplayOptions replay;
  telemetry::RawInputPolicy inputPolicy;  // --replay: when its file is wrong input (exit 1)
  std::string version;                    // for staff_build_info and the status message
  // Tests only (fault injection): spacecraft `sc`'s worker calls it before each item of its queue;
  // what it throws stands for what a failing pipeline would throw.
  std::function<void(int sc)> beforeWorkItem;
};

// Parts (src/daemon): RunMode (LiveMode / ReplayMode: every live/replay difference), IngestStage
// (input and decode threads), SpacecraftWorker (one per spacecraft), StatusReporter, sharing a
// DaemonContext.
// Threads (docs/architecture.md):
//   one input thread per packet source  -> raw queue (bounded)
//   the decode thread: TelemetryFrontEnd, reorder timeout, routing -> a queue per spacecraft (bounded)
//   one worker per spacecraft: SpacecraftPipeline + MessageBuilder -> Publisher (its own sender thread)
//   the status thread: staff.status every status_interval_s
// Live input never blocks: a full queue drops the packet and counts it (status, log). Replay waits
// instead, so nothing is dropped. stop() (any thread, or a signal handler through a flag) stops the
// sources; everything already received is then decoded, calibrated (segments flushed: edge outputs),
// published, and the publisher closed before run() returns.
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

  std::string outputEndpoint() const;
  std::vector<std::string> inputEndpoints() const;
  std::uint16_t metricsPort() const;
  const std::string& runId() const;
  std::string calibrationId() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace staff::transport
