// Kernel design (paper Sect. 6.1-6.4): the inverse transfer function on the window's FFT bins, its
// impulse response, and the FIR kernels g^(c) that reproduce "keep position c of the calibrated
// window" (docs/calibration.md, "FIR equivalence").
#pragma once

#include <array>
#include <complex>
#include <vector>

#include "calibration/CalibrationParams.hpp"
#include "calibration/TransferFunction.hpp"

namespace staff::calibration {

// alpha(f) as the calibration uses it: the table read with params.interpolation, |alpha| raised to
// params.minGainVPerNt when that is set (phase kept).
std::complex<double> effectiveAlpha(const TransferFunction& tf, const CalibrationParams& params, double f);

struct ComponentKernel {
  // H_n = 1/alpha(f_n) for f_cut <= f_n <= f_max, else 0; n = 0..N/2, f_n = n fs / N; the Nyquist
  // bin is made real (its real part), as Re(IFFT) would.
  std::vector<std::complex<double>> inverseResponse;
  // h = IFFT(H) (real, length N): h[m] = (1/N) sum_n H_n e^{2 pi i n m / N}.
  std::vector<double> impulse;
  // g^(c)_j = h[(c - j) mod N] w_j for each kept position c = firstKept() + i, i < Nshift.
  std::vector<std::vector<double>> kernels;
};

// Everything both calibrators need for one sample rate and three SCS components.
struct KernelSet {
  CalibrationParams params;
  double sampleRateHz = 0.0;
  std::vector<double> window;              // w_j, length N
  std::array<ComponentKernel, 3> components;
};

// Checks coverage of each table over [f_cut, f_max] (core::ConfigError naming the file otherwise).
KernelSet designKernels(const CalibrationParams& params, double sampleRateHz,
                        const std::array<const TransferFunction*, 3>& tfs);

}  // namespace staff::calibration
