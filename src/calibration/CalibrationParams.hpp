// Parameters of the continuous calibration (paper Sect. 6.3-6.4, Table 1) and the presets: `caa`
// and `themis` (the paper's and SPEDAS's methods), `staff` (designed kernels, docs/calibration.md
// 9).
#pragma once

#include <algorithm>
#include <cstdint>
#include <string>
#include <string_view>

#include "calibration/TransferFunction.hpp"
#include "calibration/Window.hpp"
#include "core/BitRate.hpp"

namespace staff::calibration {

// What is fitted and removed from each window before deconvolution (paper 6.3.2, "Cleaning").
enum class FitModel {
  kSpinTone,  // [1, cos phi, sin phi]: offset and spin tone (CAA)
  kMean,      // [1]: the window's mean only (THEMIS preset)
  kNone,      // nothing removed
};
// Weights of the least-squares fit.
enum class FitWeights {
  kWindow,   // weighted by the calibration window w (default; see docs/calibration.md for why)
  kUniform,  // every valid sample alike (the paper's literal reading)
};

// How the Nshift FIR kernels are obtained from 1/alpha (docs/calibration.md 4 and 9).
enum class KernelDesign {
  kWindowedInverse,  // the paper (6.1, 6.4.2): Nkern-point IFFT of the masked 1/alpha, times w
  kLeastSquares,     // a weighted least-squares FIR fit of 1/alpha on a dense frequency grid
};

// The least-squares design (KernelDesign::kLeastSquares). Over a grid of gridDensity points per
// kernel bin (fs / Nkern) from 0 to Nyquist it minimises sum W(f) |G(f) - D(f)|^2, G the kernel's
// response: in the pass band [passBandStartHz, passBandEnd] D = 1/alpha, W = |alpha|^2 (the
// relative error); in the stop band below f_cut (and above f_max) D = 0, W = stopBandWeight
// |alpha(passBandStartHz)|^2 (|G| relative to the pass band's start); in the transition band
// (f_cut, passBandStartHz) D = T/alpha with T a raised cosine from 0 to 1 and W = transitionWeight
// |alpha|^2, so that |G| stays below |1/alpha| there; between passBandEnd and f_max D = 1/alpha,
// W = transitionWeight |alpha|^2 (near Nyquist a real kernel cannot follow the phase of 1/alpha:
// G(fs/2) is real).
struct LeastSquaresDesign {
  double passBandStartHz = 0.5;
  double passBandEndHz = 0.0;  // 0: 0.95 x Nyquist (or f_max when lower)
  double stopBandWeight = 10.0;
  double transitionWeight = 1e-3;
  int gridDensity = 8;

  double passBandEndFor(double fMaxHz, double sampleRateHz) const {
    return passBandEndHz > 0.0 ? passBandEndHz : std::min(fMaxHz, 0.95 * sampleRateHz / 2.0);
  }
};

// The weight of the window-weighted spin fit (FitWeights::kWindow), centred on the window and cut
// at its ends. Its leakage decides how close to the spin frequency a wave keeps its amplitude (the
// fit takes part of any wave within a few 1/width of it): docs/calibration.md 9 has the
// measurements.
enum class FitWindowKind {
  kKernelWindow,  // the calibration window w itself: the paper's coupling (caa, themis)
  kGaussian,      // exp(-((j - (N-1)/2) / (width fs))^2 / 2): width is sigma
  kHann,          // 0.5 + 0.5 cos(2 pi x), x = (j - (N-1)/2) / (width fs) in [-1/2, 1/2], 0
                  // outside: width is the full length (0: the window's, Nkern / fs)
  kBlackman,      // 0.42 + 0.5 cos(2 pi x) + 0.08 cos(4 pi x), x and width as kHann
  kKaiser,        // (I0(beta sqrt(1 - 4 x^2)) - 1) / (I0(beta) - 1), x and width as kHann (a Kaiser
                  // window without its pedestal, zero at its ends): beta trades the
                  // main lobe's width (sqrt(1 + (beta/pi)^2) / width from the spin frequency to its
                  // first zero) against the level of the side lobes
};
struct FitWindow {
  FitWindowKind kind = FitWindowKind::kKernelWindow;
  double widthS = 0.0;              // seconds ...
  double widthSpinPeriods = 0.0;    // ... or, when > 0, spin periods of nominalSpinPeriodS
  double nominalSpinPeriodS = 4.0;  // Cluster's 15 rpm (the kernels are fixed: a nominal period)
  double kaiserBeta = 6.0;          // kKaiser only

  double widthSeconds() const {
    return widthSpinPeriods > 0.0 ? widthSpinPeriods * nominalSpinPeriodS : widthS;
  }
};
std::string_view fitWindowKindName(FitWindowKind k);

// The spin fit's span beyond the kernel window (docs/calibration.md 9): the fit sums of window k
// are sum_m c_m x (the sums of window k + m S), m = -M..M, with S = round(stepS fs / Nshift)
// windows, M = round(spanS fs / (2 S Nshift)) and c_m = I0(beta sqrt(1 - (m / (M + 1))^2)) (a
// Kaiser comb). The fit's effective weight is the fit window u convolved with that comb, about
// Nkern + spanS fs samples long: its leakage, not the kernel window's length, then decides how near
// the spin frequency a wave is told from the tone. Outputs wait for window k + M S: M S Nshift
// samples (about spanS / 2) of latency more. spanS 0: the kernel window only (caa, themis, staff
// HBR).
struct FitSpan {
  double spanS = 0.0;
  double stepS = 2.0;
  double kaiserBeta = 7.0;
  // Where the span's fitted tone and the window's own differ by more than this (nT at the spin
  // frequency: the field changed within the span), the fit is blended towards the window's own
  // (fully from twice this) and the samples flagged SPIN_TONE_CHANGING; 0: off (SpanFit.hpp).
  double changeNt = 0.0;

  bool enabled() const { return spanS > 0.0; }
  int stepWindows(double sampleRateHz, int nshift) const;  // S
  int halfTaps(double sampleRateHz, int nshift) const;     // M (0 when off)
};

// The staff preset's CalibrationParams::toneTrackingStride per rate, windows (docs/calibration.md
// 10): HBR 16 (71 ms), NBR 8 (0.64 s).
inline constexpr int staffToneTrackingStride(core::BitRate rate) {
  return rate == core::BitRate::kHbr ? 16 : 8;
}

// Whether the spin tone's change from window to window is followed (SpinToneTracker.hpp).
enum class ToneTracking {
  kOff,    // the paper: the tone is constant over each window
  kSlope,  // its slope, from the fits one and two spin periods before, corrects output and DC field
};

std::string_view kernelDesignName(KernelDesign d);
bool parseKernelDesign(std::string_view s, KernelDesign& out);
std::string_view fitModelName(FitModel m);
std::string_view fitWeightsName(FitWeights w);
bool parseFitModel(std::string_view s, FitModel& out);
bool parseFitWeights(std::string_view s, FitWeights& out);

struct CalibrationParams {
  int nkern = 1024;     // window / kernel length (samples)
  int nshift = 2;       // window advance = central points kept per window
  WindowConfig window;  // weighting function w
  double fCutHz = 0.1;  // |f| below this is zeroed (1/alpha undefined near 0)
  double fMaxHz = 0.0;  // |f| above this is zeroed; 0 = Nyquist
  FitModel fit = FitModel::kSpinTone;
  FitWeights fitWeights = FitWeights::kWindow;
  Interpolation interpolation = Interpolation::kLogGainPhase;  // how tables are read
  double minGainVPerNt = 0.0;  // |alpha| below this is raised to it (THEMIS: 1e-6); 0 = off
  KernelDesign kernelDesign = KernelDesign::kWindowedInverse;
  LeastSquaresDesign leastSquares;                 // kernelDesign kLeastSquares only
  FitWindow fitWindow;                             // fitWeights kWindow only
  FitSpan fitSpan;                                 // fit kSpinTone with fitWeights kWindow only
  ToneTracking toneTracking = ToneTracking::kOff;  // fit kSpinTone only
  // Flag SPIN_TONE_CHANGING where the change of the spin tone (the DC field) across the window
  // makes the fit's expected waveform error exceed this, nT (SpinToneTracker); 0 = off.
  double toneChangeFlagNt = 0.0;
  // With the tracking or its flag: the tracking is evaluated in full every this many windows, its
  // flag held and its corrections extrapolated between (SpinToneTracker; docs/calibration.md 10);
  // 1: at every window.
  int toneTrackingStride = 1;

  // CAA (paper Table 1): gaussian window, Nkern 1024 (NBR) / 4096 (HBR), Nshift 2, f_cut 0.1 Hz,
  // spin-tone fit weighted by the window.
  static CalibrationParams caa(core::BitRate rate);
  // SPEDAS thm_cal_scm step 3: periodic Hann, Nkern = 8 x sample rate (mk = 8), every sample kept
  // (Nshift 1), |alpha| >= 1e-6, tables linear in f and clamped, no spin fit, window mean removed.
  static CalibrationParams themis(core::BitRate rate);
  // The project's recommended calibration: the CAA Nkern, Nshift and f_cut, least-squares kernels
  // and a spin fit weighted by its own window (Blackman at NBR, Kaiser beta 6.75 at HBR, the whole
  // window; at NBR over an 80 s Kaiser span of windows, FitSpan) whose tone is tracked from window
  // to window (chosen by measurement per rate, docs/calibration.md 9, 10).
  static CalibrationParams staff(core::BitRate rate);
  // By name ("caa", "themis" or "staff"); throws core::ConfigError for another name.
  static CalibrationParams preset(std::string_view name, core::BitRate rate);

  // Effective upper frequency for a sample rate (fMaxHz or Nyquist).
  double fMaxFor(double sampleRateHz) const;
  // First kept position in the window: Nkern/2 - Nshift/2 (the Nshift central points).
  int firstKept() const { return nkern / 2 - nshift / 2; }
  // Throws core::ConfigError naming `prefix`.field with the fix.
  void validate(double sampleRateHz, const std::string& prefix = "calibration") const;
  // Stable text of every parameter (hashed into the calibration id). The kernel design and the fit
  // window are described only when they differ from the paper's, so that caa and themis ids stay.
  std::string describe() const;
};

}  // namespace staff::calibration
