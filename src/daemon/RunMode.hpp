// What differs between a live staffd and staffd --replay, in one policy object: where packets come
// from (and, for a replay, its pacing), whether a full queue drops or waits, how the pipelines run.
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "calibration/DeconvolverOptions.hpp"
#include "config/DaemonConfig.hpp"
#include "net/PacketSource.hpp"
#include "net/Publisher.hpp"
#include "ops/Log.hpp"
#include "staff/v1/messages.pb.h"

namespace staff::transport {

class Metrics;

// What a producer does when the queue ahead is full.
enum class Backpressure : std::uint8_t {
  kDropAndCount,  // live: never block the input; the packet is dropped and counted
  kWait,          // replay: wait for room, nothing is dropped (the replay slows down)
};

// Item bounds of the daemon's queues (the octet bounds come from the configuration).
struct QueueBounds {
  std::size_t rawPackets = 65536;  // input threads -> decode thread
  std::size_t workItems = 0;       // decode thread -> each worker (queues.packets_per_spacecraft)
};

// Stores the packet sources of the run (opened by openSources, stopped by stopSources) and, in a
// subclass, what the mode needs for them (ReplayMode: the file source and its pacing). The policy
// queries are constant after construction and safe from any thread; openSources is called once
// before the threads start; stopSources is thread-safe (PacketSource::stop is).
//   LiveMode:   ZeroMQ inputs, low latency, drops counted, idle flush, journal (LiveMode.hpp)
//   ReplayMode: one file, paced by ReplayOptions, lossless, throughput blocks (ReplayMode.hpp)
class RunMode {
 public:
  virtual ~RunMode() = default;

  virtual std::string_view name() const = 0;  // "live" / "replay" (log lines, systemd STATUS=)
  virtual v1::Mode headerMode() const = 0;    // header.mode of every message

  // --- Input. The sources are this mode's: a control of the replay (pause, seek, speed) goes
  // through ReplayMode, which owns the file source and its pacing.
  virtual void openSources(const DaemonConfig& config, Metrics& metrics, Logger& log) = 0;
  const std::vector<std::unique_ptr<PacketSource>>& sources() const { return sources_; }
  const std::vector<std::string>& inputEndpoints() const { return inputEndpoints_; }
  void stopSources() {
    for (auto& s : sources_) s->stop();
  }

  // --- Queues and output.
  virtual Backpressure backpressure() const = 0;
  virtual void boundQueues(QueueBounds& bounds) const = 0;
  virtual void tunePublisher(PublisherConfig& config) const = 0;
  // Publishes through the publisher as backpressure() says: waiting for room, or not (a full
  // queue drops and counts).
  bool publish(Publisher& publisher, std::string topic, std::string payload,
               const PublishTag& tag) const {
    return backpressure() == Backpressure::kWait
               ? publisher.publishWaiting(std::move(topic), std::move(payload), tag)
               : publisher.publish(std::move(topic), std::move(payload), tag);
  }

  // --- Pipelines (SpacecraftWorker).
  virtual calibration::DeconvolverLatency startLatency() const = 0;
  // FFTW planning of every deconvolver before the daemon reports ready (else at first use).
  virtual bool planAtStart() const = 0;
  // Waveform blocks are closed after each packet's output, so that no sample waits for a block to
  // fill (else blocks fill to output.block_seconds).
  virtual bool cutBlocksPerItem() const = 0;
  // With the queue empty, the next packet's deconvolver block is prepared ahead of its arrival.
  virtual bool prepareWhileIdle() const = 0;
  // The deconvolver latency follows the backlog (full FFT blocks while packets wait). Not with a
  // journal, whose restart re-prime needs repeatable block boundaries (docs/journal.md).
  virtual bool adaptLatencyToBacklog(bool journalled) const = 0;

  // --- Decode thread.
  // tracker.idle_flush_s applies (end of a pass).
  virtual bool idleFlushes() const = 0;
  // journal.directory applies (restart recovery).
  virtual bool journals() const = 0;

  // --- End of the run, after everything was published.
  // Why the run's input was wrong (run() then returns 1), given the packets the front end accepted.
  virtual std::optional<std::string> inputProblem(std::uint64_t validPackets, Logger& log) const {
    (void)validPackets;
    (void)log;
    return std::nullopt;
  }
  // Fields of this mode for the "stop" log line.
  virtual void addStopFields(Logger::Fields& fields) const { (void)fields; }

 protected:
  std::vector<std::unique_ptr<PacketSource>> sources_;  // opened by openSources
  std::vector<std::string> inputEndpoints_;             // one per source, for logs and tests
};

}  // namespace staff::transport
