// Replay schedule.
#include "journal/ReplayPacer.hpp"

#include <cmath>

namespace staff::transport {

ReplayPacer::ReplayPacer(double speed, double maxGapS)
    : speed_(std::isfinite(speed) ? speed : 1.0),
      paced_(std::isfinite(speed)),
      maxGapNs_(static_cast<std::int64_t>(std::llround(maxGapS * 1e9))) {}

ReplayPacer::Clock::time_point ReplayPacer::due(core::Tt2000Ns t, Clock::time_point now) {
  if (!paced_) return now;
  if (!anchored_ || t < latest_ - kReanchorBackwardNs) {
    anchored_ = true;
    wallAnchor_ = now;
    streamAnchor_ = t;
    latest_ = t;
    return now;
  }
  if (t > latest_) {
    const std::int64_t jump = t - latest_;
    if (maxGapNs_ > 0 && jump > maxGapNs_) streamAnchor_ += jump - maxGapNs_;
    latest_ = t;
  }
  const double wallNs = static_cast<double>(latest_ - streamAnchor_) / speed_;
  return wallAnchor_ + std::chrono::duration_cast<Clock::duration>(
                           std::chrono::nanoseconds(static_cast<std::int64_t>(std::llround(wallNs))));
}

}  // namespace staff::transport
