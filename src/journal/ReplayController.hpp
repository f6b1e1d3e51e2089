// Replay control (docs/operations.md, "Replay control"): pause, resume, seek and speed of a running
// file replay, and where it stands, from any thread (staffd's control socket).
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "core/Time.hpp"

namespace staff::transport {

class EventFd;

enum class ReplayState : std::uint8_t { kPlaying, kPaused, kFinished };
const char* replayStateName(ReplayState s);

// Where one replayed file's reader stands.
struct ReplayInputPosition {
  std::string path;
  std::optional<core::Tt2000Ns> packetTime;    // the last packet handed on with a trusted time
  std::uint64_t byteOffset = 0;                // file offset just after the last packet handed on
  std::uint64_t fileSize = 0;                  // 0 for a FIFO or a device
  std::uint64_t packets = 0;                   // packets handed on
  std::uint64_t seeks = 0;                     // seeks applied
  bool finished = false;                       // read to its end (or to --stop)
  bool seekable = false;                       // a regular file: a seek may go back
  std::optional<core::Tt2000Ns> indexedUntil;  // seeks to here or earlier go back by the index
};

struct ReplayControlStatus {
  ReplayState state = ReplayState::kPlaying;
  double speed = 1.0;  // X times the recorded rate; infinity: as fast as possible
  std::vector<ReplayInputPosition> inputs;
};

// What a control request did: ok, or the error (what was wrong and how to fix it), and in words.
struct ReplayControlResult {
  bool ok = true;
  std::string error;
  std::string detail;
};

// The replay's control state, shared by the control thread (the requests), each file's reading
// thread (FileReplaySource::next applies them) and the spacecraft workers (the output hold).
// Stores, under one mutex: paused, the speed and a seek target with their request counters, each
// input's position as its reader last reported it, the number of workers inside an item, and the
// shutdown flag. The readers are woken through their own EventFd (registered here) when a request
// changes something. Pause holds the output, not only the input: the workers call
// enterOutput()/leaveOutput() around each queued item, enterOutput() waits while paused, and
// pause() returns once no worker is inside an item, so that nothing is calibrated or published
// from then until resume() (the read-ahead in the queues waits there, at any speed). A seek is
// applied by each reader at its next read: seek() waits (a bounded time) until they did, to say
// where they went. shutdown() (the daemon stopping) releases every wait for good.
// Thread-safety: every method from any thread.
class ReplayController {
 public:
  // Seeks outside [start, stop) are refused when bounds are given (staffd --start/--stop).
  explicit ReplayController(double speed, std::optional<core::Tt2000Ns> start = std::nullopt,
                            std::optional<core::Tt2000Ns> stop = std::nullopt);

  // --- control side
  // Holds the replay; waits up to `holdWait` for the workers to finish the item they are in.
  ReplayControlResult pause(std::chrono::milliseconds holdWait = std::chrono::seconds(2));
  ReplayControlResult resume();
  // Every input goes to the first packet of time >= t (a new segment per spacecraft); waits up to
  // `applyWait` for the readers to apply it.
  ReplayControlResult seek(core::Tt2000Ns t,
                           std::chrono::milliseconds applyWait = std::chrono::seconds(2));
  // X times the recorded rate (> 0); infinity: as fast as possible.
  ReplayControlResult setSpeed(double speed);
  ReplayControlStatus status() const;
  bool paused() const;
  // The daemon stops: nothing waits any more (paused readers and workers go on, and end).
  void shutdown();

  // --- reader side (FileReplaySource)
  // A reader joins; `wake` is signalled whenever a request changes something. Returns its slot.
  int addInput(const std::string& path, std::uint64_t fileSize, bool seekable, const EventFd* wake);
  struct Command {
    bool paused = false;
    double speed = 1.0;
    std::uint64_t speedRequests = 0;  // changes when the speed was set
    std::uint64_t seekRequests = 0;   // changes when a seek was asked
    core::Tt2000Ns seekTarget = 0;    // the latest seek's time
    bool shutdown = false;
  };
  Command command() const;
  // The reader applied the seeks up to `seekRequests`, reading on from `fromOffset`: again from
  // there by the time index (`skipping` false), or skipping forward from there.
  void seekApplied(int slot, std::uint64_t seekRequests, std::uint64_t fromOffset, bool skipping);
  // The reader's position (after each packet handed on, and at its end): packetTime, byteOffset,
  // packets, finished and indexedUntil are taken; the rest is the slot's (addInput, seekApplied).
  void report(int slot, const ReplayInputPosition& position);

  // --- output side (the spacecraft workers, around each item of their queue)
  void enterOutput();  // waits while paused
  void leaveOutput();

 private:
  void wakeReadersLocked() const;

  struct Slot {
    ReplayInputPosition position;
    const EventFd* wake = nullptr;
    std::uint64_t seeksApplied = 0;  // seek requests this reader has applied
    std::uint64_t seekFrom = 0;      // the offset the last applied seek read on from
    bool seekSkipped = false;        // ... skipping forward (else again by the index)
  };
  const std::optional<core::Tt2000Ns> start_, stop_;  // the replay's bounds
  mutable std::mutex mutex_;                          // guards everything below
  std::condition_variable changed_;                   // paused, busy_, seeks applied, shutdown
  bool paused_ = false;
  double speed_ = 1.0;
  std::uint64_t speedRequests_ = 0;
  std::uint64_t seekRequests_ = 0;
  core::Tt2000Ns seekTarget_ = 0;
  bool shutdown_ = false;
  int busy_ = 0;             // workers inside an item
  std::vector<Slot> slots_;  // one per input file
};

}  // namespace staff::transport
