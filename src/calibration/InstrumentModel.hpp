// Analytic model of the STAFF-SC chain (paper Sect. 2): search coil with flux feedback, the
// preamplifier's first-order 0.3 Hz high-pass, the 7th-order low-pass at 10 Hz (NBR) or 180 Hz
// (HBR). Used to generate the shipped model tables and, in tests and the simulator, as the "true"
// instrument applied as a continuous-time filter.
#pragma once

#include <complex>
#include <vector>

#include "calibration/TransferFunction.hpp"
#include "core/BitRate.hpp"

namespace staff::calibration {

struct InstrumentModelParams {
  // Gain of the coil + preamplifier well above the corners, V/nT.
  double gainVPerNt = 0.05;
  // Coil corner: below it the coil output rises as f (dB/dt), above it flux feedback flattens it.
  double coilCornerHz = 4.0;
  // Preamplifier first-order high-pass (paper Sect. 2: "a first-order high-pass filter at 0.3 Hz").
  double preampHighPassHz = 0.3;
  // Waveform unit low-pass, Butterworth of order lowPassOrder ("seventh order ... 42 dB/octave").
  double lowPassHz = 10.0;
  int lowPassOrder = 7;

  // The nominal parameters for a bit rate (10 Hz filter for NBR, 180 Hz for HBR).
  static InstrumentModelParams nominal(core::BitRate rate);
  // Nominal parameters with a small deterministic per-unit spread (spacecraft 1-4, SCS axis 0-2) in
  // gain and corners, so that units differ by less than 2% (paper Sect. 3.3, Fig. 6).
  static InstrumentModelParams unit(core::BitRate rate, int spacecraft, int axis);
};

// alpha(f) in V/nT for the e^{+2 pi i f t} convention of paper Eq. (1): H(s) at s = 2 pi i f.
std::complex<double> instrumentResponse(const InstrumentModelParams& p, double frequencyHz);

// Log-spaced node frequencies from fMinHz to fMaxHz with `perDecade` nodes per decade.
std::vector<double> logFrequencies(double fMinHz, double fMaxHz, int perDecade);

// Node frequencies from fMinHz to fMaxHz, log-spaced at 10 per decade and bisected (in log f) until
// reading the table between nodes (kLogGainPhase) is within `tolerance` (relative) of the model at
// every interval's midpoint. Dense only where the response bends (near the low-pass corner).
std::vector<double> modelFrequencies(const InstrumentModelParams& p, double fMinHz, double fMaxHz,
                                     double tolerance = 2e-4);

// A table of the model at the given frequencies.
TransferFunction modelTable(const InstrumentModelParams& p,
                            const std::vector<double>& frequenciesHz, std::string source);

}  // namespace staff::calibration
