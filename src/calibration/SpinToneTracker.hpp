// Tracking of the spin tone from window to window (docs/calibration.md 10), beyond the paper: the
// window fit takes the field as constant over the window, but the instrument turns a changing
// field at the spin frequency into a tone whose envelope is not the field's (a changing field B(t)
// gives volts alpha B - i alpha' dB/dt, alpha' = d alpha / d omega). Without this, the waveform
// and the DC field carry an error of about |alpha'/alpha| dB0/dt (1.1 s x dB0/dt with the model
// tables at 0.25 Hz). The tracker estimates the slope S of each component's fitted tone from the
// fits of the windows one and two spin periods earlier, and gives the corrections: the kernel's
// output of the linear part S tau of the tone, and the DC field's envelope term.
#pragma once

#include <array>
#include <complex>
#include <cstdint>
#include <vector>

#include "calibration/Calibration.hpp"
#include "calibration/WindowFit.hpp"

namespace staff::calibration {

// Used by both calibrators, window by window in order, so that both give the same numbers.
// State: the complex tones of the last two spin periods of windows (a ring) and, per spin period
// value, the kernels' responses to a linearly growing tone. Not thread-safe.
class SpinToneTracker {
 public:
  // windowFits: the fits tracked are the windows' own, not a fit span's (KernelSet::fitMoment2).
  explicit SpinToneTracker(const Calibration& calibration, bool windowFits = false);

  // One window's tracking: the slope of each component's tone (volts per second, complex
  // amplitude A = theta_1 - i theta_2 of theta_1 cos phi + theta_2 sin phi) when it is known.
  struct Window {
    bool known = false;  // the window and those 1 and 2 spin periods before it were fitted
    std::array<std::complex<double>, 3> slope{};      // dA/dt, V/s
    std::array<std::complex<double>, 3> curvature{};  // d2A/dt2, V/s^2 (of the three points)
    bool changing = false;  // the fit's expected waveform error above params.toneChangeFlagNt
    // Weight of the curvature terms, 0 .. 1: 0 up to the flag's threshold, 1 from twice it (a
    // continuous blend). The curvature's estimate carries the fit's leakage of waves near the spin
    // frequency several times over, so it is used only where the field changes fast.
    double curvatureWeight = 0.0;
  };
  // Window k, in increasing k (a gap in k or a new segment after reset() restarts the history).
  Window push(std::int64_t k, const WindowFit& fit, double periodS);
  void reset();

  // What the tracked envelope adds to the output of kept position q at fit phase phi (subtract it):
  // the kernel's response to the tone's linear part S tau and, weighted, to its quadratic part
  // C/2 (tau^2 - mu2), mu2 = sum u tau^2 / sum u of the fit weight (the constant fit's average of
  // C tau^2 / 2): Re(e^{i phi} T_cq), T_cq = S D1_q + w C/2 (D2_q - mu2 G_q), with
  // Dm_q = sum_j g^(q)_j tau_j^m e^{i omega (j - c_q) / fs}, tau_j = (j - (N-1)/2) / fs, G_q =
  // D0_q. outputTerms gives T_cq of one window at [c * Nshift + q] (zeros when the slope is not
  // known); the term of a sample is then cos(phi) Re T_cq - sin(phi) Im T_cq.
  void outputTerms(const Window& w, double periodS, std::vector<std::complex<double>>& terms);
  static double outputTerm(std::complex<double> term, double cosPhi, double sinPhi) {
    return cosPhi * term.real() - sinPhi * term.imag();
  }
  // The field's spin tone in nT at the window centre: (A - w mu2 C / 2 + i alpha' S / alpha) /
  // alpha, with A the fitted tone (Calibration::spinTone gives A / alpha).
  std::array<std::complex<double>, 3> toneNt(const WindowFit& fit, const Window& w, double periodS);
  // The complex product the tracker uses: a b as the operator computes it for finite operands,
  // without the operator's NaN check (exposed for its test).
  static std::complex<double> product(std::complex<double> a, std::complex<double> b);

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
    std::array<std::complex<double>, 3> tone{};  // A per component, V
  };
  std::vector<Entry> ring_;  // entry of window k at k mod size; at least 2 L + 1 entries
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
