// Tracking of the spin tone from window to window (docs/calibration.md 10), beyond the paper: the
// window fit takes the field as constant over the window, but the instrument turns a changing
// field at the spin frequency into a tone whose envelope is not the field's (a changing field B(t)
// gives volts alpha B - i alpha' dB/dt, alpha' = d alpha / d omega). Without this, the waveform
// and the DC field carry an error of about |alpha'/alpha| dB0/dt (1.1 s x dB0/dt with the model
// tables at 0.25 Hz). The tracker estimates the slope S of each component's fitted tone from the
// fits of the windows one and two spin periods earlier, and gives the corrections: the kernel's
// output of the linear part S tau of the tone, and the DC field's envelope term.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <cstdint>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "calibration/Calibration.hpp"
#include "calibration/WindowFit.hpp"

namespace staff::calibration {

// Used by both calibrators, window by window in order, so that both give the same numbers.
// State: the complex tones of the last two spin periods of windows (a ring) and, per spin period
// value, the kernels' responses to a linearly growing tone. Not thread-safe.
//
// The tracking is evaluated in full at the update windows only (M =
// CalibrationParams::toneTrackingStride; docs/calibration.md 10): at every window while the last
// update was not known, then every M windows on a grid anchored in time (setWindowOrigin). There
// the slope, curvature, flag, curvature weight, output terms and tone are those of window k. At the
// M - 1 windows after an update the flag and weight are held, and the output terms and the tone
// (nT) advance by 1/M of their change between the last two updates (a causal linear extrapolation;
// held when the update before was not known). M = 1 is the tracking of every window (the definition
// before the stride, bit for bit). Evaluated at every window the tracking was 15 % of the staff
// preset's deconvolver; what is left between updates is the ring entry and 3 Nshift + 3 complex
// additions.
class SpinToneTracker {
 public:
  // windowFits: the fits tracked are the windows' own, not a fit span's (KernelSet::fitMoment2).
  explicit SpinToneTracker(const Calibration& calibration, bool windowFits = false);

  // One window's tracking: the slope of each component's tone (volts per second, complex
  // amplitude A = theta_1 - i theta_2 of theta_1 cos phi + theta_2 sin phi) when it is known.
  struct Window {
    // The last update window and those 1 and 2 spin periods before it were fitted, and so is
    // this window.
    bool known = false;
    std::array<std::complex<double>, 3> slope{};      // dA/dt, V/s (at the last update)
    std::array<std::complex<double>, 3> curvature{};  // d2A/dt2, V/s^2 (of the three points)
    bool changing = false;  // the fit's expected waveform error above params.toneChangeFlagNt
    // Weight of the curvature terms, 0 .. 1: 0 up to the flag's threshold, 1 from twice it (a
    // continuous blend). The curvature's estimate carries the fit's leakage of waves near the spin
    // frequency several times over, so it is used only where the field changes fast.
    double curvatureWeight = 0.0;
  };
  // Window k, in increasing k (a gap in k or a new segment after reset() restarts the history).
  // The result stays valid until the next push or reset. Inline: the windows between updates.
  const Window& push(std::int64_t k, const WindowFit& fit, double periodS) {
    if (!(k == lastK_ + 1 && held_.known && gridPhase_ + 1 < stride_))
      return pushUpdate(k, fit, periodS);
    // Between updates: the window's tone into the ring, the flag and weight held, the terms and
    // correction extrapolated.
    ++gridPhase_;
    lastK_ = k;
    lastSlot_ = lastSlot_ + 1 == ring_.size() ? 0 : lastSlot_ + 1;
    Entry& e = ring_[lastSlot_];
    e.set(k, fit, std::isfinite(periodS) && periodS > 0.0);
    now_.known = e.fitted;
    if (extrapolate_) {
      // The terms' doubles (a complex is two) plus their steps: the same sums as t[i] += step[i],
      // two at a time (the scalar loop was 85 instructions per window).
      double* t = reinterpret_cast<double*>(terms_.data());
      const double* step = reinterpret_cast<const double*>(steps_.data());
      const std::size_t n = 2 * terms_.size();
#if defined(__SSE2__)
      for (std::size_t i = 0; i < n; i += 2)
        _mm_storeu_pd(t + i, _mm_add_pd(_mm_loadu_pd(t + i), _mm_loadu_pd(step + i)));
#else
      for (std::size_t i = 0; i < n; ++i) t[i] += step[i];
#endif
    }
    return now_;
  }
  void reset();
  // The updates' grid (kept across reset()): window k of the segment is window w0 + k of a count
  // anchored in absolute time (the segment's first sample number since J2000 over Nshift), and
  // the updates after the tracking is known fall on the windows whose count is a multiple of M.
  // Two runs over the same samples that start at different places (a day file and a run over the
  // whole span) so update at the same windows and give the same output once two grid updates
  // have passed. 0 (the default, the reference calibrator's): the grid starts at window 0.
  void setWindowOrigin(std::int64_t w0) {
    origin_ = ((w0 % stride_) + stride_) % stride_;
  }

  // What the tracked envelope adds to the output of kept position q at fit phase phi (subtract it):
  // the kernel's response to the tone's linear part S tau and, weighted, to its quadratic part
  // C/2 (tau^2 - mu2), mu2 = sum u tau^2 / sum u of the fit weight (the constant fit's average of
  // C tau^2 / 2): Re(e^{i phi} T_cq), T_cq = S D1_q + w C/2 (D2_q - mu2 G_q), with
  // Dm_q = sum_j g^(q)_j tau_j^m e^{i omega (j - c_q) / fs}, tau_j = (j - (N-1)/2) / fs, G_q =
  // D0_q. terms() gives T_cq of the window last pushed at [c * Nshift + q] (at an update window;
  // extrapolated between, see above; meaningful when its `known`); the term of a sample is then
  // cos(phi) Re T_cq - sin(phi) Im T_cq.
  const std::complex<double>* terms() const {
    return terms_.data();
  }
  static double outputTerm(std::complex<double> term, double cosPhi, double sinPhi) {
    return cosPhi * term.real() - sinPhi * term.imag();
  }
  // The field's spin tone in nT at the window centre of the window last pushed, w its push():
  // A / alpha with A the fitted tone (Calibration::spinTone) where w is not known, else at an
  // update window (A + i alpha' S / alpha - w mu2 C / 2) / alpha, extrapolated between updates
  // as the terms (the fitted tone changes as smoothly from window to window as the corrections).
  std::array<std::complex<double>, 3> toneNt(const WindowFit& fit, const Window& w,
                                             double periodS) {
    std::array<std::complex<double>, 3> out;
    if (!fit.spinFitted) {
      out.fill({kUnknown, kUnknown});
    } else if (w.known) {
      std::copy_n(terms_.data() + toneAt_, 3, out.data());
    } else {
      const Responses& r = evaluateAt(periodS, false);
      for (int c = 0; c < 3; ++c)
        out[c] = product({fit.theta[c](1), -fit.theta[c](2)}, r.invAlpha[c]);
    }
    return out;
  }
  // The complex product the tracker uses, as GCC's inline expansion computes it, (ac - bd, ad +
  // bc), without its check for a NaN result and the call to libgcc's __muldc3 that follows one
  // (which recovers infinities; the tracker's operands are finite or NaN, whose products are NaN
  // either way): the same bits for every finite product (no FMA contraction on x86-64 without
  // -mfma; SpinToneTracker.ProductGivesTheBitsOfTheComplexOperator checks it). The tracker's 12 to
  // 21 products per window with their checks were 5 % of the staff preset's deconvolver.
  static std::complex<double> product(std::complex<double> a, std::complex<double> b) {
    return {a.real() * b.real() - a.imag() * b.imag(), a.real() * b.imag() + a.imag() * b.real()};
  }

 private:
  // What the corrections need at one (quantised) spin period: the kernels' responses D1 (always),
  // D2 and G (only once a window's curvature weight is positive: computed on first use), and
  // alpha, alpha'/alpha, i alpha'/alpha at the spin frequency.
  struct Responses {
    double periodS = 0.0;                         // the quantised period (0: unused slot)
    std::vector<std::complex<double>> d1, d2, g;  // per component and position, c * Nshift + q
    bool curvature = false;                       // d2 and g computed
    std::array<std::complex<double>, 3> invAlpha{}, delay{},
        iDelay{};            // 1/alpha, alpha'/alpha, i x it
    std::uint64_t used = 0;  // last use (least recently used is replaced)
  };
  // The responses at a window's spin period; `curvature`: D2 and G are needed too. Inline for the
  // common case, the period of the last call (three calls per window: push, outputTerms, toneNt).
  const Responses& evaluateAt(double periodS, bool curvature) {
    if (current_ && periodS == periodIn_ && (!curvature || current_->curvature)) {
      current_->used = ++uses_;
      return *current_;
    }
    return lookUp(periodS, curvature);
  }
  const Responses& lookUp(double periodS, bool curvature);

  // Kernel sums D_m of one component and position (m = 1, or m = 0 and 2 together), the same
  // phasor recurrence (re-anchored every 256 taps) for each.
  void kernelSums(Responses& r, bool curvature) const;

  const Calibration& cal_;
  double moment2_ = 0.0;            // sum u tau^2 / sum u of the fit weight, s^2
  std::vector<double> tau_, tau2_;  // tau_j = (j - (N-1)/2) / fs and tau_j^2, N entries
  struct Entry {
    std::int64_t k = -1;  // window index (-1: empty)
    bool fitted = false;
    // theta_1 + i theta_2 per component, V: the conjugate of the tone A (stored as the fit has
    // them, without a negation per window)
    std::array<std::complex<double>, 3> conjTone{};
    // Window k's entry: fitted when its fit is and the spin period is known.
    void set(std::int64_t window, const WindowFit& fit, bool periodKnown) {
      k = window;
      fitted = fit.spinFitted && periodKnown;
      for (int c = 0; c < 3; ++c) conjTone[c] = {fit.theta[c](1), fit.theta[c](2)};
    }
  };
  std::vector<Entry> ring_;  // entry of window k at k mod size; at least 2 L + 1 entries
  // An update window k (push's other windows): into the ring, then update().
  const Window& pushUpdate(std::int64_t k, const WindowFit& fit, double periodS);
  // The full tracking of update window k (its ring entry e at `slot`): held_, terms_ and their
  // steps to the windows after it.
  void update(std::int64_t k, const Entry& e, std::size_t slot, std::int64_t l, double periodS);
  int stride_ = 1;  // M
  // (k + origin_) mod M of the window last pushed: 0 at the update windows of the grid.
  int gridPhase_ = 0;
  std::int64_t origin_ = 0;     // setWindowOrigin's, mod M
  Window held_;                 // the last update's
  Window now_;                  // the window last pushed
  bool extrapolate_ = false;    // the steps are those between two known updates
  std::int64_t updatedK_ = -1;  // the last update window (-1: none since the reset)
  bool updatedKnown_ = false;   // whether it was known
  // The output terms T_cq at [c Nshift + q] and after them the tone in nT at [3 Nshift + c]
  // (toneNt); their values at the last known update, and their steps per window.
  std::vector<std::complex<double>> terms_, atUpdate_, steps_;
  std::size_t toneAt_ = 0;  // 3 Nshift
  std::int64_t lastK_ = -1;
  std::size_t lastSlot_ = 0;  // ring position of window lastK_ (k mod ring_.size())
  double lPeriod_ = 0.0;      // the period that gave l_ (0: none yet)
  std::int64_t l_ = 1;        // windows per spin period at lPeriod_
  // Responses of the last few quantised periods (a spin period wanders between a few quanta: the
  // kernel sums, O(Nkern Nshift), were 8 % of a staff calibration when made at each change).
  static constexpr std::size_t kCachedPeriods = 8;
  std::vector<Responses> cache_;  // at most kCachedPeriods
  std::uint64_t uses_ = 0;        // use counter for the replacement
  double periodIn_ = 0.0;         // the unquantised period of the last lookup
  Responses* current_ = nullptr;  // its responses (in cache_)
};

}  // namespace staff::calibration
