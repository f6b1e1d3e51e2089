// A ready calibration for one spacecraft and bit rate: parameters, tables and designed kernels.
#pragma once

#include <array>
#include <complex>
#include <memory>
#include <string>

#include "calibration/CalSample.hpp"
#include "calibration/KernelDesign.hpp"
#include "calibration/TransferFunction.hpp"
#include "calibration/WindowFit.hpp"

namespace staff::calibration {

class Calibration {
 public:
  // Validates the parameters and checks that each table covers [f_cut, f_max]. The kernels come
  // from sharedKernels: designed once for every calibration of the same parameters and table
  // values.
  Calibration(const CalibrationParams& params, double sampleRateHz,
              std::array<TransferFunction, 3> tfs);

  const CalibrationParams& params() const { return kernels_->params; }
  const KernelSet& kernels() const { return *kernels_; }
  double sampleRateHz() const { return kernels_->sampleRateHz; }
  const TransferFunction& transferFunction(int component) const { return tfs_[component]; }

  // alpha of one component at f, as the calibration reads its table.
  std::complex<double> alpha(int component, double frequencyHz) const;
  // Spin tone in nT of each component from a window fit (paper Sect. 9.3.1, ICD 9): the fitted
  // b cos phi + c sin phi = Re((b - i c) e^{i phi}) divided by alpha at the spin frequency 1/T.
  // NaN when the spin tone was not fitted.
  std::array<std::complex<double>, 3> spinTone(const WindowFit& fit, double periodS) const;
  // The same with alpha at the spin frequency already evaluated (alphaAtSpin[c] = alpha(c, 1/T)).
  static std::array<std::complex<double>, 3> spinTone(
      const WindowFit& fit, const std::array<std::complex<double>, 3>& alphaAtSpin);
  // Delay of an output behind the newest input sample whose window it needs: Nkern - 1 - firstKept,
  // plus the fit span's delay (KernelSet::fitSpanDelay() windows of Nshift samples).
  int latencySamples() const {
    return params().nkern - 1 - params().firstKept() + kernels_->fitSpanDelay() * params().nshift;
  }
  // Index of the window that keeps sample n, and the sample's position c in it.
  std::int64_t windowOf(std::int64_t n) const { return n / params().nshift; }
  // Start (segment index) of window k: k Nshift - firstKept (negative at a segment start).
  std::int64_t windowStart(std::int64_t k) const {
    return k * params().nshift - params().firstKept();
  }

 private:
  std::shared_ptr<const KernelSet>
      kernels_;                          // window, fit weight, 1/alpha on the bins, FIR kernels
  std::array<TransferFunction, 3> tfs_;  // per SCS component, for alpha at the spin frequency
};

}  // namespace staff::calibration
