// staffd's live mode: ZeroMQ inputs, latency first, a full queue drops and counts (RunMode.hpp).
#pragma once

#include "daemon/RunMode.hpp"

namespace staff::transport {

// Stores the ZeroMQ packet sources of `inputs`. See RunMode for thread-safety.
class LiveMode final : public RunMode {
 public:
  std::string_view name() const override { return "live"; }
  v1::Mode headerMode() const override { return v1::LIVE; }
  void openSources(const DaemonConfig& config, Metrics& metrics, Logger& log) override;

  Backpressure backpressure() const override { return Backpressure::kDropAndCount; }
  void boundQueues(QueueBounds& bounds) const override { (void)bounds; }
  void tunePublisher(PublisherConfig& config) const override { (void)config; }

  calibration::DeconvolverLatency startLatency() const override {
    return calibration::DeconvolverLatency::kLow;
  }
  bool planAtStart() const override { return true; }
  bool cutBlocksPerItem() const override { return true; }
  bool prepareWhileIdle() const override { return true; }
  bool adaptLatencyToBacklog(bool journalled) const override { return !journalled; }
  bool idleFlushes() const override { return true; }
  bool journals() const override { return true; }
};

}  // namespace staff::transport
