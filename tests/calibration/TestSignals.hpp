// Synthetic calibration inputs for the tests: spin tone of a DC field, waves and noise, passed
// through the analytic instrument model as a continuous-time filter (each sinusoid multiplied by
// alpha at its own frequency), never through the calibrator's windowing.
#pragma once

#include <cmath>
#include <complex>
#include <numbers>
#include <random>
#include <vector>

#include "calibration/CalSample.hpp"
#include "calibration/InstrumentModel.hpp"
#include "core/BitRate.hpp"

namespace staff::calibration::testing {

struct Wave {
  int component = 0;  // SCS axis
  double frequencyHz = 1.0;
  double amplitudeNt = 1.0;
  double phaseRad = 0.0;
};

struct SignalSpec {
  core::BitRate rate = core::BitRate::kNbr;
  int samples = 4000;
  double spinPeriodS = 4.0;
  int periodChangeAt = -1;  // sample index where the period becomes newPeriodS (-1: never)
  double newPeriodS = 4.2;
  double phase0Rad = 0.3;
  double bPerpNt = 50.0;       // DC field in the spin plane (SR2 X, Y) ...
  double bPerpAngleRad = 0.7;  // ... and its azimuth
  double bAxialNt = 20.0;      // along the spin axis (SCS x): a constant, removed by the fit
  double offsetVolts = 0.01;   // electronic offsets on each component
  std::vector<Wave> waves;
  double noiseVolts = 0.0;   // white noise added in volts
  int noPhaseSamples = 0;    // the first samples have no spin model
  std::vector<int> flagged;  // indices marked slew-limited
  unsigned seed = 1;
};

// Fit phase, and the sinusoid of the spin tone, at sample k.
inline double phaseAt(const SignalSpec& s, int k, double fs) {
  const double t = k / fs;
  if (s.periodChangeAt < 0 || k < s.periodChangeAt)
    return s.phase0Rad + 2 * std::numbers::pi * t / s.spinPeriodS;
  const double tc = s.periodChangeAt / fs;
  return s.phase0Rad + 2 * std::numbers::pi * (tc / s.spinPeriodS + (t - tc) / s.newPeriodS);
}

// Per-component model of the instrument, the same for every component unless `perUnit`.
inline std::array<InstrumentModelParams, 3> modelFor(core::BitRate rate, int spacecraft = 2) {
  return {InstrumentModelParams::unit(rate, spacecraft, 0),
          InstrumentModelParams::unit(rate, spacecraft, 1),
          InstrumentModelParams::unit(rate, spacecraft, 2)};
}

inline std::vector<CalInputSample> makeSignal(const SignalSpec& s,
                                              const std::array<InstrumentModelParams, 3>& m) {
  const double fs = static_cast<double>(core::sampleRateHz(s.rate));
  std::mt19937 rng(s.seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<CalInputSample> out(static_cast<std::size_t>(s.samples));
  for (int k = 0; k < s.samples; ++k) {
    const double t = k / fs;
    const double phi = phaseAt(s, k, fs);
    const double period =
        (s.periodChangeAt >= 0 && k >= s.periodChangeAt) ? s.newPeriodS : s.spinPeriodS;
    const double fSpin = 1.0 / period;
    // DC field seen in the spinning frame: DSS x = SCS y, DSS y = SCS z (ICD 9 default); the DC
    // field rotates at -phi in DSS. Each component is a sinusoid at the spin frequency.
    const double psi = phi + std::numbers::pi / 4;  // alpha = 45 deg
    CalInputSample& in = out[static_cast<std::size_t>(k)];
    for (int c = 0; c < 3; ++c) {
      std::complex<double> tone = 0.0;  // complex amplitude at e^{i psi}
      if (c == 1) tone = s.bPerpNt * std::polar(1.0, -s.bPerpAngleRad);  // cos(psi - a)
      if (c == 2)
        tone = s.bPerpNt * std::polar(1.0, -s.bPerpAngleRad) *
               std::complex<double>(0, 1);  // -sin(psi - a)
      double v = s.offsetVolts * (c + 1) +
                 (instrumentResponse(m[c], fSpin) * tone * std::polar(1.0, psi)).real();
      // the axial component is DC: the model's gain at 0 Hz is 0, so it leaves no trace in volts
      (void)s.bAxialNt;
      for (const Wave& w : s.waves) {
        if (w.component != c) continue;
        const std::complex<double> a = instrumentResponse(m[c], w.frequencyHz);
        v += (a * std::polar(w.amplitudeNt, 2 * std::numbers::pi * w.frequencyHz * t + w.phaseRad))
                 .real();
      }
      v += s.noiseVolts * noise(rng);
      in.volts[c] = v;
    }
    if (k >= s.noPhaseSamples) {
      in.fitPhaseRad = phi;
      in.spinPeriodS = period;
    }
  }
  for (int i : s.flagged) {
    if (i >= 0 && i < s.samples)
      out[static_cast<std::size_t>(i)].flags |= core::kSlewLimited | core::kSlewLimitedY;
  }
  return out;
}

}  // namespace staff::calibration::testing
