// The streaming deconvolver's window fit and output: from one window's sums to its Nshift samples.
#pragma once

#include <array>
#include <complex>
#include <cstdint>
#include <memory>
#include <vector>

#include "calibration/CalSample.hpp"
#include "calibration/SpinToneTracker.hpp"
#include "calibration/WindowValues.hpp"

namespace staff::calibration {

class Calibration;
class SampleHistory;
class SpanFit;

// Window k's fit (paper Sect. 6.3.2 step 3, solveWindowFit on the window's sums) and its output
// samples n = k Nshift + q (paper Sect. 6.4: the kept positions of the sliding window):
//   y_c(n) = a(c Nshift + q) - theta_c . p(c Nshift + q, .)  [- the tracked tone's slope term]
// with the spin tone (Calibration::spinTone, or the SpinToneTracker's when tone tracking is on)
// and the flags: the input sample's, the fit's, kEdge (window past a segment end),
// kFlaggedInWindow (a bad input sample in the window) and kSpinToneChanging. Holds alpha at the
// last spin period (recomputed when the period changes) and the tracker's window history (null
// when neither tone tracking nor the tone-change flag is on). Windows in increasing k within a
// segment; reset() between segments. With a fit span (CalibrationParams::fitSpan) window k is
// output when window k + delay() is given, its fit on the span's combined sums (SpanFit; the
// window's own fit where the combination cannot be fitted), kEdge also where the span leaves the
// segment; finish() outputs the windows still held at a segment's end. Not thread-safe.
class WindowEmitter {
 public:
  explicit WindowEmitter(const Calibration& calibration);
  ~WindowEmitter();
  WindowEmitter(const WindowEmitter&) = delete;
  WindowEmitter& operator=(const WindowEmitter&) = delete;

  void reset();  // a new segment
  // The tone trackers' update grid for this segment (SpinToneTracker::setWindowOrigin).
  void setWindowOrigin(std::int64_t w0);
  // Appends window k's output samples (those before history.length()) to `out`; with a fit span,
  // those of window k - delay() instead (none while k < delay()).
  void emit(std::int64_t k, const WindowValues& wv, const SampleHistory& history,
            std::vector<CalOutputSample>& out);
  // Windows given but not output yet (the fit span's delay), at most delay().
  int held() const;
  // Outputs one held window (the oldest) as the segment's end: true if there was one.
  bool finishOne(const SampleHistory& history, std::vector<CalOutputSample>& out);
  int delay() const { return delay_; }  // windows, 0 without a fit span

 private:
  void emitWindow(std::int64_t k, const WindowValues& wv, const WindowSums& fitSums,
                  const SampleHistory& history, std::vector<CalOutputSample>& out);

  const Calibration& calibration_;
  int nb_ = 0;                     // fit basis size: 3 spin tone, 1 mean, 0 none
  double alphaPeriod_ = kUnknown;  // spin period alphaAtSpin_ was evaluated at
  std::array<std::complex<double>, 3> alphaAtSpin_{};  // alpha(c, 1/alphaPeriod_) per component
  // The spin tone's slope from window to window (params.toneTracking, toneChangeFlagNtPerS); null
  // when neither is on (caa, themis).
  std::unique_ptr<SpinToneTracker> tracker_;
  // With a span, where the window's own fit weighs: the two trackers' terms blended, 3 Nshift.
  std::vector<std::complex<double>> toneTerms_;
  std::unique_ptr<SpanFit> span_;  // the fit span's windows (null without one)
  // With a span and its change threshold: the tracking of the windows' own fits.
  std::unique_ptr<SpinToneTracker> ownTracker_;
  int delay_ = 0;             // span_->delay()
  std::int64_t nextOut_ = 0;  // with a span: the next window to output
};

}  // namespace staff::calibration
