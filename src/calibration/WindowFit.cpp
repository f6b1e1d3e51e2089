// Window fit.
#include "calibration/WindowFit.hpp"

#include <algorithm>
#include <cmath>

namespace staff::calibration {

namespace {

constexpr double kMinRcond = 1e-10;  // reciprocal condition number below which no tone is fitted

bool spinFitAllowed(const WindowSums& s, double periodS, double fs) {
  const bool periodKnown = std::isfinite(periodS) && periodS > 0.0;
  const bool enough = periodKnown && static_cast<double>(s.validCount) >= std::ceil(periodS * fs);
  return enough && s.phaseCount == s.validCount;
}

// The fallback: the weighted mean, kNoSpinFit when the tone was asked for.
// In place, so that the solvers return one named object (constructed in the caller's slot: a copy
// out of a local right after solveSpd3's stores stalled on store forwarding, perf).
void meanFit(const WindowSums& s, FitModel model, WindowFit& fit) {
  if (model == FitModel::kSpinTone) fit.flags |= core::kNoSpinFit;
  const double g00 = s.gram(0, 0);
  if (g00 > 0.0) {
    for (int c = 0; c < 3; ++c) fit.theta[c] = Eigen::Vector3d(s.moments[c](0) / g00, 0.0, 0.0);
  }
}

// Solves G theta_c = q_c for the three components with G = L L^T (lower triangle of G read, as
// Eigen's LDLT does). False when G is not numerically positive definite or its 1-norm reciprocal
// condition number 1 / (|G|_1 |G^-1|_1) is not above kMinRcond.
bool solveSpd3(const Eigen::Matrix3d& g, const std::array<Eigen::Vector3d, 3>& q,
               std::array<Eigen::Vector3d, 3>& theta) {
  const double a00 = g(0, 0), a10 = g(1, 0), a20 = g(2, 0), a11 = g(1, 1), a21 = g(2, 1),
               a22 = g(2, 2);
  if (!(a00 > 0.0) || !std::isfinite(a00)) return false;
  // Divisions are done once, as the reciprocals i00, i11, i22 of the diagonal of L, and the
  // substitutions multiply by them (perf: the 18 divisions of the substitutions were most of this
  // function, run once per window).
  const double l00 = std::sqrt(a00), i00 = 1.0 / l00, l10 = a10 * i00, l20 = a20 * i00;
  const double d1 = a11 - l10 * l10;
  if (!(d1 > 0.0)) return false;
  const double l11 = std::sqrt(d1), i11 = 1.0 / l11, l21 = (a21 - l20 * l10) * i11;
  const double d2 = a22 - l20 * l20 - l21 * l21;
  if (!(d2 > 0.0)) return false;
  const double l22 = std::sqrt(d2), i22 = 1.0 / l22;
  // L^-1 (lower), then G^-1 = L^-T L^-1 for the condition number.
  const double i10 = -l10 * i00 * i11, i21 = -l21 * i11 * i22, i20 = -(l20 * i00 + l21 * i10) * i22;
  const double b00 = i00 * i00 + i10 * i10 + i20 * i20, b11 = i11 * i11 + i21 * i21,
               b22 = i22 * i22;
  const double b10 = i10 * i11 + i20 * i21, b20 = i20 * i22, b21 = i21 * i22;
  const double normInv = std::max({std::abs(b00) + std::abs(b10) + std::abs(b20),
                                   std::abs(b10) + std::abs(b11) + std::abs(b21),
                                   std::abs(b20) + std::abs(b21) + std::abs(b22)});
  const double norm = std::max({std::abs(a00) + std::abs(a10) + std::abs(a20),
                                std::abs(a10) + std::abs(a11) + std::abs(a21),
                                std::abs(a20) + std::abs(a21) + std::abs(a22)});
  const double rcond = 1.0 / (norm * normInv);
  if (!(rcond > kMinRcond)) return false;
  for (int c = 0; c < 3; ++c) {
    // Forward substitution L y = q, back substitution L^T x = y.
    const double y0 = q[c](0) * i00;
    const double y1 = (q[c](1) - l10 * y0) * i11;
    const double y2 = (q[c](2) - l20 * y0 - l21 * y1) * i22;
    const double x2 = y2 * i22;
    const double x1 = (y1 - l21 * x2) * i11;
    const double x0 = (y0 - l10 * x1 - l20 * x2) * i00;
    theta[c] = Eigen::Vector3d(x0, x1, x2);
  }
  return true;
}

}  // namespace

WindowFit solveWindowFit(const WindowSums& s, FitModel model, double periodS, double fs) {
  WindowFit fit;
  if (model == FitModel::kNone || s.validCount == 0) {
    if (model == FitModel::kSpinTone) fit.flags |= core::kNoSpinFit;
    return fit;
  }
  if (model == FitModel::kSpinTone && spinFitAllowed(s, periodS, fs) &&
      solveSpd3(s.gram, s.moments, fit.theta)) {
    fit.spinFitted = true;
    return fit;
  }
  meanFit(s, model, fit);
  return fit;
}

WindowFit solveWindowFitLdlt(const WindowSums& s, FitModel model, double periodS, double fs) {
  WindowFit fit;
  if (model == FitModel::kNone || s.validCount == 0) {
    if (model == FitModel::kSpinTone) fit.flags |= core::kNoSpinFit;
    return fit;
  }
  if (model == FitModel::kSpinTone && spinFitAllowed(s, periodS, fs)) {
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(s.gram);
    if (ldlt.info() == Eigen::Success && ldlt.isPositive() && ldlt.rcond() > kMinRcond) {
      for (int c = 0; c < 3; ++c) fit.theta[c] = ldlt.solve(s.moments[c]);
      fit.spinFitted = true;
      return fit;
    }
  }
  meanFit(s, model, fit);
  return fit;
}

}  // namespace staff::calibration
