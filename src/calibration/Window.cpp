// Weighting windows.
#include "calibration/Window.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/Error.hpp"

namespace staff::calibration {

std::string_view windowKindName(WindowKind k) {
  switch (k) {
    case WindowKind::kGaussian:
      return "gaussian";
    case WindowKind::kTrapezoid:
      return "trapezoid";
    case WindowKind::kRoundedTrapezoid:
      return "rounded_trapezoid";
    case WindowKind::kHann:
      return "hann";
    case WindowKind::kHamming:
      return "hamming";
  }
  return "unknown";
}

bool parseWindowKind(std::string_view name, WindowKind& out) {
  for (WindowKind k : {WindowKind::kGaussian, WindowKind::kTrapezoid, WindowKind::kRoundedTrapezoid,
                       WindowKind::kHann, WindowKind::kHamming}) {
    if (windowKindName(k) == name) {
      out = k;
      return true;
    }
  }
  return false;
}

void WindowConfig::validate() const {
  if (!(gaussianSigmaFraction > 0.01 && gaussianSigmaFraction <= 1.0))
    throw core::ConfigError("window.gaussian_sigma_fraction", "must be in (0.01, 1]",
                            "use 0.15 (the default): sigma = 0.15 Nkern");
  if (!(rampFraction > 0.0 && rampFraction <= 0.5))
    throw core::ConfigError("window.ramp_fraction", "must be in (0, 0.5]",
                            "use 0.0625 (the default): ramps of Nkern/16 at each end");
}

std::vector<double> makeWindow(const WindowConfig& c, int n) {
  std::vector<double> w(static_cast<std::size_t>(n));
  const double N = static_cast<double>(n);
  const double ramp = std::max(1.0, std::round(c.rampFraction * N));
  for (int j = 0; j < n; ++j) {
    const double x = static_cast<double>(j);
    const double fromEnd = std::min(x, N - 1.0 - x);  // 0 at either end
    double v = 1.0;
    switch (c.kind) {
      case WindowKind::kGaussian: {
        const double u = (x - (N - 1.0) / 2.0) / (c.gaussianSigmaFraction * N);
        v = std::exp(-0.5 * u * u);
        break;
      }
      case WindowKind::kTrapezoid:
        v = fromEnd < ramp ? (fromEnd + 0.5) / ramp : 1.0;
        break;
      case WindowKind::kRoundedTrapezoid: {
        const double s = std::sin(0.5 * std::numbers::pi * (fromEnd + 0.5) / ramp);
        v = fromEnd < ramp ? s * s : 1.0;
        break;
      }
      case WindowKind::kHann:
        v = 0.5 - 0.5 * std::cos(2.0 * std::numbers::pi * x / N);
        break;
      case WindowKind::kHamming:
        v = 0.54 - 0.46 * std::cos(2.0 * std::numbers::pi * x / N);
        break;
    }
    w[static_cast<std::size_t>(j)] = v;
  }
  return w;
}

}  // namespace staff::calibration
