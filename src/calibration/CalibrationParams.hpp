// Parameters of the continuous calibration (paper Sect. 6.3-6.4, Table 1) and the two presets.
#pragma once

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

std::string_view fitModelName(FitModel m);
std::string_view fitWeightsName(FitWeights w);
bool parseFitModel(std::string_view s, FitModel& out);
bool parseFitWeights(std::string_view s, FitWeights& out);

struct CalibrationParams {
  int nkern = 1024;                 // window / kernel length (samples)
  int nshift = 2;                   // window advance = central points kept per window
  WindowConfig window;              // weighting function w
  double fCutHz = 0.1;              // |f| below this is zeroed (1/alpha undefined near 0)
  double fMaxHz = 0.0;              // |f| above this is zeroed; 0 = Nyquist
  FitModel fit = FitModel::kSpinTone;
  FitWeights fitWeights = FitWeights::kWindow;
  Interpolation interpolation = Interpolation::kLogGainPhase;  // how tables are read
  double minGainVPerNt = 0.0;       // |alpha| below this is raised to it (THEMIS: 1e-6); 0 = off

  // CAA (paper Table 1): gaussian window, Nkern 1024 (NBR) / 4096 (HBR), Nshift 2, f_cut 0.1 Hz,
  // spin-tone fit weighted by the window.
  static CalibrationParams caa(core::BitRate rate);
  // SPEDAS thm_cal_scm step 3: periodic Hann, Nkern = 8 x sample rate (mk = 8), every sample kept
  // (Nshift 1), |alpha| >= 1e-6, tables linear in f and clamped, no spin fit, window mean removed.
  static CalibrationParams themis(core::BitRate rate);
  // By name ("caa" or "themis"); throws core::ConfigError for another name.
  static CalibrationParams preset(std::string_view name, core::BitRate rate);

  // Effective upper frequency for a sample rate (fMaxHz or Nyquist).
  double fMaxFor(double sampleRateHz) const;
  // First kept position in the window: Nkern/2 - Nshift/2 (the Nshift central points).
  int firstKept() const { return nkern / 2 - nshift / 2; }
  // Throws core::ConfigError naming `prefix`.field with the fix.
  void validate(double sampleRateHz, const std::string& prefix = "calibration") const;
  // Stable text of every parameter (hashed into the calibration id).
  std::string describe() const;
};

}  // namespace staff::calibration
