// The streaming deconvolver's window fit and output.
#include "calibration/WindowEmitter.hpp"

#include <algorithm>

#include "calibration/Calibration.hpp"
#include "calibration/SampleHistory.hpp"

namespace staff::calibration {

WindowEmitter::WindowEmitter(const Calibration& calibration) : calibration_(calibration) {
  const CalibrationParams& p = calibration_.params();
  nb_ = p.fit == FitModel::kSpinTone ? 3 : (p.fit == FitModel::kMean ? 1 : 0);
  if (p.toneTracking != ToneTracking::kOff || p.toneChangeFlagNt > 0.0)
    tracker_ = std::make_unique<SpinToneTracker>(calibration_);
}

WindowEmitter::~WindowEmitter() = default;

void WindowEmitter::reset() {
  if (tracker_) tracker_->reset();
}

void WindowEmitter::emit(std::int64_t k, const WindowValues& wv, const SampleHistory& h,
                         std::vector<CalOutputSample>& out) {
  const CalibrationParams& p = calibration_.params();
  const int n = p.nkern, d = p.nshift;
  const std::int64_t length = h.length();
  const std::int64_t s = calibration_.windowStart(k);
  const std::int64_t centre = std::clamp<std::int64_t>(s + n / 2, 0, length - 1);
  const double period = h.period()[h.at(centre)];
  const WindowFit fit = solveWindowFit(wv.sums, p.fit, period, calibration_.sampleRateHz());
  if (fit.spinFitted &&
      !(period == alphaPeriod_)) {  // alpha at the spin frequency, per period value
    for (int c = 0; c < 3; ++c) alphaAtSpin_[c] = calibration_.alpha(c, 1.0 / period);
    alphaPeriod_ = period;
  }
  SpinToneTracker::Window tracked;
  if (tracker_) tracked = tracker_->push(k, fit, period);
  const bool tracking = p.toneTracking != ToneTracking::kOff;
  const auto tone =
      tracking ? tracker_->toneNt(fit, tracked, period) : Calibration::spinTone(fit, alphaAtSpin_);
  const bool toneTerms = tracking && tracked.known;
  if (toneTerms) tracker_->outputTerms(tracked, period, toneTerms_);
  const bool edge = s < 0 || s + n > length;
  const bool flagged = h.badIn(s, s + n) > 0;
  const core::QualityFlags windowFlags = fit.flags | (edge ? core::kEdge : 0u) |
                                         (flagged ? core::kFlaggedInWindow : 0u) |
                                         (tracked.changing ? core::kSpinToneChanging : 0u);
  const auto& cosines = h.cosines();
  const auto& sines = h.sines();
  const auto& phase = h.phase();
  const auto& flags = h.flags();
  for (int q = 0; q < d; ++q) {
    const std::int64_t i = k * d + q;
    if (i >= length) break;
    CalOutputSample& o = out.emplace_back();  // filled in place (a copy from the stack was 10 %)
    o.index = i;
    const std::size_t x = h.at(i);
    for (int c = 0; c < 3; ++c) {
      const int cq = c * d + q;
      double y = wv.a(cq);
      if (nb_ == 3) {  // the spin-tone basis written out (the loop over nb_ was 4 % of the run)
        y -= fit.theta[c](0) * wv.p(cq, 0);
        y -= fit.theta[c](1) * wv.p(cq, 1);
        y -= fit.theta[c](2) * wv.p(cq, 2);
      } else {
        for (int b = 0; b < nb_; ++b) y -= fit.theta[c](b) * wv.p(cq, b);
      }
      // The fit phase's cos and sin as the fit has them (where the phase is unknown no spin fit
      // is made and the terms are zero).
      if (toneTerms)
        y -= SpinToneTracker::outputTerm(toneTerms_[static_cast<std::size_t>(cq)], cosines[x],
                                         sines[x]);
      o.bNt[c] = y;
    }
    o.toneNt = tone;
    o.setFitPhase(phase[x], cosines[x], sines[x]);
    o.flags = flags[x] | windowFlags;
  }
}

}  // namespace staff::calibration
