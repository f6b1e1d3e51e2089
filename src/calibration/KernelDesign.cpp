// Kernel design.
#include "calibration/KernelDesign.hpp"

#include <cmath>

#include "calibration/Fft.hpp"
#include "core/Error.hpp"

namespace staff::calibration {

std::complex<double> effectiveAlpha(const TransferFunction& tf, const CalibrationParams& params, double f) {
  std::complex<double> a = tf.evaluate(f, params.interpolation);
  if (params.minGainVPerNt > 0.0 && std::abs(a) < params.minGainVPerNt) {
    a = std::abs(a) > 0.0 ? a * (params.minGainVPerNt / std::abs(a)) : std::complex<double>(params.minGainVPerNt);
  }
  return a;
}

KernelSet designKernels(const CalibrationParams& params, double fs,
                        const std::array<const TransferFunction*, 3>& tfs) {
  params.validate(fs);
  KernelSet k;
  k.params = params;
  k.sampleRateHz = fs;
  const int n = params.nkern;
  k.window = makeWindow(params.window, n);
  const double fMax = params.fMaxFor(fs);
  RealFft fft(n);
  AlignedBuffer<std::complex<double>> spec(static_cast<std::size_t>(n / 2 + 1));
  AlignedBuffer<double> real(static_cast<std::size_t>(n));
  for (int comp = 0; comp < 3; ++comp) {
    STAFF_ASSERT(tfs[comp] != nullptr, "a transfer function per component");
    tfs[comp]->requireCoverage(params.fCutHz, fMax);
    ComponentKernel& ck = k.components[comp];
    ck.inverseResponse.assign(static_cast<std::size_t>(n / 2 + 1), 0.0);
    for (int b = 0; b <= n / 2; ++b) {
      const double f = b * fs / n;
      if (f >= params.fCutHz && f <= fMax) ck.inverseResponse[b] = 1.0 / effectiveAlpha(*tfs[comp], params, f);
    }
    if (n % 2 == 0) ck.inverseResponse[n / 2] = ck.inverseResponse[n / 2].real();
    ck.inverseResponse[0] = ck.inverseResponse[0].real();
    for (int b = 0; b <= n / 2; ++b) spec[b] = ck.inverseResponse[b];
    fft.inverse(spec.data(), real.data());
    ck.impulse.resize(static_cast<std::size_t>(n));
    for (int m = 0; m < n; ++m) ck.impulse[m] = real[m] / n;
    for (int i = 0; i < params.nshift; ++i) {
      const int c = params.firstKept() + i;
      std::vector<double> g(static_cast<std::size_t>(n));
      for (int j = 0; j < n; ++j) g[j] = ck.impulse[((c - j) % n + n) % n] * k.window[j];
      ck.kernels.push_back(std::move(g));
    }
  }
  return k;
}

}  // namespace staff::calibration
