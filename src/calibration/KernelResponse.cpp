// Kernel response from the taps.
#include "calibration/KernelResponse.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace staff::calibration {

std::complex<double> kernelResponse(const KernelSet& k, int component, int position, double f) {
  const std::vector<double>& g = k.components[component].kernels[position];
  const int c = k.params.firstKept() + position;
  const double w = 2.0 * std::numbers::pi * f / k.sampleRateHz;
  // Sum by a phasor recurrence, re-anchored every 256 taps so that its rounding stays ~1e-14.
  std::complex<double> sum = 0.0;
  const std::complex<double> step = std::polar(1.0, w);
  std::complex<double> z;
  for (std::size_t j = 0; j < g.size(); ++j) {
    if (j % 256 == 0) z = std::polar(1.0, w * (static_cast<double>(j) - c));
    sum += g[j] * z;
    z *= step;
  }
  return sum;
}

ResponseError responseError(const Calibration& cal, int component, double f) {
  const std::complex<double> a = cal.alpha(component, f);
  ResponseError worst;
  for (int q = 0; q < cal.params().nshift; ++q) {
    const std::complex<double> e = kernelResponse(cal.kernels(), component, q, f) * a;
    const ResponseError r{std::abs(e) - 1.0, std::arg(e)};
    if (q == 0 || std::abs(r.gain) > std::abs(worst.gain)) worst.gain = r.gain;
    if (q == 0 || std::abs(r.phaseRad) > std::abs(worst.phaseRad)) worst.phaseRad = r.phaseRad;
  }
  return worst;
}

KernelFigures kernelFigures(const Calibration& cal, int component, double fPassHz) {
  const KernelSet& k = cal.kernels();
  const double fCut = cal.params().fCutHz;
  const double step = std::min(fCut, fPassHz - fCut) / 64.0;
  KernelFigures out;
  for (int q = 0; q < cal.params().nshift; ++q) {
    double low = 0.0, transition = 0.0;
    for (double f = 0.0; f <= fCut + 1e-12; f += step)
      low = std::max(low, std::abs(kernelResponse(k, component, q, f)));
    for (double f = fCut + step; f < fPassHz; f += step)
      transition = std::max(transition,
                            std::abs(kernelResponse(k, component, q, f) * cal.alpha(component, f)));
    const double pass = std::abs(kernelResponse(k, component, q, fPassHz));
    double noise = 0.0;
    for (double v : k.components[component].kernels[q]) noise += v * v;
    out.leakage = std::max(out.leakage, low / pass);
    out.transitionGain = std::max(out.transitionGain, transition);
    out.noiseGain = std::max(out.noiseGain, noise);
  }
  return out;
}

}  // namespace staff::calibration
