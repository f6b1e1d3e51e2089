// Spin tone tracking.
#include "calibration/SpinToneTracker.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace staff::calibration {

using cd = std::complex<double>;

SpinToneTracker::SpinToneTracker(const Calibration& calibration, bool windowFits)
    : cal_(calibration) {
  // The fit weight's, with its span when it has one (KernelDesign).
  moment2_ = windowFits ? cal_.kernels().windowFitMoment2 : cal_.kernels().fitMoment2;
}

void SpinToneTracker::reset() {
  // Emptied, not only cleared: the ring's size follows the segment's first spin period, so that a
  // segment's output does not depend on the periods of the segments before it (a ring sized by an
  // earlier, longer period kept the history across a period change that a fresh one restarts).
  ring_.clear();
  lastK_ = -1;
}

SpinToneTracker::Window SpinToneTracker::push(std::int64_t k, const WindowFit& fit,
                                              double periodS) {
  const CalibrationParams& p = cal_.params();
  const double fs = cal_.sampleRateHz();
  if (k != lastK_ + 1) reset();
  lastK_ = k;
  Window w;
  const bool periodKnown = std::isfinite(periodS) && periodS > 0.0;
  // L windows = one spin period: the fit's small spin-synchronous terms (the window holds a
  // fractional number of spins) repeat with the period and cancel in the differences.
  const std::int64_t l =
      periodKnown ? std::max<std::int64_t>(1, std::llround(periodS * fs / p.nshift)) : 1;
  const auto size = static_cast<std::size_t>(2 * l + 1);
  if (ring_.size() < size) {
    ring_.assign(size, Entry{});  // a longer period: the history starts again
  }
  const auto slot = [this](std::int64_t i) -> Entry& {
    return ring_[static_cast<std::size_t>(i) % ring_.size()];
  };
  Entry& e = slot(k);
  e.k = k;
  e.fitted = fit.spinFitted && periodKnown;
  for (int c = 0; c < 3; ++c) e.tone[c] = cd(fit.theta[c](1), -fit.theta[c](2));
  if (!e.fitted || k < 2 * l) return w;
  const Entry& e1 = slot(k - l);
  const Entry& e2 = slot(k - 2 * l);
  if (e1.k != k - l || e2.k != k - 2 * l || !e1.fitted || !e2.fitted) return w;
  // The slope at window k from three points one period apart (exact for a quadratic envelope).
  const double span = 2.0 * static_cast<double>(l * p.nshift) / fs;
  w.known = true;
  const double period = 0.5 * span;
  for (int c = 0; c < 3; ++c) {
    w.slope[c] = (3.0 * e.tone[c] - 4.0 * e1.tone[c] + e2.tone[c]) / span;
    w.curvature[c] = (e.tone[c] - 2.0 * e1.tone[c] + e2.tone[c]) / (period * period);
  }
  if (p.toneChangeFlagNt > 0.0) {
    // The error the window fit leaves in the waveform, in nT: the curvature of the tone times half
    // the fit weight's second moment (the fit's average is not the centre's value), and without
    // tracking its slope times the instrument's complex delay alpha'/alpha.
    evaluateAt(periodS);
    double worst = 0.0;
    // (|z| as sqrt(norm z): hypot's care for overflow is not needed at these magnitudes and cost
    // 3 % of a staff calibration.)
    for (int c = 0; c < 3; ++c) {
      double error = 0.5 * moment2_ * std::sqrt(std::norm(w.curvature[c] * invAlpha_[c]));
      if (p.toneTracking == ToneTracking::kOff)
        error += std::sqrt(std::norm(delay_[c] * w.slope[c] * invAlpha_[c]));
      worst = std::max(worst, error);
    }
    w.changing = worst > p.toneChangeFlagNt;
    w.curvatureWeight = std::clamp(worst / p.toneChangeFlagNt - 1.0, 0.0, 1.0);
  }
  return w;
}

void SpinToneTracker::evaluateAt(double periodIn) {
  if (periodIn == periodIn_) return;  // called per component and sample: the same period mostly
  periodIn_ = periodIn;
  // The period quantised to 1e-6 of itself: the kernel sums are evaluated once per quantum (O(Nkern
  // Nshift) each) and not at every window, whose spin period from the sun pulses differs in the
  // last digits (perf: that was 95 % of `staff calibrate` with tracking). A relative 1e-6 in omega
  // moves the corrections, themselves at most tens of nT, by less than 1e-4 nT.
  const double periodS = std::exp(std::round(std::log(periodIn) * 1e6) * 1e-6);
  if (periodS == periodS_) return;
  periodS_ = periodS;
  const CalibrationParams& p = cal_.params();
  const KernelSet& ks = cal_.kernels();
  const double fs = cal_.sampleRateHz();
  const int n = p.nkern, d = p.nshift;
  const double f = 1.0 / periodS, omega = 2.0 * std::numbers::pi * f;
  d1_.assign(static_cast<std::size_t>(3 * d), 0.0);
  d2_.assign(static_cast<std::size_t>(3 * d), 0.0);
  g_.assign(static_cast<std::size_t>(3 * d), 0.0);
  for (int c = 0; c < 3; ++c) {
    for (int q = 0; q < d; ++q) {
      const std::vector<double>& g = ks.components[c].kernels[q];
      const int pos = p.firstKept() + q;
      cd s0 = 0.0, s1 = 0.0, s2 = 0.0, z;
      const cd step = std::polar(1.0, omega / fs);
      for (int j = 0; j < n; ++j) {
        if (j % 256 == 0) z = std::polar(1.0, omega * (j - pos) / fs);  // phasor re-anchored
        const double tau = (j - (n - 1) / 2.0) / fs;
        const cd gz = g[j] * z;
        s0 += gz;
        s1 += tau * gz;
        s2 += tau * tau * gz;
        z *= step;
      }
      const auto i = static_cast<std::size_t>(c * d + q);
      g_[i] = s0;
      d1_[i] = s1;
      d2_[i] = s2;
    }
    // alpha' = d alpha / d omega by a central difference over +-1 % of the spin frequency.
    const double h = 0.01 * f;
    alpha_[c] = cal_.alpha(c, f);
    dAlpha_[c] = (cal_.alpha(c, f + h) - cal_.alpha(c, f - h)) / (2.0 * std::numbers::pi * 2.0 * h);
    invAlpha_[c] = 1.0 / alpha_[c];  // the windows multiply (a complex division is ~10x a product)
    delay_[c] = dAlpha_[c] * invAlpha_[c];
  }
}

void SpinToneTracker::outputTerms(const Window& w, double periodS, std::vector<cd>& terms) {
  const int d = cal_.params().nshift;
  terms.assign(static_cast<std::size_t>(3 * d), 0.0);
  if (!w.known) return;
  evaluateAt(periodS);
  for (int c = 0; c < 3; ++c) {
    for (int q = 0; q < d; ++q) {
      const auto i = static_cast<std::size_t>(c * d + q);
      cd term = w.slope[c] * d1_[i];
      if (w.curvatureWeight > 0.0)
        term += w.curvatureWeight * 0.5 * w.curvature[c] * (d2_[i] - moment2_ * g_[i]);
      terms[i] = term;
    }
  }
}

std::array<cd, 3> SpinToneTracker::toneNt(const WindowFit& fit, const Window& w, double periodS) {
  std::array<cd, 3> out;
  if (!fit.spinFitted) {
    out.fill(cd(kUnknown, kUnknown));
    return out;
  }
  evaluateAt(periodS);
  const cd i(0.0, 1.0);
  for (int c = 0; c < 3; ++c) {
    cd a(fit.theta[c](1), -fit.theta[c](2));
    if (w.known)
      a += i * delay_[c] * w.slope[c] - w.curvatureWeight * 0.5 * moment2_ * w.curvature[c];
    out[c] = a * invAlpha_[c];
  }
  return out;
}

}  // namespace staff::calibration
