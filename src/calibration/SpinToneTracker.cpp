// Spin tone tracking.
#include "calibration/SpinToneTracker.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace staff::calibration {

using cd = std::complex<double>;
SpinToneTracker::SpinToneTracker(const Calibration& calibration, bool windowFits)
    : cal_(calibration) {
  const int n = cal_.params().nkern;
  const double fs = cal_.sampleRateHz();
  tau_.resize(static_cast<std::size_t>(n));
  tau2_.resize(static_cast<std::size_t>(n));
  for (int j = 0; j < n; ++j) {
    const double tau = (j - (n - 1) / 2.0) / fs;
    tau_[static_cast<std::size_t>(j)] = tau;
    tau2_[static_cast<std::size_t>(j)] = tau * tau;
  }
  // The fit weight's, with its span when it has one (KernelDesign).
  moment2_ = windowFits ? cal_.kernels().windowFitMoment2 : cal_.kernels().fitMoment2;
  cache_.reserve(kCachedPeriods);  // never reallocated: current_ points into it
  stride_ = cal_.params().toneTrackingStride;
  toneAt_ = static_cast<std::size_t>(3 * cal_.params().nshift);
  const auto terms = toneAt_ + 3;
  terms_.assign(terms, 0.0);
  atUpdate_.assign(terms, 0.0);
  steps_.assign(terms, 0.0);
}

void SpinToneTracker::reset() {
  // Emptied, not only cleared: the ring's size follows the segment's first spin period, so that a
  // segment's output does not depend on the periods of the segments before it (a ring sized by an
  // earlier, longer period kept the history across a period change that a fresh one restarts).
  ring_.clear();
  lastK_ = -1;
  held_ = Window{};
  now_ = Window{};
  extrapolate_ = false;
  updatedK_ = -1;
  updatedKnown_ = false;
}

const SpinToneTracker::Window& SpinToneTracker::pushUpdate(std::int64_t k, const WindowFit& fit,
                                                           double periodS) {
  const CalibrationParams& p = cal_.params();
  const bool next = k == lastK_ + 1;
  if (!next) reset();
  // An update at each window while the last one was not known (so that the tracking starts at the
  // same window as that of every window), then at the windows of the grid (setWindowOrigin), M
  // apart.
  gridPhase_ = static_cast<int>(((k % stride_) + stride_ + origin_) % stride_);
  const bool periodKnown = std::isfinite(periodS) && periodS > 0.0;
  // L windows = one spin period: the fit's small spin-synchronous terms (the window holds a
  // fractional number of spins) repeat with the period and cancel in the differences.
  if (periodKnown && !(periodS == lPeriod_)) {
    l_ = std::max<std::int64_t>(1, std::llround(periodS * cal_.sampleRateHz() / p.nshift));
    lPeriod_ = periodS;
  }
  const std::int64_t l = periodKnown ? l_ : 1;
  const auto size = static_cast<std::size_t>(2 * l + 1);
  bool moved = !next || lastK_ < 0;
  if (ring_.size() < size) {
    ring_.assign(size, Entry{});  // a longer period: the history starts again
    moved = true;
  }
  // Ring positions without a division per window: k mod size follows k by one.
  const std::size_t m = ring_.size();
  const std::size_t slot =
      moved ? static_cast<std::size_t>(k) % m : (lastSlot_ + 1 == m ? 0 : lastSlot_ + 1);
  lastK_ = k;
  lastSlot_ = slot;
  Entry& e = ring_[slot];
  e.set(k, fit, periodKnown);
  update(k, e, slot, l, periodS);
  return now_;
}

// About 85 lines: the tracking of one window as it was made at every window before the stride
// (slope, curvature, flag, output terms, tone correction) and the steps to the next update, in
// the floating-point order that fixes the output bits (stride 1 gives the bits of before).
void SpinToneTracker::update(std::int64_t k, const Entry& e, std::size_t slot, std::int64_t l,
                             double periodS) {
  const CalibrationParams& p = cal_.params();
  const double fs = cal_.sampleRateHz();
  const std::size_t m = ring_.size();
  Window w;
  const auto finish = [&](const Window& result) {
    // The steps: 1/M of the change since the update before, when both are known.
    extrapolate_ = stride_ > 1 && result.known && updatedKnown_ && updatedK_ == k - stride_;
    if (extrapolate_) {
      const double inv = 1.0 / stride_;
      for (std::size_t i = 0; i < terms_.size(); ++i) steps_[i] = (terms_[i] - atUpdate_[i]) * inv;
    }
    if (stride_ > 1 && result.known) atUpdate_ = terms_;
    updatedK_ = k;
    updatedKnown_ = result.known;
    held_ = result;
    now_ = result;
  };
  if (!e.fitted || k < 2 * l) return finish(w);
  const auto back = [slot, m](std::int64_t by) {  // (k - by) mod m, 0 < by < m
    const auto b = static_cast<std::size_t>(by);
    return slot >= b ? slot - b : slot + m - b;
  };
  const Entry& e1 = ring_[back(l)];
  const Entry& e2 = ring_[back(2 * l)];
  if (e1.k != k - l || e2.k != k - 2 * l || !e1.fitted || !e2.fitted) return finish(w);
  // The slope at window k from three points one period apart (exact for a quadratic envelope).
  const double span = 2.0 * static_cast<double>(l * p.nshift) / fs;
  w.known = true;
  const double period = 0.5 * span;
  for (int c = 0; c < 3; ++c) {
    // The tones A (conjugates: exact), as they were stored before.
    const cd a0 = std::conj(e.conjTone[c]), a1 = std::conj(e1.conjTone[c]),
             a2 = std::conj(e2.conjTone[c]);
    w.slope[c] = (3.0 * a0 - 4.0 * a1 + a2) / span;
    w.curvature[c] = (a0 - 2.0 * a1 + a2) / (period * period);
  }
  if (p.toneChangeFlagNt > 0.0) {
    // The error the window fit leaves in the waveform, in nT: the curvature of the tone times half
    // the fit weight's second moment (the fit's average is not the centre's value), and without
    // tracking its slope times the instrument's complex delay alpha'/alpha.
    const Responses& r = evaluateAt(periodS, false);
    double worst = 0.0;
    // (|z| as sqrt(norm z): hypot's care for overflow is not needed at these magnitudes and cost
    // 3 % of a staff calibration.)
    if (p.toneTracking == ToneTracking::kOff) {
      for (int c = 0; c < 3; ++c) {
        double error =
            0.5 * moment2_ * std::sqrt(std::norm(product(w.curvature[c], r.invAlpha[c])));
        error += std::sqrt(std::norm(product(product(r.delay[c], w.slope[c]), r.invAlpha[c])));
        worst = std::max(worst, error);
      }
    } else {
      // The largest of (0.5 mu2) sqrt(n_c) is (0.5 mu2) sqrt(max n_c): both roundings are
      // monotonic, so one square root gives the same value as three.
      double largest = 0.0;
      for (int c = 0; c < 3; ++c)
        largest = std::max(largest, std::norm(product(w.curvature[c], r.invAlpha[c])));
      worst = 0.5 * moment2_ * std::sqrt(largest);
    }
    w.changing = worst > p.toneChangeFlagNt;
    w.curvatureWeight = std::clamp(worst / p.toneChangeFlagNt - 1.0, 0.0, 1.0);
  }
  if (p.toneTracking != ToneTracking::kOff) {
    // The output terms (see terms()) and the tone in nT (toneNt).
    const bool curvature = w.curvatureWeight > 0.0;
    const Responses& r = evaluateAt(periodS, curvature);
    const int d = p.nshift;
    const cd* d1 = r.d1.data();
    cd* out = terms_.data();
    for (int c = 0; c < 3; ++c) {
      for (int q = 0; q < d; ++q) {
        const auto i = static_cast<std::size_t>(c * d + q);
        cd term = product(w.slope[c], d1[i]);
        if (curvature)
          term += product(w.curvatureWeight * 0.5 * w.curvature[c], r.d2[i] - moment2_ * r.g[i]);
        out[i] = term;
      }
      cd a = std::conj(e.conjTone[c]);
      a += product(r.iDelay[c], w.slope[c]) - w.curvatureWeight * 0.5 * moment2_ * w.curvature[c];
      out[toneAt_ + static_cast<std::size_t>(c)] = product(a, r.invAlpha[c]);
    }
  }
  finish(w);
}

const SpinToneTracker::Responses& SpinToneTracker::lookUp(double periodIn, bool curvature) {
  if (!(current_ && periodIn == periodIn_)) {
    periodIn_ = periodIn;
    // The period quantised to 1e-6 of itself: the kernel sums are evaluated once per quantum
    // (O(Nkern Nshift) each) and not at every window, whose spin period from the sun pulses
    // differs in the last digits (perf: that was 95 % of `staff calibrate` with tracking). A
    // relative 1e-6 in omega moves the corrections, themselves at most tens of nT, by less than
    // 1e-4 nT.
    const double periodS = std::exp(std::round(std::log(periodIn) * 1e6) * 1e-6);
    current_ = nullptr;
    for (Responses& r : cache_)
      if (r.periodS == periodS) current_ = &r;
    if (!current_) {
      if (cache_.size() < kCachedPeriods) {
        current_ = &cache_.emplace_back();
      } else {
        current_ = &*std::min_element(
            cache_.begin(), cache_.end(),
            [](const Responses& a, const Responses& b) { return a.used < b.used; });
      }
      Responses& r = *current_;
      r.periodS = periodS;
      r.curvature = false;
      kernelSums(r, false);
      const double f = 1.0 / periodS;
      for (int c = 0; c < 3; ++c) {
        // alpha' = d alpha / d omega by a central difference over +-1 % of the spin frequency.
        const double h = 0.01 * f;
        const cd alpha = cal_.alpha(c, f);
        const cd dAlpha =
            (cal_.alpha(c, f + h) - cal_.alpha(c, f - h)) / (2.0 * std::numbers::pi * 2.0 * h);
        r.invAlpha[c] = 1.0 / alpha;  // the windows multiply (a complex division is ~10x a product)
        r.delay[c] = dAlpha * r.invAlpha[c];
        r.iDelay[c] = cd(0.0, 1.0) * r.delay[c];
      }
    }
  }
  current_->used = ++uses_;
  if (curvature && !current_->curvature) {
    kernelSums(*current_, true);
    current_->curvature = true;
  }
  return *current_;
}

void SpinToneTracker::kernelSums(Responses& r, bool curvature) const {
  const CalibrationParams& p = cal_.params();
  const KernelSet& ks = cal_.kernels();
  const double fs = cal_.sampleRateHz();
  const int n = p.nkern, d = p.nshift;
  const double omega = 2.0 * std::numbers::pi * (1.0 / r.periodS);
  auto& first = curvature ? r.g : r.d1;
  first.assign(static_cast<std::size_t>(3 * d), 0.0);
  if (curvature) r.d2.assign(static_cast<std::size_t>(3 * d), 0.0);
  const cd step = std::polar(1.0, omega / fs);
  for (int c = 0; c < 3; ++c) {
    for (int q = 0; q < d; ++q) {
      const double* g = ks.components[c].kernels[q].data();
      const int pos = p.firstKept() + q;
      cd s0 = 0.0, s1 = 0.0, s2 = 0.0, z;
      for (int j = 0; j < n; ++j) {
        if (j % 256 == 0) z = std::polar(1.0, omega * (j - pos) / fs);  // phasor re-anchored
        const cd gz = g[j] * z;
        if (curvature) {
          s0 += gz;
          s2 += tau2_[static_cast<std::size_t>(j)] * gz;
        } else {
          s1 += tau_[static_cast<std::size_t>(j)] * gz;
        }
        z *= step;
      }
      const auto i = static_cast<std::size_t>(c * d + q);
      if (curvature) {
        r.g[i] = s0;
        r.d2[i] = s2;
      } else {
        r.d1[i] = s1;
      }
    }
  }
}

}  // namespace staff::calibration
