// Calibration parameters and presets.
#include "calibration/CalibrationParams.hpp"

#include <sstream>

#include "core/Error.hpp"

namespace staff::calibration {

std::string_view fitModelName(FitModel m) {
  switch (m) {
    case FitModel::kSpinTone: return "spin_tone";
    case FitModel::kMean: return "mean";
    case FitModel::kNone: return "none";
  }
  return "unknown";
}
std::string_view fitWeightsName(FitWeights w) { return w == FitWeights::kWindow ? "window" : "uniform"; }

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
  if (s == "window") out = FitWeights::kWindow;
  else if (s == "uniform") out = FitWeights::kUniform;
  else return false;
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

CalibrationParams CalibrationParams::preset(std::string_view name, core::BitRate rate) {
  if (name == "caa") return caa(rate);
  if (name == "themis") return themis(rate);
  throw core::ConfigError("calibration.preset", "unknown preset '" + std::string(name) + "'",
                          "use caa or themis");
}

double CalibrationParams::fMaxFor(double sampleRateHz) const {
  return fMaxHz > 0.0 ? fMaxHz : sampleRateHz / 2.0;
}

void CalibrationParams::validate(double fs, const std::string& prefix) const {
  if (nkern < 16 || nkern > (1 << 20))
    throw core::ConfigError(prefix + ".nkern", "must be 16..1048576 (got " + std::to_string(nkern) + ")",
                            "use 1024 for NBR or 4096 for HBR (paper Table 1)");
  if (nshift < 1 || nshift > nkern / 4)
    throw core::ConfigError(prefix + ".nshift", "must be 1..Nkern/4 (got " + std::to_string(nshift) + ")",
                            "use 2 (paper Table 1)");
  window.validate();
  if (!(fCutHz > 0.0) || fCutHz >= fs / 2.0)
    throw core::ConfigError(prefix + ".f_cut_hz", "must be > 0 and below Nyquist",
                            "use 0.1 (paper Sect. 6.3.2)");
  if (fMaxHz < 0.0 || (fMaxHz > 0.0 && (fMaxHz <= fCutHz || fMaxHz > fs / 2.0)))
    throw core::ConfigError(prefix + ".f_max_hz", "must be 0 (Nyquist) or in (f_cut, Nyquist]",
                            "use 0 to keep everything up to Nyquist");
  if (minGainVPerNt < 0.0)
    throw core::ConfigError(prefix + ".min_gain_v_per_nt", "must be >= 0", "use 0 (off) or 1e-6 (THEMIS)");
  if (fit == FitModel::kSpinTone && nkern < 8)
    throw core::ConfigError(prefix + ".nkern", "too short for a spin fit", "use at least one spin period");
}

std::string CalibrationParams::describe() const {
  std::ostringstream s;
  s.precision(17);
  s << "nkern=" << nkern << ";nshift=" << nshift << ";window=" << windowKindName(window.kind)
    << ";sigma=" << window.gaussianSigmaFraction << ";ramp=" << window.rampFraction << ";f_cut=" << fCutHz
    << ";f_max=" << fMaxHz << ";fit=" << fitModelName(fit) << ";weights=" << fitWeightsName(fitWeights)
    << ";interp=" << (interpolation == Interpolation::kLogGainPhase ? "log" : "linear")
    << ";min_gain=" << minGainVPerNt;
  return s.str();
}

}  // namespace staff::calibration
