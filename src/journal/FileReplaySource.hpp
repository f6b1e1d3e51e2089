// Recorded input: a raw packet file (ICD 1) replayed at X times its own pace, or as fast as
// possible.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <istream>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "config/ReplayOptions.hpp"
#include "journal/ReplayPacer.hpp"
#include "journal/ReplayTimeIndex.hpp"
#include "net/PacketSource.hpp"
#include "ops/EventFd.hpp"
#include "telemetry/RawFileReader.hpp"
#include "telemetry/RawInputCheck.hpp"

namespace staff::transport {

class ReplayController;

struct ReplayProgress {
  std::uint64_t bytesRead =
      0;                       // file offset after the last packet returned (or skipped), this pass
  std::uint64_t fileSize = 0;  // 0 for a FIFO or a device
  std::uint64_t skippedBytes = 0;  // octets that belonged to no packet so far (all passes)
  std::uint64_t packets = 0;       // packets returned so far (all passes)
  std::uint64_t outOfBounds = 0;   // packets left out by --start/--stop or skipped by a seek
  std::uint64_t loops = 0;         // completed passes that started again (LoopMode::kLoop)
  bool finished = false;           // the end of the input: no more packets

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
// inside unless a start bound is given). The file is read through poll(2) with the stop EventFd,
// so stop() ends a read that waits (a FIFO with no data) or skips (an endless input that holds no
// packet) as well as a paced wait; an input with no packet in its first RawInputPolicy::kSniffBytes
// ends there. next() must be called from one thread; stop() and done() from any thread and stop()
// from a signal handler. The progress callback runs on the thread calling next(): after packets,
// and while the reader skips octets (with skippedBytes growing), at most once per interval.
// Under a ReplayController (setController): next() applies its requests before each packet and
// wakes for them (its own EventFd): a pause holds the schedule where it stands (no packet handed
// on; resume goes on from there, without a burst), a speed change re-anchors the pacer, and a seek
// to T goes back (seekable file) to the byte offset the time index gives, or skips forward, then
// hands on from the first packet whose trusted time is >= T (packets without one are skipped
// until then), with the pacer re-anchored there; seekEpoch() counts the seeks applied, so that the
// caller can tell the packets after a seek from those before (a new segment).
class FileReplaySource final : public PacketSource {
 public:
  // Throws std::runtime_error when the file cannot be opened, core::ConfigError for bad options.
  FileReplaySource(const std::string& path, const ReplayOptions& options,
                   ReplayProgressCallback progress = {});
  ~FileReplaySource() override;
  FileReplaySource(const FileReplaySource&) = delete;
  FileReplaySource& operator=(const FileReplaySource&) = delete;

  bool next(std::vector<std::uint8_t>& packet, int timeoutMs) override;
  void stop() override { stopFd_.signal(); }
  bool done() const override;

  ReplayProgress progress() const { return progress_; }
  // Joins `controller` (before the first next(); not owned, outlives this source).
  void setController(ReplayController* controller);
  // Seeks applied so far; read on the thread calling next(), after it returned a packet: that
  // packet is the first after the latest seek when the count changed.
  std::uint64_t seekEpoch() const { return seekEpoch_; }
  // The time index built so far (thread calling next()).
  const ReplayTimeIndex& timeIndex() const { return index_; }
  // Reader statistics summed over every pass.
  telemetry::RawReadStats readStats() const;
  bool inputError() const { return inputError_; }
  // What was read, for telemetry::rawInputProblem; validPackets counts the packets whose header and
  // CRC check (a caller with a decoder replaces it by its accepted packets).
  telemetry::RawInputReport inputReport() const;

 private:
  bool readAhead();  // loads the next in-bounds packet into pending_; false at the end
  bool inBounds(const std::optional<core::Tt2000Ns>& trusted);
  void report(bool force);
  void applyControl();  // the controller's requests (thread calling next())
  // Returns the offset reading goes on from; `skipping`: forward from there (else read again).
  std::uint64_t applySeek(core::Tt2000Ns t, bool& skipping);
  void newReader(std::uint64_t offset);  // a RawFileReader from `offset` (stats carried over)
  void reportPosition();                 // to the controller

  class PolledFile;  // the file's descriptor read through poll(2) with stopFd_, as a streambuf

  std::string path_;
  ReplayOptions options_;
  ReplayProgressCallback callback_;
  EventFd stopFd_;
  std::unique_ptr<PolledFile> file_;                  // the open file
  std::unique_ptr<std::istream> in_;                  // over file_
  std::unique_ptr<telemetry::RawFileReader> reader_;  // over in_, one per pass
  telemetry::RawReadStats previousPasses_;            // reader stats of the passes before this one
  ReplayPacer pacer_;
  std::vector<std::uint8_t> pending_;  // the packet read ahead
  bool havePending_ = false;
  std::uint64_t pendingEnd_ = 0;                 // file offset just after pending_
  ReplayPacer::Clock::time_point pendingDue_{};  // when pending_ is due
  std::optional<core::Tt2000Ns> lastTrusted_;    // last trusted packet time (for bounds)
  std::uint64_t packetsThisPass_ = 0;            // in-bounds packets of the current pass
  std::uint64_t validPackets_ = 0;  // packets with an intact header and CRC (all passes)
  bool interrupted_ = false;        // stop() ended the input before its end
  std::atomic<bool> finished_{false};
  bool inputError_ = false;
  ReplayProgress progress_;
  ReplayPacer::Clock::time_point lastReport_{};
  // Replay control (setController):
  ReplayController* controller_ = nullptr;
  int slot_ = -1;                              // this input's slot in controller_
  EventFd controlFd_;                          // signalled by controller_ on a request
  bool seekable_ = false;                      // a regular file
  std::uint64_t speedRequests_ = 0;            // controller_'s speed requests applied
  std::uint64_t seekRequests_ = 0;             // controller_'s seek requests applied
  std::uint64_t seekEpoch_ = 0;                // seeks applied
  bool holding_ = false;                       // paused: nothing handed on
  core::Tt2000Ns heldAt_ = 0;                  // the pacer's position when the pause began
  std::optional<core::Tt2000Ns> seekFloor_;    // skipping to the first packet of this time or later
  std::optional<core::Tt2000Ns> pendingTime_;  // pending_'s trusted time
  std::optional<core::Tt2000Ns> handedTime_;   // trusted time of the last packet handed on
  std::uint64_t readerBase_ = 0;               // file offset where reader_ started
  std::vector<std::uint8_t> firstHead_;  // the first reader's head (inputReport), once replaced
  ReplayTimeIndex index_;                // packet times to offsets, as read
};

}  // namespace staff::transport
