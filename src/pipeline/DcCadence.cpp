// DC field cadence.
#include "pipeline/DcCadence.hpp"

#include <cmath>

#include "core/Error.hpp"

namespace staff::pipeline {

DcCadence::DcCadence(double cadenceS)
    : cadenceNs_(static_cast<std::int64_t>(std::llround(cadenceS * 1e9))) {
  STAFF_ASSERT(cadenceNs_ > 0, "DC cadence must be positive");
}

bool DcCadence::take(const CalibratedSample& s) {
  if (!haveNext_) {
    next_ = s.time - (s.time % cadenceNs_ + cadenceNs_) % cadenceNs_;  // floor to a multiple
    haveNext_ = true;
  }
  if (s.time < next_) return false;
  next_ += cadenceNs_ * ((s.time - next_) / cadenceNs_ + 1);
  return std::isfinite(s.dcSr2.x());
}

}  // namespace staff::pipeline
