// Replay control state.
#include "journal/ReplayController.hpp"

#include <cmath>
#include <cstdio>

#include "ops/EventFd.hpp"

namespace staff::transport {
namespace {

std::string speedText(double speed) {
  if (!std::isfinite(speed)) return "max";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", speed);
  return buf;
}

}  // namespace

const char* replayStateName(ReplayState s) {
  switch (s) {
    case ReplayState::kPlaying:
      return "playing";
    case ReplayState::kPaused:
      return "paused";
    case ReplayState::kFinished:
      return "finished";
  }
  return "unknown";
}

ReplayController::ReplayController(double speed, std::optional<core::Tt2000Ns> start,
                                   std::optional<core::Tt2000Ns> stop)
    : start_(start), stop_(stop), speed_(speed) {}

void ReplayController::wakeReadersLocked() const {
  for (const auto& s : slots_)
    if (s.wake) s.wake->signal();
}

ReplayControlResult ReplayController::pause(std::chrono::milliseconds holdWait) {
  std::unique_lock lock(mutex_);
  if (shutdown_) return {false, "the daemon is stopping", ""};
  const bool already = paused_;
  paused_ = true;
  wakeReadersLocked();
  changed_.notify_all();
  if (!changed_.wait_for(lock, holdWait, [&] { return busy_ == 0 || shutdown_; }))
    return {true, "",
            "paused; a worker was still inside an item after " + std::to_string(holdWait.count()) +
                " ms: it finishes that item, then holds"};
  return {true, "", already ? "already paused" : "paused: input and output held"};
}

ReplayControlResult ReplayController::resume() {
  std::lock_guard lock(mutex_);
  if (shutdown_) return {false, "the daemon is stopping", ""};
  const bool was = paused_;
  paused_ = false;
  wakeReadersLocked();
  changed_.notify_all();
  return {true, "",
          was ? "resumed at speed " + speedText(speed_) : "not paused: nothing to resume"};
}

ReplayControlResult ReplayController::setSpeed(double speed) {
  if (!(speed > 0.0))
    return {false, "speed must be a positive factor or max",
            "give a factor such as 1, 10, 0.5, or max"};
  std::lock_guard lock(mutex_);
  if (shutdown_) return {false, "the daemon is stopping", ""};
  speed_ = speed;
  ++speedRequests_;
  wakeReadersLocked();
  return {true, "", "speed " + speedText(speed) + (paused_ ? " (paused: applies at resume)" : "")};
}

ReplayControlResult ReplayController::seek(core::Tt2000Ns t, std::chrono::milliseconds applyWait) {
  const std::string when = core::formatUtcIso(t, 3);
  if (start_ && t < *start_)
    return {false,
            "seek to " + when + " is before the replay's --start " + core::formatUtcIso(*start_, 3),
            ""};
  if (stop_ && t >= *stop_)
    return {
        false,
        "seek to " + when + " is not before the replay's --stop " + core::formatUtcIso(*stop_, 3),
        ""};
  std::unique_lock lock(mutex_);
  if (shutdown_) return {false, "the daemon is stopping", ""};
  bool allFinished = !slots_.empty();
  for (const auto& s : slots_) {
    allFinished = allFinished && s.position.finished;
    if (!s.position.seekable && s.position.indexedUntil && t <= *s.position.indexedUntil)
      return {false,
              s.position.path +
                  " is not seekable (a FIFO or a device): a seek can only go forward, "
                  "past " +
                  core::formatUtcIso(*s.position.indexedUntil, 3),
              ""};
  }
  if (allFinished) return {false, "the replay's input has ended: nothing to seek in", ""};
  seekTarget_ = t;
  const std::uint64_t request = ++seekRequests_;
  wakeReadersLocked();
  const bool applied = changed_.wait_for(lock, applyWait, [&] {
    if (shutdown_) return true;
    for (const auto& s : slots_)
      if (!s.position.finished && s.seeksApplied < request) return false;
    return true;
  });
  std::string detail = "seek to " + when + ":";
  if (!applied) {
    detail += " requested; the reader applies it at its next read (" +
              std::string(paused_ ? "paused" : "held by the pipelines' back-pressure") + ")";
  } else {
    for (const auto& s : slots_)
      detail += " " + s.position.path +
                (s.seekSkipped ? " skipping forward from byte " : " read again from byte ") +
                std::to_string(s.seekFrom) + ";";
    detail.pop_back();
  }
  return {true, "", detail};
}

ReplayControlStatus ReplayController::status() const {
  std::lock_guard lock(mutex_);
  ReplayControlStatus s;
  s.speed = speed_;
  bool allFinished = !slots_.empty();
  for (const auto& slot : slots_) {
    s.inputs.push_back(slot.position);
    allFinished = allFinished && slot.position.finished;
  }
  s.state = allFinished ? ReplayState::kFinished
                        : (paused_ ? ReplayState::kPaused : ReplayState::kPlaying);
  return s;
}

bool ReplayController::paused() const {
  std::lock_guard lock(mutex_);
  return paused_ && !shutdown_;
}

void ReplayController::shutdown() {
  std::lock_guard lock(mutex_);
  shutdown_ = true;
  wakeReadersLocked();
  changed_.notify_all();
}

int ReplayController::addInput(const std::string& path, std::uint64_t fileSize, bool seekable,
                               const EventFd* wake) {
  std::lock_guard lock(mutex_);
  Slot s;
  s.position.path = path;
  s.position.fileSize = fileSize;
  s.position.seekable = seekable;
  s.wake = wake;
  s.seeksApplied = seekRequests_;
  slots_.push_back(s);
  return static_cast<int>(slots_.size()) - 1;
}

ReplayController::Command ReplayController::command() const {
  std::lock_guard lock(mutex_);
  return Command{paused_ && !shutdown_, speed_,      speedRequests_,
                 seekRequests_,         seekTarget_, shutdown_};
}

void ReplayController::seekApplied(int slot, std::uint64_t seekRequests, std::uint64_t fromOffset,
                                   bool skipping) {
  std::lock_guard lock(mutex_);
  Slot& s = slots_.at(static_cast<std::size_t>(slot));
  s.seeksApplied = seekRequests;
  s.seekFrom = fromOffset;
  s.seekSkipped = skipping;
  ++s.position.seeks;
  changed_.notify_all();
}

void ReplayController::report(int slot, const ReplayInputPosition& position) {
  std::lock_guard lock(mutex_);
  // The path, size, seekability and seek count are the slot's own (no string copied per packet).
  Slot& s = slots_.at(static_cast<std::size_t>(slot));
  const bool finishedBefore = s.position.finished;
  s.position.packetTime = position.packetTime;
  s.position.byteOffset = position.byteOffset;
  s.position.packets = position.packets;
  s.position.finished = position.finished;
  s.position.indexedUntil = position.indexedUntil;
  if (position.finished && !finishedBefore) changed_.notify_all();
}

void ReplayController::enterOutput() {
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] { return !paused_ || shutdown_; });
  ++busy_;
}

void ReplayController::leaveOutput() {
  std::lock_guard lock(mutex_);
  --busy_;
  if (busy_ == 0) changed_.notify_all();
}

}  // namespace staff::transport
