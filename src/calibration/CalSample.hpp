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
  std::array<double, 3> volts{};   // TM counts converted to volts (ICD 4), SCS x, y, z
  double fitPhaseRad = kUnknown;   // spin phase used as the fit basis phase; NaN = no spin model
  double spinPeriodS = kUnknown;   // spin period at this sample; NaN = unknown
  core::QualityFlags flags = 0;    // telemetry and spin-phase flags, carried to the output
};

// One calibrated vector sample, in SCS, without the DC field (paper 6.3.2, step 3).
struct CalOutputSample {
  std::int64_t index = 0;                   // sample index in the segment
  std::array<double, 3> bNt{};              // calibrated waveform, nT
  // Spin tone of the sample's window per component, nT, as a complex amplitude C relative to the
  // fit phase: the spin-frame DC field along each SCS axis is Re(C e^{i phi}) (NaN when not fitted).
  std::array<std::complex<double>, 3> toneNt{};
  double fitPhaseRad = kUnknown;            // the input fit phase of this sample
  core::QualityFlags flags = 0;

  // The spinning-frame DC field along each SCS axis at this sample (nT): Re(C_i e^{i phi}).
  std::array<double, 3> dcScsNt() const {
    std::array<double, 3> out{};
    const std::complex<double> e = std::polar(1.0, fitPhaseRad);
    for (int i = 0; i < 3; ++i) out[i] = (toneNt[i] * e).real();
    return out;
  }
};

}  // namespace staff::calibration
