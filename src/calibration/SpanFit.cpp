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
  flat_.assign(ring_.size() * kSums, 0.0);
}

void SpanFit::push(std::int64_t k, const WindowValues& wv) {
  STAFF_ASSERT(k == newest_ + 1, "windows in order");
  WindowValues& dst = ring_[slot(k)];
  dst.sums = wv.sums;
  dst.v = wv.v;  // same size: no allocation
  double* f = flat_.data() + slot(k) * kSums;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) f[3 * r + c] = wv.sums.gram(r, c);
  for (int comp = 0; comp < 3; ++comp)
    for (int b = 0; b < 3; ++b) f[9 + 3 * comp + b] = wv.sums.moments[comp](b);
  // Counts as doubles: exact below 2^53, and summed with the rest.
  f[18] = static_cast<double>(wv.sums.validCount);
  f[19] = static_cast<double>(wv.sums.phaseCount);
  newest_ = k;
}

WindowSums SpanFit::combined(std::int64_t k, std::int64_t last) const {
  const auto m = static_cast<std::int64_t>(taps_.size() / 2);
  // The taps whose window is in the segment: 0 <= k + i S <= last.
  const std::int64_t lo = std::max(-m, k >= 0 ? -(k / step_) : m + 1);
  const std::int64_t hi = std::min(m, last >= k ? (last - k) / step_ : -m - 1);
  double acc[kSums] = {};
  double counts[2] = {};
  for (std::int64_t i = lo; i <= hi; ++i) {
    const double c = taps_[static_cast<std::size_t>(i + m)];
    const double* f = flat_.data() + slot(k + i * step_) * kSums;
    for (std::size_t j = 0; j < 18; ++j) acc[j] += c * f[j];
    counts[0] += f[18];
    counts[1] += f[19];
  }
  WindowSums out;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out.gram(r, c) = acc[3 * r + c];
  for (int comp = 0; comp < 3; ++comp)
    for (int b = 0; b < 3; ++b) out.moments[comp](b) = acc[9 + 3 * comp + b];
  out.validCount = static_cast<std::int64_t>(counts[0]);
  out.phaseCount = static_cast<std::int64_t>(counts[1]);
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
    // (sqrt of norm, not abs: hypot's care for overflow is not needed at these magnitudes.)
    worst = std::max(worst, std::sqrt(std::norm(d) / std::norm(alphaAtSpin[c])));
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
