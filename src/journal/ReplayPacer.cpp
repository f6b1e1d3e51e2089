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
  return wallAnchor_ + std::chrono::duration_cast<Clock::duration>(std::chrono::nanoseconds(
                           static_cast<std::int64_t>(std::llround(wallNs))));
}

core::Tt2000Ns ReplayPacer::position(Clock::time_point now) const {
  if (!anchored_ || !paced_) return latest_;
  const double elapsedNs = std::chrono::duration<double, std::nano>(now - wallAnchor_).count();
  if (elapsedNs <= 0.0) return streamAnchor_;
  const double reached = static_cast<double>(streamAnchor_) + elapsedNs * speed_;
  if (reached >= static_cast<double>(latest_)) return latest_;
  return static_cast<core::Tt2000Ns>(std::llround(reached));
}

void ReplayPacer::setSpeed(double speed, Clock::time_point now) {
  const core::Tt2000Ns reached = position(now);
  const bool wasPaced = paced_;
  paced_ = std::isfinite(speed);
  speed_ = paced_ ? speed : 1.0;
  // From the maximum speed the schedule starts again at the next packet (nothing was scheduled).
  if (!wasPaced) anchored_ = false;
  if (anchored_) reanchor(reached, now);
}

void ReplayPacer::reanchor(core::Tt2000Ns t, Clock::time_point now) {
  if (!anchored_) return;
  wallAnchor_ = now;
  streamAnchor_ = t < latest_ ? t : latest_;
}

}  // namespace staff::transport
