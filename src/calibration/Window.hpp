// Weighting windows for the calibration kernel (paper Sect. 6.1, 6.3, Fig. 11; Sect. 6.4.1).
#pragma once

#include <string_view>
#include <vector>

namespace staff::calibration {

enum class WindowKind {
  kGaussian,          // exp(-((j - (N-1)/2) / (sigma N))^2 / 2): paper 6.4.1, the CAA choice
  kTrapezoid,         // flat with linear ramps of rampFraction * N at each end (Fig. 11)
  kRoundedTrapezoid,  // the same with sin^2 ramps (Fig. 11, "rounded trapeze")
  kHann,              // periodic Hann 0.5 - 0.5 cos(2 pi j / N) (SPEDAS thm_cal_scm)
  kHamming,           // periodic Hamming 0.54 - 0.46 cos(2 pi j / N)
};
std::string_view windowKindName(WindowKind k);
bool parseWindowKind(std::string_view name, WindowKind& out);

struct WindowConfig {
  WindowKind kind = WindowKind::kGaussian;
  double gaussianSigmaFraction = 0.15;  // sigma as a fraction of Nkern: edges at 3.3 sigma (0.4%)
  double rampFraction = 1.0 / 16.0;     // trapezoid ramps: 7/8 of the window flat (paper 6.3.1)

  void validate() const;  // throws core::ConfigError naming the field and the fix
};

// The window of length n.
std::vector<double> makeWindow(const WindowConfig& config, int n);

}  // namespace staff::calibration
