// Window fit.
#include "calibration/WindowFit.hpp"

#include <cmath>

namespace staff::calibration {

WindowFit solveWindowFit(const WindowSums& s, FitModel model, double periodS, double fs) {
  WindowFit fit;
  if (model == FitModel::kNone || s.validCount == 0) {
    if (model == FitModel::kSpinTone) fit.flags |= core::kNoSpinFit;
    return fit;
  }
  if (model == FitModel::kSpinTone) {
    const bool periodKnown = std::isfinite(periodS) && periodS > 0.0;
    const bool enough = periodKnown && static_cast<double>(s.validCount) >= std::ceil(periodS * fs);
    if (enough && s.phaseCount == s.validCount) {
      const Eigen::LDLT<Eigen::Matrix3d> ldlt(s.gram);
      if (ldlt.info() == Eigen::Success && ldlt.isPositive() && ldlt.rcond() > 1e-10) {
        for (int c = 0; c < 3; ++c) fit.theta[c] = ldlt.solve(s.moments[c]);
        fit.spinFitted = true;
        return fit;
      }
    }
    fit.flags |= core::kNoSpinFit;
  }
  const double g00 = s.gram(0, 0);
  if (g00 > 0.0) {
    for (int c = 0; c < 3; ++c) fit.theta[c] = Eigen::Vector3d(s.moments[c](0) / g00, 0.0, 0.0);
  }
  return fit;
}

}  // namespace staff::calibration
