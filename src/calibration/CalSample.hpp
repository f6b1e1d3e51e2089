// Input and output samples of the calibrators (reference and streaming share them).
#pragma once

#include <array>
#include <cmath>
#include <complex>
#include <cstdint>
#include <limits>

#include "core/QualityFlags.hpp"

namespace staff::calibration {

inline constexpr double kUnknown = std::numeric_limits<double>::quiet_NaN();

// One vector sample of a segment, in SCS.
struct CalInputSample {
  std::array<double, 3> volts{};  // TM counts converted to volts (ICD 4), SCS x, y, z
  double fitPhaseRad = kUnknown;  // spin phase used as the fit basis phase; NaN = no spin model
  double spinPeriodS = kUnknown;  // spin period at this sample; NaN = unknown
  core::QualityFlags flags = 0;   // telemetry and spin-phase flags, carried to the output
};

// One calibrated vector sample, in SCS, without the DC field (paper 6.3.2, step 3).
struct CalOutputSample {
  std::int64_t index = 0;       // sample index in the segment
  std::array<double, 3> bNt{};  // calibrated waveform, nT
  // Spin tone of the sample's window per component, nT, as a complex amplitude C relative to the
  // fit phase: the spin-frame DC field along each SCS axis is Re(C e^{i phi}) (NaN when not
  // fitted).
  std::array<std::complex<double>, 3> toneNt{};
  double fitPhaseRad = kUnknown;  // the input fit phase of this sample
  // cos and sin of fitPhaseRad as the fit used them (std::cos, std::sin; NaN where the phase is
  // unknown or infinite): e^{i phi} without a sincos per sample in the pipeline.
  double fitCos = kUnknown, fitSin = kUnknown;
  core::QualityFlags flags = 0;

  // Sets fitPhaseRad and its cos and sin (cs, sn: std::cos and std::sin of phi, given by the caller
  // that has them already; ignored when phi is not finite, whose cos and sin are NaN).
  void setFitPhase(double phi, double cs, double sn) {
    fitPhaseRad = phi;
    const bool known = std::isfinite(phi);
    fitCos = known ? cs : kUnknown;
    fitSin = known ? sn : kUnknown;
  }
  // The spinning-frame DC field along each SCS axis at this sample (nT): Re(C_i e^{i phi}), with
  // e^{i phi} = (fitCos, fitSin), the value std::polar(1, phi) gives.
  std::array<double, 3> dcScsNt() const {
    std::array<double, 3> out{};
    const std::complex<double> e(fitCos, fitSin);
    for (int i = 0; i < 3; ++i) out[i] = (toneNt[i] * e).real();
    return out;
  }
};

}  // namespace staff::calibration
