// The streaming deconvolver's sample history.
#include "calibration/SampleHistory.hpp"

#include <algorithm>
#include <cmath>

#include "core/Error.hpp"

namespace staff::calibration {

void SampleHistory::reset() {
  base_ = 0;
  length_ = 0;
  for (auto& v : volts_) v.clear();
  cos_.clear();
  sin_.clear();
  valid_.clear();
  period_.clear();
  phase_.clear();
  flags_.clear();
  validPrefix_.assign(1, 0);
  phasedPrefix_.assign(1, 0);
  badPrefix_.assign(1, 0);
}

void SampleHistory::reserve(std::size_t n) {
  for (auto& v : volts_) v.reserve(n);
  cos_.reserve(n);
  sin_.reserve(n);
  valid_.reserve(n);
  period_.reserve(n);
  phase_.reserve(n);
  flags_.reserve(n);
  validPrefix_.reserve(n + 1);
  phasedPrefix_.reserve(n + 1);
  badPrefix_.reserve(n + 1);
}

void SampleHistory::append(std::span<const CalInputSample> in) {
  for (const CalInputSample& s : in) {
    for (int c = 0; c < 3; ++c)
      volts_[static_cast<std::size_t>(c)].push_back(s.volts[static_cast<std::size_t>(c)]);
    const bool hasPhase = std::isfinite(s.fitPhaseRad);
    double sn = 0.0, cs = 0.0;
    if (hasPhase) {
      cs = std::cos(s.fitPhaseRad);  // one sincos call (GCC merges the pair)
      sn = std::sin(s.fitPhaseRad);
    }
    cos_.push_back(cs);
    sin_.push_back(sn);
    const bool bad = (s.flags & core::kBadInputMask) != 0;
    valid_.push_back(bad ? 0.0 : 1.0);
    period_.push_back(s.spinPeriodS);
    phase_.push_back(s.fitPhaseRad);
    flags_.push_back(s.flags);
    validPrefix_.push_back(validPrefix_.back() + (bad ? 0 : 1));
    phasedPrefix_.push_back(phasedPrefix_.back() + (!bad && hasPhase ? 1 : 0));
    badPrefix_.push_back(badPrefix_.back() + (bad ? 1 : 0));
  }
  length_ += static_cast<std::int64_t>(in.size());
}

bool SampleHistory::dropBefore(std::int64_t keep, std::int64_t threshold) {
  keep = std::min(keep, length_);
  const std::int64_t drop = keep - base_;
  if (drop <= 0 || drop < threshold) return false;
  auto cut = [drop](auto& v) { v.erase(v.begin(), v.begin() + drop); };
  for (auto& v : volts_) cut(v);
  cut(cos_);
  cut(sin_);
  cut(valid_);
  cut(period_);
  cut(phase_);
  cut(flags_);
  cut(validPrefix_);
  cut(phasedPrefix_);
  cut(badPrefix_);
  base_ = keep;
  return true;
}

std::int64_t SampleHistory::countIn(const std::vector<std::int64_t>& prefix, std::int64_t a,
                                    std::int64_t b) const {
  a = std::clamp<std::int64_t>(a, 0, length_);
  b = std::clamp<std::int64_t>(b, 0, length_);
  if (b <= a) return 0;
  STAFF_ASSERT(a >= base_, "history pruned too early");
  return prefix[at(b)] - prefix[at(a)];
}

}  // namespace staff::calibration
