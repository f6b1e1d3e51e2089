// Calibration setup.
#include "calibration/Calibration.hpp"

#include <cmath>

namespace staff::calibration {

Calibration::Calibration(const CalibrationParams& params, double fs,
                         std::array<TransferFunction, 3> tfs)
    : tfs_(std::move(tfs)) {
  kernels_ = sharedKernels(params, fs, {&tfs_[0], &tfs_[1], &tfs_[2]});
}

std::complex<double> Calibration::alpha(int component, double f) const {
  return effectiveAlpha(tfs_[component], params(), f);
}

std::array<std::complex<double>, 3> Calibration::spinTone(const WindowFit& fit,
                                                          double periodS) const {
  if (!fit.spinFitted) return spinTone(fit, std::array<std::complex<double>, 3>{});
  return spinTone(fit, {alpha(0, 1.0 / periodS), alpha(1, 1.0 / periodS), alpha(2, 1.0 / periodS)});
}

std::array<std::complex<double>, 3> Calibration::spinTone(
    const WindowFit& fit, const std::array<std::complex<double>, 3>& alphaAtSpin) {
  std::array<std::complex<double>, 3> out;
  for (int c = 0; c < 3; ++c) {
    if (!fit.spinFitted) {
      out[c] = {kUnknown, kUnknown};
      continue;
    }
    const std::complex<double> volts(fit.theta[c](1), -fit.theta[c](2));
    // volts / alpha as volts conj(alpha) / |alpha|^2: libgcc's general complex division
    // (__divdc3, with its overflow scaling) was 5 % of the CAA HBR deconvolver, called once per
    // window; |alpha| at the spin frequency is far from overflow and underflow, so the plain
    // formula differs from it by rounding only.
    const std::complex<double> a = alphaAtSpin[c];
    const double inv = 1.0 / std::norm(a);
    out[c] = {(volts.real() * a.real() + volts.imag() * a.imag()) * inv,
              (volts.imag() * a.real() - volts.real() * a.imag()) * inv};
  }
  return out;
}

}  // namespace staff::calibration
