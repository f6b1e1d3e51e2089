// The streaming deconvolver's window fit and output.
#include "calibration/WindowEmitter.hpp"

#include <algorithm>

#include "calibration/Calibration.hpp"
#include "calibration/SampleHistory.hpp"
#include "calibration/SpanFit.hpp"

namespace staff::calibration {

namespace {
const SpinToneTracker::Window kUntracked{};  // the tracking of a window without a tracker
}  // namespace

WindowEmitter::WindowEmitter(const Calibration& calibration) : calibration_(calibration) {
  const CalibrationParams& p = calibration_.params();
  nb_ = p.fit == FitModel::kSpinTone ? 3 : (p.fit == FitModel::kMean ? 1 : 0);
  if (p.toneTracking != ToneTracking::kOff || p.toneChangeFlagNt > 0.0)
    tracker_ = std::make_unique<SpinToneTracker>(calibration_);
  if (!calibration_.kernels().fitSpanTaps.empty()) {
    span_ = std::make_unique<SpanFit>(calibration_.kernels());
    delay_ = span_->delay();
    if (tracker_) ownTracker_ = std::make_unique<SpinToneTracker>(calibration_, true);
  }
}

WindowEmitter::~WindowEmitter() = default;

void WindowEmitter::reset() {
  if (tracker_) tracker_->reset();
  if (ownTracker_) ownTracker_->reset();
  if (span_) span_->reset();
  nextOut_ = 0;
}

void WindowEmitter::setWindowOrigin(std::int64_t w0) {
  if (tracker_) tracker_->setWindowOrigin(w0);
  if (ownTracker_) ownTracker_->setWindowOrigin(w0);
}

void WindowEmitter::emit(std::int64_t k, const WindowValues& wv, const SampleHistory& h,
                         std::vector<CalOutputSample>& out) {
  if (!span_) {
    emitWindow(k, wv, wv.sums, h, out);
    return;
  }
  span_->push(k, wv);
  if (k - delay_ < 0) return;
  nextOut_ = k - delay_ + 1;
  emitWindow(k - delay_, span_->values(k - delay_), span_->combined(k - delay_, k), h, out);
}

int WindowEmitter::held() const {
  return span_ ? static_cast<int>(span_->newest() + 1 - nextOut_) : 0;
}

bool WindowEmitter::finishOne(const SampleHistory& h, std::vector<CalOutputSample>& out) {
  if (held() <= 0) return false;
  const std::int64_t k = nextOut_++, last = span_->newest();
  emitWindow(k, span_->values(k), span_->combined(k, last), h, out);
  return true;
}

// About 90 lines: the window's fit, its tone (tracked, and under a span blended with the window's
// own fit), its flags, then the per-sample loop. It is the hot path and its floating-point order
// fixes the output bits (the bit-identity tests), so it is kept as one pass in one piece.
void WindowEmitter::emitWindow(std::int64_t k, const WindowValues& wv, const WindowSums& fitSums,
                               const SampleHistory& h, std::vector<CalOutputSample>& out) {
  const CalibrationParams& p = calibration_.params();
  const int n = p.nkern, d = p.nshift;
  const std::int64_t length = h.length();
  const std::int64_t s = calibration_.windowStart(k);
  const std::int64_t centre = std::clamp<std::int64_t>(s + n / 2, 0, length - 1);
  const double period = h.period()[h.at(centre)];
  WindowFit fit = solveWindowFit(fitSums, p.fit, period, calibration_.sampleRateHz());
  // With a span: the window's own fit too, weighted by ownWeight (ownFitWeight: where the span's
  // cannot be fitted, or where the field changed within the span), with its own tracking.
  double ownWeight = 0.0;
  WindowFit own;
  if (span_) own = solveWindowFit(wv.sums, p.fit, period, calibration_.sampleRateHz());
  // alpha at the spin frequency, per period value: for the spin tone and the span's blend.
  if ((fit.spinFitted || (span_ && own.spinFitted)) && !(period == alphaPeriod_)) {
    for (int c = 0; c < 3; ++c) alphaAtSpin_[c] = calibration_.alpha(c, 1.0 / period);
    alphaPeriod_ = period;
  }
  if (span_) ownWeight = ownFitWeight(fit, own, p.fitSpan.changeNt, alphaAtSpin_);
  const bool spanChanging = fit.spinFitted && ownWeight > 0.0;
  const SpinToneTracker::Window& tracked = tracker_ ? tracker_->push(k, fit, period) : kUntracked;
  const SpinToneTracker::Window& ownTracked =
      ownTracker_ ? ownTracker_->push(k, own, period) : kUntracked;
  const bool tracking = p.toneTracking != ToneTracking::kOff;
  auto tone =
      tracking ? tracker_->toneNt(fit, tracked, period) : Calibration::spinTone(fit, alphaAtSpin_);
  bool toneTerms = tracking && tracked.known;
  const std::complex<double>* terms = toneTerms ? tracker_->terms() : nullptr;
  if (ownWeight > 0.0) {
    const auto ownTone = tracking ? ownTracker_->toneNt(own, ownTracked, period)
                                  : Calibration::spinTone(own, alphaAtSpin_);
    for (int c = 0; c < 3; ++c)
      tone[c] =
          ownWeight >= 1.0 ? ownTone[c] : (1.0 - ownWeight) * tone[c] + ownWeight * ownTone[c];
    if (tracking) {
      toneTerms_.resize(static_cast<std::size_t>(3 * d));
      const std::complex<double>* ownTerms = ownTracker_->terms();
      for (std::size_t i = 0; i < toneTerms_.size(); ++i)
        toneTerms_[i] = (1.0 - ownWeight) * (terms ? terms[i] : std::complex<double>(0.0)) +
                        (ownTracked.known ? ownWeight * ownTerms[i] : 0.0);
      toneTerms = tracked.known || ownTracked.known;
      terms = toneTerms_.data();
    }
    fit = blendFits(fit, own, ownWeight);
  }
  // With a span, also where it leaves the segment: windows k -+ delay().
  const bool edge = s < 0 || s + n > length ||
                    (span_ && (calibration_.windowStart(k - delay_) < 0 ||
                               calibration_.windowStart(k + delay_) + n > length));
  const bool flagged = h.badIn(s, s + n) > 0;
  const core::QualityFlags windowFlags =
      fit.flags | (edge ? core::kEdge : 0u) | (flagged ? core::kFlaggedInWindow : 0u) |
      (tracked.changing || spanChanging ? core::kSpinToneChanging : 0u);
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
      if (toneTerms) y -= SpinToneTracker::outputTerm(terms[cq], cosines[x], sines[x]);
      o.bNt[c] = y;
    }
    o.toneNt = tone;
    o.setFitPhase(phase[x], cosines[x], sines[x]);
    o.flags = flags[x] | windowFlags;
  }
}

}  // namespace staff::calibration
