// Recorded input: a raw packet file (ICD 1) replayed at X times its own pace, or as fast as possible.
#pragma once

#include <atomic>
#include <cstdint>
#include <fstream>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "telemetry/RawFileReader.hpp"
#include "transport/EventFd.hpp"
#include "transport/PacketSource.hpp"
#include "transport/ReplayOptions.hpp"
#include "transport/ReplayPacer.hpp"

namespace staff::transport {

struct ReplayProgress {
  std::uint64_t bytesRead = 0;        // file offset after the last packet returned (or skipped), this pass
  std::uint64_t fileSize = 0;
  std::uint64_t packets = 0;          // packets returned so far (all passes)
  std::uint64_t outOfBounds = 0;      // packets left out by --start/--stop (all passes)
  std::uint64_t loops = 0;            // completed passes that started again (LoopMode::kLoop)
  bool finished = false;              // the end of the input: no more packets

  double fraction() const {
    return fileSize == 0 ? 1.0 : static_cast<double>(bytesRead) / static_cast<double>(fileSize);
  }
};

using ReplayProgressCallback = std::function<void(const ReplayProgress&)>;

// The time a packet is paced and bounded by: its CUC time (secondary header) when the packet's
// fixed header fields, length and CRC check; nullopt otherwise (a damaged packet's time cannot be
// trusted, so it neither moves the schedule nor decides a bound).
std::optional<core::Tt2000Ns> trustedPacketTime(std::span<const std::uint8_t> packet);

// Stores the open file, a RawFileReader over it, the pacer, one packet read ahead, counters and a
// stop EventFd. Every candidate packet the reader yields is returned (damaged ones too: the
// telemetry front end counts their rejection), except those outside [start, stop): a packet
// without a trusted time takes the last trusted time seen for that test (before any, it is
// inside unless a start bound is given). next() must be called from one thread; stop() and
// done() from any thread and stop() from a signal handler. The progress callback runs on the
// thread calling next().
class FileReplaySource final : public PacketSource {
 public:
  // Throws std::runtime_error when the file cannot be opened, core::ConfigError for bad options.
  FileReplaySource(const std::string& path, const ReplayOptions& options,
                   ReplayProgressCallback progress = {});

  bool next(std::vector<std::uint8_t>& packet, int timeoutMs) override;
  void stop() override { stopFd_.signal(); }
  bool done() const override;

  ReplayProgress progress() const { return progress_; }
  // Reader statistics summed over every pass.
  telemetry::RawReadStats readStats() const;
  bool inputError() const { return inputError_; }

 private:
  bool readAhead();  // loads the next in-bounds packet into pending_; false at the end
  bool inBounds(const std::optional<core::Tt2000Ns>& trusted);
  void report(bool force);

  std::string path_;
  ReplayOptions options_;
  ReplayProgressCallback callback_;
  std::ifstream in_;                                 // the file
  std::unique_ptr<telemetry::RawFileReader> reader_; // over in_, one per pass
  telemetry::RawReadStats previousPasses_;           // reader stats of the passes before this one
  ReplayPacer pacer_;
  EventFd stopFd_;
  std::vector<std::uint8_t> pending_;                // the packet read ahead
  bool havePending_ = false;
  std::uint64_t pendingEnd_ = 0;                     // file offset just after pending_
  ReplayPacer::Clock::time_point pendingDue_{};      // when pending_ is due
  std::optional<core::Tt2000Ns> lastTrusted_;        // last trusted packet time (for bounds)
  std::uint64_t packetsThisPass_ = 0;                // in-bounds packets of the current pass
  std::atomic<bool> finished_{false};
  bool inputError_ = false;
  ReplayProgress progress_;
  ReplayPacer::Clock::time_point lastReport_{};
};

}  // namespace staff::transport
