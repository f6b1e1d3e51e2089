// The spin fit over a span of windows (CalibrationParams::fitSpan, docs/calibration.md 9): the fit
// sums of window k combined from those of the windows around it, so that the fit's weight is
// longer than the kernel window without a longer correlation.
#pragma once

#include <array>
#include <complex>
#include <cstdint>
#include <vector>

#include "calibration/WindowValues.hpp"

namespace staff::calibration {

struct KernelSet;

// Holds the values of the last 2 M S + 1 windows of a segment (M S = KernelSet::fitSpanDelay())
// and gives window k's combined sums: sum_m c_m x sums(k + m S) over the windows of the segment
// (0 <= k + m S <= last), the valid and phased counts added up (so that "every valid sample has a
// phase" holds for the combination only when it holds for every window in it). Windows are pushed
// in increasing k from 0 in each segment (reset() between segments). Not thread-safe.
class SpanFit {
 public:
  explicit SpanFit(const KernelSet& kernels);

  int delay() const { return delay_; }  // M S windows
  void reset() { newest_ = -1; }
  // Stores window k's values (k = the newest + 1).
  void push(std::int64_t k, const WindowValues& wv);
  std::int64_t newest() const { return newest_; }  // -1: none in this segment
  // Window k's own values (newest() - 2 M S <= k <= newest()).
  const WindowValues& values(std::int64_t k) const { return ring_[slot(k)]; }
  // Window k's combined sums over the windows pushed, up to `last` (<= newest()).
  WindowSums combined(std::int64_t k, std::int64_t last) const;

 private:
  std::size_t slot(std::int64_t k) const {
    return static_cast<std::size_t>(k % static_cast<std::int64_t>(ring_.size()));
  }

  const std::vector<double>& taps_;  // c_m, m = -M..M
  int step_ = 1;                     // S
  int delay_ = 0;                    // M S
  std::vector<WindowValues> ring_;   // window k at k mod (2 M S + 1)
  // The fit sums of the same windows, kSums doubles each (the Gram's 9 entries, the 3 x 3 moments,
  // the two counts), contiguous: combined() is then one multiply-add loop per window combined
  // (perf: it was 15 % of a staff NBR calibration through Eigen's 3 x 3 products).
  static constexpr std::size_t kSums = 20;
  std::vector<double> flat_;
  std::int64_t newest_ = -1;
};

// With a span, the weight of the window's own fit against the span's (both calibrators): 1 where
// the span's is not a spin fit; where the two fitted tones differ by more than changeNt (nT at the
// spin frequency, the worst component: the field changed within the span, whose weight is 121 s
// long at NBR) from 0 there to 1 at twice changeNt; else 0. changeNt 0: no blend. The outputs,
// tone and tracking are then those of each fit weighted so (WindowEmitter).
double ownFitWeight(const WindowFit& span, const WindowFit& own, double changeNt,
                    const std::array<std::complex<double>, 3>& alphaAtSpin);
// (1 - w) a + w b of the fitted coefficients; the flags of the one that weighs more (a at 0.5).
WindowFit blendFits(const WindowFit& a, const WindowFit& b, double w);

}  // namespace staff::calibration
