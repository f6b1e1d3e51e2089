// The replay schedule: packet times (their own CUC time) to wall-clock instants at X times real
// time.
#pragma once

#include <chrono>
#include <cstdint>
#include <limits>

#include "core/Time.hpp"

namespace staff::transport {

// Stores the anchor (wall instant, stream time) and the latest stream time seen. A packet of time t
// is due at wallAnchor + (max(t, latest) - streamAnchor) / speed: packets of the three kinds
// (science, sun pulse, attitude) interleave on one clock, a packet slightly earlier than one
// already released goes at once, and due instants never decrease. A jump forward longer than
// maxGap is shortened to maxGap by moving the stream anchor; a jump backwards by more than
// kReanchorBackwardNs (a file with an older recording appended, a loop) re-anchors at `now`.
// Pure function of its inputs (the clock is passed in), so tests need no sleeping.
// Replay control (ReplayController) changes the speed and holds the schedule: both re-anchor at
// the stream time the schedule had reached, so that the pace changes from there without a burst
// or a stall. Not thread-safe.
class ReplayPacer {
 public:
  using Clock = std::chrono::steady_clock;
  static constexpr std::int64_t kReanchorBackwardNs = 10 * core::kNsPerSecond;

  explicit ReplayPacer(double speed, double maxGapS = 0.0);

  // When the packet of stream time `t` is due; the first call after construction or reset()
  // anchors the schedule: that packet is due at `now`.
  Clock::time_point due(core::Tt2000Ns t, Clock::time_point now);
  void reset() { anchored_ = false; }
  bool paced() const { return paced_; }
  double speed() const { return paced_ ? speed_ : kMaxSpeedFactor; }

  // The stream time the schedule has reached at `now`: streamAnchor + (now - wallAnchor) * speed,
  // at most the latest time seen (a packet is not due before its time is reached). Unanchored or
  // unpaced: the latest time seen.
  core::Tt2000Ns position(Clock::time_point now) const;
  // From `now` on, X times real time (std::numeric_limits<double>::infinity(): as fast as
  // possible), continuing from position(now).
  void setSpeed(double speed, Clock::time_point now);
  // The schedule continues from stream time `t` at `now` (a resume after a pause: t is the
  // position() at the pause, so the wait of the pause does not turn into a burst).
  void reanchor(core::Tt2000Ns t, Clock::time_point now);

  static constexpr double kMaxSpeedFactor = std::numeric_limits<double>::infinity();

 private:
  double speed_;           // X times real time (finite)
  bool paced_;             // false for the maximum speed: everything is due at once
  std::int64_t maxGapNs_;  // 0 = keep gaps
  bool anchored_ = false;
  Clock::time_point wallAnchor_{};   // wall instant of streamAnchor_
  core::Tt2000Ns streamAnchor_ = 0;  // stream time released at wallAnchor_
  core::Tt2000Ns latest_ = 0;        // latest stream time seen since the anchor
};

}  // namespace staff::transport
