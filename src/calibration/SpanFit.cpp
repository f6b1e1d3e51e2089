// The spin fit over a span of windows.
#include "calibration/SpanFit.hpp"

#include <algorithm>
#include <cmath>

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

double ownFitWeight(const WindowFit& span, const WindowFit& own, double changeNt,
                    const std::array<std::complex<double>, 3>& alphaAtSpin) {
  if (!span.spinFitted) return 1.0;
  if (!(changeNt > 0.0) || !own.spinFitted) return 0.0;
  double worst = 0.0;
  for (int c = 0; c < 3; ++c) {
    const std::complex<double> d(span.theta[c](1) - own.theta[c](1),
                                 own.theta[c](2) - span.theta[c](2));  // A = theta_1 - i theta_2
    worst = std::max(worst, std::abs(d) / std::abs(alphaAtSpin[c]));
  }
  return std::clamp(worst / changeNt - 1.0, 0.0, 1.0);
}

WindowFit blendFits(const WindowFit& a, const WindowFit& b, double w) {
  if (w <= 0.0) return a;
  if (w >= 1.0) return b;
  WindowFit out = w > 0.5 ? b : a;
  for (int c = 0; c < 3; ++c) out.theta[c] = (1.0 - w) * a.theta[c] + w * b.theta[c];
  return out;
}

}  // namespace staff::calibration
