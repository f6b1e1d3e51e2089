// staffd --replay: one raw packet file, paced by ReplayOptions, lossless (RunMode.hpp).
#pragma once

#include <string>

#include "config/ReplayOptions.hpp"
#include "daemon/RunMode.hpp"
#include "telemetry/RawInputCheck.hpp"

namespace staff::transport {

class FileReplaySource;

// Stores the replay's file source (the only source; owned by RunMode::sources_) and its options.
// Pacing (speed, start, stop) is the source's: a control of a running replay (pause, resume, seek,
// speed) is wired here, through source(). See RunMode for thread-safety.
class ReplayMode final : public RunMode {
 public:
  ReplayMode(std::string file, ReplayOptions options, telemetry::RawInputPolicy inputPolicy);
  ~ReplayMode() override;

  std::string_view name() const override { return "replay"; }
  v1::Mode headerMode() const override { return v1::REPLAY; }
  // The file source, with progress lines to the log (packets, skipped octets) every 2 s.
  void openSources(const DaemonConfig& config, Metrics& metrics, Logger& log) override;
  // The source after openSources (else nullptr).
  FileReplaySource* source() const { return source_; }

  Backpressure backpressure() const override { return Backpressure::kWait; }
  // Back-pressure makes deep queues hold only packets read ahead of the workers: with the live
  // bounds a sustained 4-spacecraft HBR replay kept tens of MiB of decoded packets queued
  // (docs/performance.md, "Memory"). A few FFT blocks of read-ahead suffice.
  void boundQueues(QueueBounds& bounds) const override;
  // Lossless for subscribers too: a full subscriber slows the replay down (up to
  // output.replay_subscriber_wait_s per message) instead of missing data; queues capped.
  void tunePublisher(PublisherConfig& config) const override;

  calibration::DeconvolverLatency startLatency() const override {
    return calibration::DeconvolverLatency::kThroughput;
  }
  bool planAtStart() const override { return false; }
  bool cutBlocksPerItem() const override { return false; }
  bool prepareWhileIdle() const override { return false; }
  bool adaptLatencyToBacklog(bool journalled) const override {
    (void)journalled;
    return false;
  }
  bool idleFlushes() const override { return false; }
  bool journals() const override { return false; }

  // Wrong input is an error (issue 14 item 5): a file with no valid packet, cut mid-packet or
  // mostly garbage, or a read error; logged (replay_input_rejected) when it is the file's content.
  std::optional<std::string> inputProblem(std::uint64_t validPackets, Logger& log) const override;
  void addStopFields(Logger::Fields& fields) const override;

 private:
  std::string file_;                       // --replay FILE
  ReplayOptions options_;                  // speed, start, stop
  telemetry::RawInputPolicy inputPolicy_;  // when the file is wrong input
  FileReplaySource* source_ = nullptr;     // in sources_ once opened
};

}  // namespace staff::transport
