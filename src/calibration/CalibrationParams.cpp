// Calibration parameters and presets.
#include "calibration/CalibrationParams.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/Error.hpp"

namespace staff::calibration {

std::string_view kernelDesignName(KernelDesign d) {
  return d == KernelDesign::kLeastSquares ? "least_squares" : "windowed_inverse";
}
bool parseKernelDesign(std::string_view s, KernelDesign& out) {
  if (s == "windowed_inverse")
    out = KernelDesign::kWindowedInverse;
  else if (s == "least_squares")
    out = KernelDesign::kLeastSquares;
  else
    return false;
  return true;
}

std::string_view fitWindowKindName(FitWindowKind k) {
  switch (k) {
    case FitWindowKind::kKernelWindow:
      return "kernel_window";
    case FitWindowKind::kGaussian:
      return "gaussian";
    case FitWindowKind::kHann:
      return "hann";
    case FitWindowKind::kBlackman:
      return "blackman";
    case FitWindowKind::kKaiser:
      return "kaiser";
  }
  return "unknown";
}

std::string_view fitModelName(FitModel m) {
  switch (m) {
    case FitModel::kSpinTone:
      return "spin_tone";
    case FitModel::kMean:
      return "mean";
    case FitModel::kNone:
      return "none";
  }
  return "unknown";
}
std::string_view fitWeightsName(FitWeights w) {
  return w == FitWeights::kWindow ? "window" : "uniform";
}

bool parseFitModel(std::string_view s, FitModel& out) {
  for (FitModel m : {FitModel::kSpinTone, FitModel::kMean, FitModel::kNone}) {
    if (fitModelName(m) == s) {
      out = m;
      return true;
    }
  }
  return false;
}
bool parseFitWeights(std::string_view s, FitWeights& out) {
  if (s == "window")
    out = FitWeights::kWindow;
  else if (s == "uniform")
    out = FitWeights::kUniform;
  else
    return false;
  return true;
}

CalibrationParams CalibrationParams::caa(core::BitRate rate) {
  CalibrationParams p;
  p.nkern = rate == core::BitRate::kNbr ? 1024 : 4096;
  p.nshift = 2;
  p.window.kind = WindowKind::kGaussian;
  p.fCutHz = 0.1;
  p.fit = FitModel::kSpinTone;
  p.fitWeights = FitWeights::kWindow;
  p.interpolation = Interpolation::kLogGainPhase;
  return p;
}

CalibrationParams CalibrationParams::themis(core::BitRate rate) {
  CalibrationParams p;
  p.nkern = static_cast<int>(8 * core::sampleRateHz(rate));  // mk = 8: 200 (NBR), 3600 (HBR)
  p.nshift = 1;
  p.window.kind = WindowKind::kHann;
  p.fCutHz = 0.1;
  p.fit = FitModel::kMean;
  p.fitWeights = FitWeights::kUniform;
  p.interpolation = Interpolation::kLinearComplex;
  p.minGainVPerNt = 1e-6;
  return p;
}

CalibrationParams CalibrationParams::staff(core::BitRate rate) {
  CalibrationParams p = caa(rate);
  p.kernelDesign = KernelDesign::kLeastSquares;
  // Measured per rate (docs/calibration.md 9): the pass band from 0.5 Hz (HBR) / 0.2 Hz (NBR),
  // where the transition from f_cut still leaves the kernel's error below 0.5 %.
  p.leastSquares.passBandStartHz = rate == core::BitRate::kNbr ? 0.2 : 0.5;
  p.leastSquares.stopBandWeight = 10.0;
  p.leastSquares.transitionWeight = 1e-3;
  p.leastSquares.gridDensity = 8;
  // The whole window (40.96 s NBR, 9.10 s HBR), measured per rate (docs/calibration.md 9): Blackman
  // at NBR (every wave from 0.07 Hz of the spin frequency on within 0.1 %), the pedestal-free
  // Kaiser of beta 6.75 at HBR (0.5 Hz within 0.5 %, from 1 Hz within 0.1 %, at most 0.56 %
  // between).
  p.fitWindow.kind =
      rate == core::BitRate::kNbr ? FitWindowKind::kBlackman : FitWindowKind::kKaiser;
  p.fitWindow.kaiserBeta = 6.75;
  p.fitWindow.widthS = 0.0;
  // NBR: the fit over an 80 s Kaiser span of windows (121 s in all): every wave from 0.033 Hz of
  // the spin frequency on within 0.1 % of the fit's leakage, at 40 s more latency
  // (docs/calibration.md 9). HBR: the window alone (its waves start at 0.5 Hz, 0.25 Hz from the
  // spin).
  if (rate == core::BitRate::kNbr) {
    p.fitSpan.spanS = 80.0;
    p.fitSpan.stepS = 2.0;
    p.fitSpan.kaiserBeta = 7.0;
    // Where the span's tone and the window's own differ by more than 2 nT the field changed
    // within the span: the window's own fit and tracking (docs/calibration.md 10), as before the
    // span. Near-spin waves of up to 4 nT at 0.03 Hz from it stay below (their leak into the own
    // fit is 45 %).
    p.fitSpan.changeNt = 2.0;
  }
  p.toneTracking = ToneTracking::kSlope;
  p.toneChangeFlagNt = 0.5;
  p.toneTrackingStride = staffToneTrackingStride(rate);
  return p;
}

int FitSpan::stepWindows(double fs, int nshift) const {
  return std::max(1, static_cast<int>(std::lround(stepS * fs / nshift)));
}

int FitSpan::halfTaps(double fs, int nshift) const {
  if (!enabled()) return 0;
  return std::max(
      1, static_cast<int>(std::lround(spanS * fs / (2.0 * stepWindows(fs, nshift) * nshift))));
}

CalibrationParams CalibrationParams::preset(std::string_view name, core::BitRate rate) {
  if (name == "caa") return caa(rate);
  if (name == "themis") return themis(rate);
  if (name == "staff") return staff(rate);
  throw core::ConfigError("calibration.preset", "unknown preset '" + std::string(name) + "'",
                          "use caa, themis or staff");
}

double CalibrationParams::fMaxFor(double sampleRateHz) const {
  return fMaxHz > 0.0 ? fMaxHz : sampleRateHz / 2.0;
}

// About 100 lines: one check per field, each with its own message and fix beside it (the Yamcs
// `Spec` idea); split, the fields' rules would be spread over helpers that each name one field.
void CalibrationParams::validate(double fs, const std::string& prefix) const {
  if (nkern < 16 || nkern > (1 << 20))
    throw core::ConfigError(prefix + ".nkern",
                            "must be 16..1048576 (got " + std::to_string(nkern) + ")",
                            "use 1024 for NBR or 4096 for HBR (paper Table 1)");
  if (nshift < 1 || nshift > nkern / 4)
    throw core::ConfigError(prefix + ".nshift",
                            "must be 1..Nkern/4 (got " + std::to_string(nshift) + ")",
                            "use 2 (paper Table 1)");
  window.validate();
  if (!(fCutHz > 0.0) || fCutHz >= fs / 2.0)
    throw core::ConfigError(prefix + ".f_cut_hz", "must be > 0 and below Nyquist",
                            "use 0.1 (paper Sect. 6.3.2)");
  if (fMaxHz < 0.0 || (fMaxHz > 0.0 && (fMaxHz <= fCutHz || fMaxHz > fs / 2.0)))
    throw core::ConfigError(prefix + ".f_max_hz", "must be 0 (Nyquist) or in (f_cut, Nyquist]",
                            "use 0 to keep everything up to Nyquist");
  if (minGainVPerNt < 0.0)
    throw core::ConfigError(prefix + ".min_gain_v_per_nt", "must be >= 0",
                            "use 0 (off) or 1e-6 (THEMIS)");
  if (fit == FitModel::kSpinTone && nkern < 8)
    throw core::ConfigError(prefix + ".nkern", "too short for a spin fit",
                            "use at least one spin period");
  if (kernelDesign == KernelDesign::kLeastSquares) {
    const LeastSquaresDesign& ls = leastSquares;
    const std::string f = prefix + ".least_squares.";
    if (!(ls.passBandStartHz > fCutHz && ls.passBandStartHz < fMaxFor(fs)))
      throw core::ConfigError(f + "pass_band_start_hz", "must be above f_cut_hz and below f_max",
                              "use 0.5 (HBR) or 0.2 (NBR), the staff preset's");
    if (ls.passBandEndHz != 0.0 &&
        !(ls.passBandEndHz > ls.passBandStartHz && ls.passBandEndHz <= fMaxFor(fs)))
      throw core::ConfigError(f + "pass_band_end_hz",
                              "must be 0 (0.95 x Nyquist) or in (pass_band_start_hz, f_max]",
                              "use 0");
    if (!(ls.stopBandWeight > 0.0 && ls.stopBandWeight <= 1e6))
      throw core::ConfigError(f + "stop_band_weight", "must be in (0, 1e6]",
                              "use 10 (the staff preset's)");
    if (!(ls.transitionWeight > 0.0 && ls.transitionWeight <= 1e3))
      throw core::ConfigError(f + "transition_weight", "must be in (0, 1000]",
                              "use 0.001 (the staff preset's)");
    if (ls.gridDensity < 2 || ls.gridDensity > 64)
      throw core::ConfigError(f + "grid_density", "must be 2..64 grid points per kernel bin",
                              "use 8 (the staff preset's)");
  }
  if (toneTracking != ToneTracking::kOff && fit != FitModel::kSpinTone)
    throw core::ConfigError(prefix + ".tone_tracking",
                            "tracks the spin tone, but fit is not SPIN_TONE",
                            "write tone_tracking: OFF, or fit: SPIN_TONE");
  if (!(toneChangeFlagNt >= 0.0 && toneChangeFlagNt <= 1e6) ||
      (toneChangeFlagNt > 0.0 && fit != FitModel::kSpinTone))
    throw core::ConfigError(prefix + ".tone_change_flag_nt",
                            "must be 0 (off) or an error in (0, 1e6] nT with fit SPIN_TONE",
                            "use 0, or the staff preset's value");
  if (toneTrackingStride < 1 || toneTrackingStride > 4096)
    throw core::ConfigError(prefix + ".tone_tracking_stride", "must be 1..4096 windows",
                            "use the staff preset's value");
  if (fitWindow.kind != FitWindowKind::kKernelWindow) {
    const std::string f = prefix + ".fit_window.";
    if (fitWeights == FitWeights::kUniform)
      throw core::ConfigError(prefix + ".fit_weights",
                              "a fit window is set but fit_weights is UNIFORM",
                              "write fit_weights: WINDOW, or fit_window { shape: KERNEL_WINDOW }");
    if (fitWindow.widthS < 0.0 || fitWindow.widthSpinPeriods < 0.0 ||
        (fitWindow.widthSpinPeriods > 0.0 && fitWindow.widthS > 0.0))
      throw core::ConfigError(f + "width_spin_periods",
                              "set either width_s or width_spin_periods, not below 0",
                              "keep one of the two");
    if (!(fitWindow.nominalSpinPeriodS >= 0.5 && fitWindow.nominalSpinPeriodS <= 60.0))
      throw core::ConfigError(f + "nominal_spin_period_s", "must be in [0.5, 60] s",
                              "use 4 (Cluster)");
    const double width = fitWindow.widthSeconds(), windowS = nkern / fs;
    if (fitWindow.kind == FitWindowKind::kGaussian && !(width * fs >= 2.0 && width <= 1e4))
      throw core::ConfigError(f + "width_s",
                              "the gaussian's sigma must be at least 2 samples and at most 1e4 s",
                              "use a sigma of a few seconds");
    if (fitWindow.kind == FitWindowKind::kKaiser &&
        !(fitWindow.kaiserBeta >= 0.5 && fitWindow.kaiserBeta <= 50.0))
      throw core::ConfigError(f + "kaiser_beta", "must be in [0.5, 50]",
                              "use the staff preset's value");
    if (fitWindow.kind != FitWindowKind::kGaussian && width != 0.0 &&
        !(width * fs >= 8.0 && width <= windowS))
      throw core::ConfigError(
          f + "width_s",
          "a Hann, Blackman or Kaiser fit window's length must be 8 samples to Nkern / fs = " +
              std::to_string(windowS) + " s",
          "use 0 (the whole window, the staff preset's)");
  }
  if (fitSpan.spanS != 0.0) {
    const std::string f = prefix + ".fit_span.";
    if (!(fitSpan.spanS > 0.0 && fitSpan.spanS <= 3600.0))
      throw core::ConfigError(f + "span_s", "must be 0 (the kernel window only) or in (0, 3600] s",
                              "use 80 (the staff preset's at NBR) or 0");
    if (fit != FitModel::kSpinTone || fitWeights != FitWeights::kWindow)
      throw core::ConfigError(f + "span_s",
                              "a fit span needs fit SPIN_TONE with fit_weights WINDOW",
                              "write span_s: 0, or fit: SPIN_TONE and fit_weights: WINDOW");
    // The comb's step must be short beside the window: the comb's spectrum repeats every 1 / step,
    // and only the fit window's own leakage stops the waves there.
    if (!(fitSpan.stepS > 0.0 && fitSpan.stepS * fs <= nkern / 8.0))
      throw core::ConfigError(
          f + "step_s",
          "must be in (0, Nkern / (8 fs)] = (0, " + std::to_string(nkern / (8.0 * fs)) + "] s",
          "use 2 (the staff preset's at NBR)");
    if (!(fitSpan.changeNt >= 0.0 && fitSpan.changeNt <= 1e6))
      throw core::ConfigError(f + "change_nt", "must be 0 (off) or in (0, 1e6] nT",
                              "use the staff preset's value");
    if (!(fitSpan.kaiserBeta >= 0.0 && fitSpan.kaiserBeta <= 50.0))
      throw core::ConfigError(f + "kaiser_beta", "must be in [0, 50]",
                              "use 7 (the staff preset's)");
  }
}

std::string CalibrationParams::describe() const {
  std::ostringstream s;
  s.precision(17);
  s << "nkern=" << nkern << ";nshift=" << nshift << ";window=" << windowKindName(window.kind)
    << ";sigma=" << window.gaussianSigmaFraction << ";ramp=" << window.rampFraction
    << ";f_cut=" << fCutHz << ";f_max=" << fMaxHz << ";fit=" << fitModelName(fit)
    << ";weights=" << fitWeightsName(fitWeights)
    << ";interp=" << (interpolation == Interpolation::kLogGainPhase ? "log" : "linear")
    << ";min_gain=" << minGainVPerNt;
  if (kernelDesign != KernelDesign::kWindowedInverse) {
    s << ";design=" << kernelDesignName(kernelDesign) << ";f_pass=" << leastSquares.passBandStartHz
      << ";f_pass_end=" << leastSquares.passBandEndHz << ";w_stop=" << leastSquares.stopBandWeight
      << ";w_trans=" << leastSquares.transitionWeight << ";grid=" << leastSquares.gridDensity;
  }
  if (toneTracking != ToneTracking::kOff) s << ";tracking=slope";
  if (toneChangeFlagNt > 0.0) s << ";tone_flag=" << toneChangeFlagNt;
  if ((toneTracking != ToneTracking::kOff || toneChangeFlagNt > 0.0) && toneTrackingStride != 1)
    s << ";tracking_stride=" << toneTrackingStride;
  if (fitWindow.kind != FitWindowKind::kKernelWindow)
    s << ";fit_window=" << fitWindowKindName(fitWindow.kind)
      << ";fit_width_s=" << fitWindow.widthSeconds();
  if (fitWindow.kind == FitWindowKind::kKaiser) s << ";fit_beta=" << fitWindow.kaiserBeta;
  if (fitSpan.enabled())
    s << ";fit_span_s=" << fitSpan.spanS << ";fit_span_step_s=" << fitSpan.stepS
      << ";fit_span_beta=" << fitSpan.kaiserBeta << ";fit_span_change=" << fitSpan.changeNt;
  return s.str();
}

}  // namespace staff::calibration
