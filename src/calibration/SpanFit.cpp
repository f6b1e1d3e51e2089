// The spin fit over a span of windows.
#include "calibration/SpanFit.hpp"

#include "calibration/KernelDesign.hpp"
#include "core/Error.hpp"

namespace staff::calibration {

SpanFit::SpanFit(const KernelSet& k)
    : taps_(k.fitSpanTaps), step_(k.fitSpanStep), delay_(k.fitSpanDelay()) {
  STAFF_ASSERT(!taps_.empty(), "a fit span");
  ring_.assign(static_cast<std::size_t>(2 * delay_ + 1), WindowValues(k.params.nshift));
}

void SpanFit::push(std::int64_t k, const WindowValues& wv) {
  STAFF_ASSERT(k == newest_ + 1, "windows in order");
  WindowValues& dst = ring_[slot(k)];
  dst.sums = wv.sums;
  dst.v = wv.v;  // same size: no allocation
  newest_ = k;
}

WindowSums SpanFit::combined(std::int64_t k, std::int64_t last) const {
  WindowSums out;
  const auto m = static_cast<std::int64_t>(taps_.size() / 2);
  for (std::int64_t i = -m; i <= m; ++i) {
    const std::int64_t w = k + i * step_;
    if (w < 0 || w > last) continue;
    const WindowSums& s = ring_[slot(w)].sums;
    const double c = taps_[static_cast<std::size_t>(i + m)];
    out.gram += c * s.gram;
    for (int comp = 0; comp < 3; ++comp) out.moments[comp] += c * s.moments[comp];
    out.validCount += s.validCount;
    out.phaseCount += s.phaseCount;
  }
  return out;
}

}  // namespace staff::calibration
